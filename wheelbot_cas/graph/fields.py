"""Potential fields of the paper and the Barrier Lyapunov Function, as CasADi Functions.

Distances to obstacles enter through χ² wherever the formula allows it, so that the
fields stay differentiable (to any order, by automatic differentiation) at χ = 0.
The Khatib field (7) needs χ itself; there χ is clamped to ``EPS`` (its value at the
obstacle centre is then huge but finite).
"""

from __future__ import annotations

import numbers
from functools import cache, lru_cache

import casadi as ca
import numpy as np

from wheelbot_cas.graph.model import EPS

PI = ca.pi


def _pi_symbol(pi_input: bool):
    """π of a Function: the double ``ca.pi`` baked in, or an input named ``pi`` (``pi_input``).

    With the input, a checker can give π exactly (:data:`wheelbot_cas.tape.interpreter.PI`):
    a claim about the paper's formulas is then about π, not about its nearest double.
    """
    return ca.SX.sym("pi") if pi_input else PI


def _h_of_chi2(chi2, chi_a, chi_b, n: int, pi=None):
    """Switch h of eq. (19) as a function of χ².

    The middle branch is evaluated at χ² clamped to [χ_b², χ_a²]; at χ² = χ_b² it is
    exactly cosⁿ(0) = 1, so only the outer branch needs a selector. Both selector
    branches are finite everywhere, which keeps every AD derivative finite.
    """
    n = check_order(n)
    pi = PI if pi is None else pi
    s = ca.fmin(ca.fmax(chi2, chi_b**2), chi_a**2)
    varpi = pi / 2 * (s - chi_b**2) / (chi_a**2 - chi_b**2)
    inner = ca.cos(pi / 2 * ca.sin(varpi) ** n) ** n
    return ca.if_else(chi2 >= chi_a**2, 0, inner)


def _obstacle_chi2(q, obstacles):
    """Row of χᵢ² for the robot position ``q`` (2×1) and obstacles (2×m)."""
    m = obstacles.shape[1]
    return ca.horzcat(*[(q[0] - obstacles[0, i]) ** 2 + (q[1] - obstacles[1, i]) ** 2 for i in range(m)])


def _obstacle_symbols(m: int):
    m = check_obstacle_count(m)
    return ca.SX.sym("obstacles", 2, m), ca.SX.sym("beta", m), ca.SX.sym("delta", m)


@cache
def attractive() -> ca.Function:
    """Attractive potential, eq. (6): φ_f(q) = ½ µ ‖q − q_g‖²."""
    q, q_g, mu = ca.SX.sym("q", 2), ca.SX.sym("q_g", 2), ca.SX.sym("mu")
    phi = 0.5 * mu * ca.sumsqr(q - q_g)
    return ca.Function("attractive", [q, q_g, mu], [phi], ["q", "q_g", "mu"], ["phi_f"])


def _khatib(chi2, beta, delta0):
    chi = ca.sqrt(ca.fmax(chi2, EPS**2))
    return ca.if_else(chi <= delta0, 0.5 * beta * (1 / chi - 1 / delta0) ** 2, 0)


@cache
def khatib_repulsive() -> ca.Function:
    """Khatib repulsive potential, eq. (7): ½ β (1/χ − 1/δ₀)² for χ ≤ δ₀, else 0."""
    chi, beta, delta0 = ca.SX.sym("chi"), ca.SX.sym("beta"), ca.SX.sym("delta0")
    return ca.Function(
        "khatib_repulsive",
        [chi, beta, delta0],
        [_khatib(chi**2, beta, delta0)],
        ["chi", "beta", "delta0"],
        ["phi_r"],
    )


def _gaussian(chi2, beta, delta, delta0):
    return ca.if_else(chi2 <= delta0**2, beta * ca.exp(-chi2 / delta), 0)


@cache
def gaussian_repulsive() -> ca.Function:
    """Hard-switched Gaussian repulsive field, eq. (18): β e^{−χ²/δ} for χ ≤ δ₀, else 0.

    The print uses δ₀ both as the Gaussian width and as the cut-off; here they are
    separate inputs ``delta`` and ``delta0`` (pass equal values for the print).
    """
    chi, beta, delta, delta0 = (ca.SX.sym(s) for s in ("chi", "beta", "delta", "delta0"))
    g = _gaussian(chi**2, beta, delta, delta0)
    return ca.Function(
        "gaussian_repulsive",
        [chi, beta, delta, delta0],
        [g],
        ["chi", "beta", "delta", "delta0"],
        ["g_r"],
    )


@lru_cache(maxsize=None, typed=True)
def switch_h(n: int, pi_input: bool = False) -> ca.Function:
    """n-th order smooth switch h(χ), eq. (19).

    h = 1 for |χ| ≤ χ_b, 0 for |χ| ≥ χ_a, otherwise
    cosⁿ[(π/2) sinⁿ((π/2)(χ² − χ_b²)/(χ_a² − χ_b²))]. ``pi_input``: π is a last input ``pi``.
    """
    check_order(n)
    chi, chi_a, chi_b = ca.SX.sym("chi"), ca.SX.sym("chi_a"), ca.SX.sym("chi_b")
    pi = _pi_symbol(pi_input)
    h = _h_of_chi2(chi**2, chi_a, chi_b, n, pi)
    ins, names = [chi, chi_a, chi_b], ["chi", "chi_a", "chi_b"]
    if pi_input:
        ins, names = [*ins, pi], [*names, "pi"]
    return ca.Function(f"switch_h_n{n}" + ("_pi" if pi_input else ""), ins, [h], names, ["h"])


def check_order(n) -> int:
    """The switch order n of (19) as an ``int``: an integer ≥ 1 (``ValueError`` otherwise)."""
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ValueError(f"switch order n must be an integer >= 1 (the n of (19)), got {n!r}")
    return int(n)


def check_obstacle_count(m) -> int:
    """The number of obstacles m as an ``int``: an integer ≥ 0 (``ValueError`` otherwise)."""
    if isinstance(m, bool) or not isinstance(m, numbers.Integral) or m < 0:
        raise ValueError(f"the number of obstacles m must be an integer >= 0, got {m!r}")
    return int(m)


def _field_expr(q, obstacles, beta, delta, chi_a, chi_b, n, pi=None):
    chi2 = _obstacle_chi2(q, obstacles)
    terms = [
        beta[i] * ca.exp(-chi2[i] / delta[i]) * _h_of_chi2(chi2[i], chi_a, chi_b, n, pi)
        for i in range(obstacles.shape[1])
    ]
    return ca.sum1(ca.vertcat(0, *terms))


@lru_cache(maxsize=None, typed=True)
def field(n: int, m: int) -> ca.Function:
    """Smoothly switched Gaussian repulsive field, eq. (20): Σᵢ βᵢ e^{−χᵢ²/δᵢ} h(χᵢ).

    ``m`` obstacles (columns of ``obstacles``), switch order ``n``.
    """
    check_order(n)
    q = ca.SX.sym("q", 2)
    obstacles, beta, delta = _obstacle_symbols(m)
    chi_a, chi_b = ca.SX.sym("chi_a"), ca.SX.sym("chi_b")
    phi = _field_expr(q, obstacles, beta, delta, chi_a, chi_b, n)
    return ca.Function(
        f"field_n{n}_m{m}",
        [q, obstacles, beta, delta, chi_a, chi_b],
        [phi],
        ["q", "obstacles", "beta", "delta", "chi_a", "chi_b"],
        ["phi"],
    )


@lru_cache(maxsize=None, typed=True)
def blf(n: int, m: int, pi_input: bool = False) -> ca.Function:
    """Gaussian Barrier Lyapunov Function, eq. (21), for a target anywhere.

    V = ‖q − q_p‖²/2 + Σᵢ βᵢ e^{−χᵢ²/δᵢ} h(χᵢ); the paper puts q_p at the origin
    (Remark 3), here the coordinates are shifted. ``pi_input``: π is a last input ``pi``.
    """
    q, target = ca.SX.sym("q", 2), ca.SX.sym("target", 2)
    obstacles, beta, delta = _obstacle_symbols(m)
    chi_a, chi_b = ca.SX.sym("chi_a"), ca.SX.sym("chi_b")
    pi = _pi_symbol(pi_input)
    V = 0.5 * ca.sumsqr(q - target) + _field_expr(q, obstacles, beta, delta, chi_a, chi_b, n, pi)
    ins, names = [q, target, obstacles, beta, delta, chi_a, chi_b], ["q", "target", "obstacles", "beta", "delta"]
    names += ["chi_a", "chi_b"]
    if pi_input:
        ins, names = [*ins, pi], [*names, "pi"]
    return ca.Function(f"blf_n{n}_m{m}" + ("_pi" if pi_input else ""), ins, [V], names, ["V"])


@lru_cache(maxsize=None, typed=True)
def apf_potential(m: int) -> ca.Function:
    """Classic artificial potential U = φ_f + Σᵢ φ_r, eqs. (6)–(8), Khatib field (7)."""
    q, target, mu = ca.SX.sym("q", 2), ca.SX.sym("target", 2), ca.SX.sym("mu")
    obstacles, beta, _ = _obstacle_symbols(m)
    delta0 = ca.SX.sym("delta0")
    chi2 = _obstacle_chi2(q, obstacles)
    U = attractive()(q, target, mu)
    for i in range(m):
        U += _khatib(chi2[i], beta[i], delta0)
    return ca.Function(
        f"apf_potential_m{m}",
        [q, target, mu, obstacles, beta, delta0],
        [U],
        ["q", "target", "mu", "obstacles", "beta", "delta0"],
        ["U"],
    )


@lru_cache(maxsize=None, typed=True)
def gaussian_potential(m: int) -> ca.Function:
    """Potential ‖q − q_p‖²/2 + Σᵢ g_r(χᵢ) with the hard-switched Gaussian (18)."""
    q, target = ca.SX.sym("q", 2), ca.SX.sym("target", 2)
    obstacles, beta, delta = _obstacle_symbols(m)
    delta0 = ca.SX.sym("delta0")
    chi2 = _obstacle_chi2(q, obstacles)
    V = 0.5 * ca.sumsqr(q - target)
    for i in range(m):
        V += _gaussian(chi2[i], beta[i], delta[i], delta0)
    return ca.Function(
        f"gaussian_potential_m{m}",
        [q, target, obstacles, beta, delta, delta0],
        [V],
        ["q", "target", "obstacles", "beta", "delta", "delta0"],
        ["V"],
    )


def switch_derivatives(n: int, chi: np.ndarray, chi_a=2.0, chi_b=1.0):
    """h, dh/dχ and d²h/dχ² of (19) on a grid, by automatic differentiation of the graph."""
    h = switch_h(n)
    c = ca.SX.sym("chi")
    hx = h(c, chi_a, chi_b)
    d1 = ca.jacobian(hx, c)
    d2 = ca.jacobian(d1, c)
    f = ca.Function("dh", [c], [hx, d1, d2]).map(chi.size)
    return tuple(np.ravel(v.full()) for v in f(chi.reshape(1, -1)))
