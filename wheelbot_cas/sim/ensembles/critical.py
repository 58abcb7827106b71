"""Critical points of a law's potential (∇V = 0), by Newton's method on the graph.

The field laws ((22) on (20)/(21), on (6)+(7), on (18)) output ``grad_V`` = ∇V at the
robot's position. Here that output is differentiated once more (the Hessian ∇²V, by
CasADi's AD of the same expression) and one damped Newton step

    q⁺ = q − s·(∇²V)⁻¹ ∇V,   s = min(1, r_max / ‖(∇²V)⁻¹ ∇V‖)

is a ``casadi.Function`` mapped over many seeds; :func:`critical_points` iterates it from
a grid of seeds, keeps the converged points (‖∇V‖ small), merges duplicates and classifies
each by its Hessian: ``minimum`` (det > 0, trace > 0), ``saddle`` (det < 0), ``maximum``
(det > 0, trace < 0) or ``degenerate``. Only IEEE arithmetic and the CasADi VM: the same
numbers on every x86-64 CPU; points are ordered by rows of their merge cells (a unique order).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.sim.integrator import split_params
from wheelbot_cas.sim.problem import Problem, param_size

__all__ = ["CriticalPoint", "newton_step", "gradient_hessian", "critical_points"]

#: classification by the Hessian's determinant and trace
KINDS = ("minimum", "saddle", "maximum", "degenerate")


@dataclass(frozen=True)
class CriticalPoint:
    """A point with ∇V = 0: position, kind, V, ‖∇V‖ and the Hessian's eigen-signature (det, trace)."""

    x: float
    y: float
    kind: str
    V: float
    grad_norm: float
    det: float
    trace: float

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("x", "y", "kind", "V", "grad_norm", "det", "trace")}


@cache
def gradient_hessian(law: ca.Function) -> ca.Function:
    """``(q2, p) -> (V, grad_V, hess_V)`` from the law's ``V`` and ``grad_V`` outputs (p: the param vector)."""
    q = ca.SX.sym("q", 2)
    p = ca.SX.sym("p", param_size(law))
    args = {"q": ca.vertcat(q, 0), **split_params(law, p)}
    if "z" in law.name_in():
        args["z"] = ca.SX.zeros(law.sparsity_in("z"))
    res = law.call(args)
    g = res["grad_V"]
    H = ca.jacobian(g, q)
    return ca.Function("grad_hess_V", [q, p], [res["V"], g, H], ["q", "p"], ["V", "grad_V", "hess_V"])


@cache
def newton_step(law: ca.Function, max_step: float = 0.5) -> ca.Function:
    """One damped Newton step on ∇V = 0: ``(q2, p) -> (q_next, grad_norm)``; a singular Hessian: no move."""
    gh = gradient_hessian(law)
    q = ca.SX.sym("q", 2)
    p = ca.SX.sym("p", gh.size1_in(1))
    _, g, H = gh(q, p)
    det = H[0, 0] * H[1, 1] - H[0, 1] * H[1, 0]
    safe = ca.if_else(det == 0, 1, det)
    dx = (H[1, 1] * g[0] - H[0, 1] * g[1]) / safe  # H⁻¹ g by Cramer's rule (2×2)
    dy = (H[0, 0] * g[1] - H[1, 0] * g[0]) / safe
    norm = ca.sqrt(dx**2 + dy**2)
    s = ca.if_else(det == 0, 0, ca.fmin(1, max_step / ca.fmax(norm, 1e-300)))
    q_next = ca.vertcat(q[0] - s * dx, q[1] - s * dy)
    return ca.Function("newton_step_V", [q, p], [q_next, ca.norm_2(g)], ["q", "p"], ["q_next", "grad_norm"])


def critical_points(
    problem: Problem,
    extent: tuple[float, float, float, float],
    seeds: int = 24,
    iterations: int = 60,
    tol: float = 1e-9,
    merge: float = 1e-6,
) -> list[CriticalPoint]:
    """The critical points of the law's V inside ``extent`` (xmin, xmax, ymin, ymax), from seeds² seeds.

    Raises
    ------
    ValueError
        The law has no potential (no ``grad_V`` output).
    """
    law = problem.law
    if "grad_V" not in law.name_out():
        raise ValueError(f"law {problem.scenario.law!r} has no potential (no grad_V output)")
    xmin, xmax, ymin, ymax = extent
    gx, gy = np.linspace(xmin, xmax, seeds), np.linspace(ymin, ymax, seeds)
    X, Y = np.meshgrid(gx, gy)
    Q = np.vstack([X.ravel(), Y.ravel()])
    p = problem.param_vector()
    step = newton_step(law).map(Q.shape[1])
    P = np.repeat(p[:, None], Q.shape[1], axis=1)
    for _ in range(iterations):
        Q, _ = step(Q, P)
        Q = np.array(Q)
    gh = gradient_hessian(law).map(Q.shape[1])
    V, G, H = (np.array(a) for a in gh(Q, P))
    gnorm = np.sqrt(G[0] ** 2 + G[1] ** 2)
    H = H.reshape(2, Q.shape[1], 2)  # mapped (2×2) outputs are stacked horizontally
    ok = np.isfinite(gnorm) & (gnorm <= tol) & (Q[0] >= xmin) & (Q[0] <= xmax) & (Q[1] >= ymin) & (Q[1] <= ymax)
    idx = np.flatnonzero(ok)
    # row-major order of the merge cells (then the seed index): a unique, CPU-independent order
    order = idx[np.lexsort((idx, np.round(Q[0, idx] / merge), np.round(Q[1, idx] / merge)))]
    points: list[CriticalPoint] = []
    for i in order:
        x, y = float(Q[0, i]), float(Q[1, i])
        if any(abs(x - c.x) <= 100 * merge and abs(y - c.y) <= 100 * merge for c in points):
            continue
        h = H[:, i, :]
        det = float(h[0, 0] * h[1, 1] - h[0, 1] * h[1, 0])
        tr = float(h[0, 0] + h[1, 1])
        kind = "saddle" if det < 0 else ("minimum" if tr > 0 else "maximum") if det > 0 else "degenerate"
        points.append(CriticalPoint(x, y, kind, float(V[0, i]), float(gnorm[i]), det, tr))
    return points
