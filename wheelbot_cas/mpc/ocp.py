"""The optimal control problem of the MPC, as one NLP over CasADi expressions of the graph.

The prediction model is the unicycle (1) of :func:`wheelbot_cas.graph.model.unicycle`, under a
zero-order-hold input, stepped by the very RK4 Function the simulator uses
(:func:`wheelbot_cas.sim.integrator.rk4_step` of :func:`held_input`). The optional terminal cost
is the BLF V of (21), :func:`wheelbot_cas.graph.fields.blf`, the Function the avoidance law (22)
descends. Nothing here re-states a model or field formula.

Optimal control problem at every update (multiple shooting, N intervals of Ts)::

    min  Σ_{k<N} [ w_pos·½‖p_k − q_p‖² + w_u (u_k/u_max)² + w_ω (ω_k/ω_max)²
                   + w_du ((u_k − u_{k−1})/u_max)² + w_dω ((ω_k − ω_{k−1})/ω_max)² ]
         + terminal(q_N)  [+ w_slack Σ (s + s²)]
    s.t. q_0 = q(t),  q_{k+1} = RK4(q_k, v_k, Ts),  |u_k| ≤ u_max,  |ω_k| ≤ ω_max,
         χᵢ(q_k)² ≥ (χ_b + margin)² [− s_{k,i}],  k = 1 … N,

with terminal(q) = w_T·½‖p − q_p‖² (``quadratic``) or w_T·V(q) (``blf``). The previous
input is carried as a lifted state x̃_k = (q_k, v_{k−1}), and variables and constraints are
ordered stage by stage (:class:`Layout`), so the one NLP suits IPOPT and fatrop (a
structure-exploiting interior point method) alike. The solvers are built from it in
:mod:`wheelbot_cas.mpc.solvers`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.mpc_solvers import StageStructure
from wheelbot_cas.graph import fields
from wheelbot_cas.sim.integrator import rk4_step


@cache
def held_input() -> ca.Function:
    """The zero-order hold as a "law": ``(q, v) -> (u, ω) = v`` (input held over a step).

    Plugged into :func:`wheelbot_cas.sim.integrator.chunk`, it turns the simulator's RK4
    into the RK4 of the unicycle (1) under a constant input.
    """
    q = ca.SX.sym("q", 3)
    v = ca.SX.sym("v", 2)
    return ca.Function("zoh", [q, v], [v[0], v[1]], ["q", "v"], ["u", "omega"])


@cache
def prediction_step(substeps: int) -> ca.Function:
    """``(q, v, Ts) -> q_next``: ``substeps`` RK4 steps of (1) with v held, from the simulator's RK4."""
    step = rk4_step(held_input())
    q, v, Ts = ca.SX.sym("q", 3), ca.SX.sym("v", 2), ca.SX.sym("Ts")
    x = q
    for _ in range(substeps):
        x = step(x, v, Ts / substeps)
    return ca.Function(f"predict_rk4x{substeps}", [q, v, Ts], [x], ["q", "v", "Ts"], ["q_next"])


# ---------------------------------------------------------------------------
# the NLP
@dataclass(frozen=True)
class Layout:
    """Index sets of the decision vector w and of the constraint vector g (fatrop's stage order).

    Stage k = 0 … N−1 holds the lifted state x̃_k = (q_k, v_{k−1}) (5; v_{−1} is the input
    applied before the update, so the input-rate cost stays inside a stage), the input
    v_k (2) and, with slacks, s_k (m, the slack of node k; s_0 is fixed to 0); stage N
    holds x̃_N (and s_N). g, per stage k < N: the gap x̃_{k+1} − (RK4(q_k, v_k), v_k) (5),
    then the stage's own constraints: x̃_0 = (q(t), v_prev) (5) for k = 0, the obstacle
    constraints at q_k (m) for k ≥ 1; then the obstacle constraints at q_N (m).
    """

    N: int
    m: int
    slack: bool

    @property
    def ns(self) -> int:
        return self.m if self.slack else 0

    @property
    def stage(self) -> int:
        return 7 + self.ns

    @property
    def n_w(self) -> int:
        return self.N * self.stage + 5 + self.ns

    def x(self, k: int) -> np.ndarray:
        """Lifted state x̃_k = (q_k, v_{k−1})."""
        return np.arange(k * self.stage, k * self.stage + 5)

    def q(self, k: int) -> np.ndarray:
        return self.x(k)[:3]

    def v(self, k: int) -> np.ndarray:
        if not 0 <= k < self.N:
            raise IndexError(k)
        return np.arange(k * self.stage + 5, k * self.stage + 7)

    def s(self, k: int) -> np.ndarray:
        start = k * self.stage + (7 if k < self.N else 5)
        return np.arange(start, start + self.ns)

    def gap(self, k: int) -> np.ndarray:
        start = 5 * k + 5 + self.m * max(k - 1, 0) if k > 0 else 0
        return np.arange(start, start + 5)

    def path(self, k: int) -> np.ndarray:
        """Rows of stage k's own constraints (x̃_0 fixing for k = 0, obstacles at q_k otherwise)."""
        if k == 0:
            return np.arange(5, 10)
        start = 10 + (k - 1) * (5 + self.m) + (5 if k < self.N else 0)
        return np.arange(start, start + self.m)

    @property
    def n_g(self) -> int:
        return 10 + (self.N - 1) * (5 + self.m) + self.m

    def structure(self, lbg: np.ndarray, ubg: np.ndarray) -> StageStructure:
        """The stage structure (fatrop's ``N``, ``nx``, ``nu``, ``ng``, ``equality``) for bounds ``lbg``, ``ubg``."""
        return StageStructure(
            N=self.N,
            nx=(5,) * (self.N + 1),
            nu=(2 + self.ns,) * self.N + (self.ns,),
            ng=(5,) + (self.m,) * self.N,
            equality=tuple(bool(lo == hi) for lo, hi in zip(lbg, ubg, strict=True)),
        )


def param_layout(m: int) -> dict[str, int]:
    """Sizes of the NLP parameters p, in their order (see :func:`build_ocp`)."""
    return {
        "q0": 3,
        "target": 2,
        "v_prev": 2,
        "obstacles": 2 * m,
        "beta": m,
        "delta": m,
        "chi_a": 1,
        "chi_b": 1,
        "r_safe": 1,
        "u_max": 1,
        "omega_max": 1,
    }


def param_offsets(m: int) -> dict[str, int]:
    """Where each NLP parameter of :func:`param_layout` starts in p (its index of the first element)."""
    sizes = param_layout(m)
    return dict(zip(sizes, np.cumsum([0, *sizes.values()]).tolist(), strict=False))


@dataclass(frozen=True, eq=False)
class OCP:
    """The NLP of one OCP: ``nlp`` (``x``, ``p``, ``f``, ``g`` for ``nlpsol``), its layout and constraint bounds."""

    nlp: dict
    layout: Layout
    lbg: np.ndarray
    ubg: np.ndarray

    @property
    def structure(self) -> StageStructure:
        """The stage structure of the NLP (:meth:`Layout.structure`)."""
        return self.layout.structure(self.lbg, self.ubg)


def build_ocp(settings: MPCSettings, n: int, m: int) -> OCP:
    """The OCP of the module docstring as an NLP of MX expressions (not yet a solver).

    ``n`` is the switch order of (19) (used by the ``blf`` terminal), ``m`` the number
    of obstacles. Parameters p stack ``q0, target, v_prev, obstacles, beta, delta,
    chi_a, chi_b, r_safe = χ_b + margin, u_max, omega_max``. The variables and
    constraints are ordered stage by stage (:class:`Layout`), as fatrop requires.
    """
    s = settings
    N, lay = s.N, Layout(s.N, m, s.slack)
    sizes, starts = param_layout(m), param_offsets(m)
    P = ca.MX.sym("p", sum(sizes.values()))
    par = {name: P[starts[name] : starts[name] + size] for name, size in sizes.items()}
    obstacles = ca.reshape(par["obstacles"], 2, m)
    W = ca.MX.sym("w", lay.n_w)
    F = prediction_step(s.substeps)
    u_max, omega_max = par["u_max"], par["omega_max"]

    residuals = []  # least-squares terms: cost = Σ r² (+ linear slack term)
    linear = 0
    g: list = [None] * lay.n_g
    lbg, ubg = np.zeros(lay.n_g), np.zeros(lay.n_g)

    def put(rows, expr, lower, upper):
        for j, row in enumerate(rows):
            g[row] = expr[j]
            lbg[row], ubg[row] = lower, upper

    def obstacle_rows(k):
        nonlocal linear
        qk = W[lay.q(k)]
        cons = []
        for i in range(m):
            con = ca.sumsqr(qk[:2] - obstacles[:, i]) - par["r_safe"] ** 2
            if s.slack:
                sk = W[lay.s(k)[i]]
                con = con + sk
                residuals.append(np.sqrt(s.w_slack) * sk)
                linear += s.w_slack * sk
            cons.append(con)
        put(lay.path(k), cons, 0.0, np.inf)

    for k in range(N):
        xk, vk = W[lay.x(k)], W[lay.v(k)]
        qk, v_before = xk[:3], xk[3:]
        if k > 0:
            residuals.append(np.sqrt(s.w_pos / 2) * (qk[:2] - par["target"]))
        residuals += [
            np.sqrt(s.w_u) * vk[0] / u_max,
            np.sqrt(s.w_omega) * vk[1] / omega_max,
            np.sqrt(s.w_du) * (vk[0] - v_before[0]) / u_max,
            np.sqrt(s.w_domega) * (vk[1] - v_before[1]) / omega_max,
        ]
        gap = W[lay.x(k + 1)] - ca.vertcat(F(qk, vk, s.Ts), vk)
        put(lay.gap(k), ca.vertsplit(gap), 0.0, 0.0)
        if k == 0:
            put(lay.path(0), ca.vertsplit(xk - ca.vertcat(par["q0"], par["v_prev"])), 0.0, 0.0)
        else:
            obstacle_rows(k)
    obstacle_rows(N)
    qN = W[lay.q(N)]
    if s.terminal == "quadratic":
        residuals.append(np.sqrt(s.w_terminal / 2) * (qN[:2] - par["target"]))
        terminal = 0
    else:
        V = fields.blf(n, m)
        terminal = s.w_terminal * V(
            qN[:2], par["target"], obstacles, par["beta"], par["delta"], par["chi_a"], par["chi_b"]
        )
    r = ca.vertcat(*residuals)
    f = ca.sumsqr(r) + linear + terminal
    nlp = {"x": W, "p": P, "f": f, "g": ca.vertcat(*g)}
    return OCP(nlp, lay, lbg, ubg)


def as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """``idx`` as a slice when it is a contiguous ascending run (indexing with it is then a view and
    costs no index array per call; a stage's x̃_k, q_k, v_k are), else ``idx`` itself."""
    idx = np.asarray(idx, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def shift_w_indices(lay: Layout) -> np.ndarray:
    """Source index of every entry of the shifted w (−1: the predicted last state)."""
    src = np.empty(lay.n_w, int)
    for k in range(lay.N):
        src[lay.x(k)] = lay.x(k + 1)
        src[lay.v(k)] = lay.v(min(k + 1, lay.N - 1))
    src[lay.s(0)] = lay.s(0)  # fixed to 0
    for k in range(1, lay.N + 1):
        src[lay.s(k)] = lay.s(min(k + 1, lay.N))
    src[lay.x(lay.N)] = -1
    return src


def splice_indices(lay: Layout, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Source indices (of w, of the constraint multipliers) of a plan spliced at node ``j`` (0 ≤ j < N).

    Stages k < j are the plan's stages k + 1 (the head shifted on, as :func:`shift_w_indices`), stages
    k ≥ j its own stages k (the tail kept in place: anchored to the horizon's end, not to time). Node j's
    lifted state x̃_j therefore appears twice, as stages j − 1 and j, and the one gap between them is off by
    the plan's motion over interval j, x̃_{j+1} − x̃_j (exact where the plan rests there); j = 0 is the plan
    itself (its initial state off by the motion over interval 0). The multipliers follow the same map; the
    gap into stage j keeps the costate of x̃_j (the plan's gap j − 1).

    Two ``np.where`` on the maps of :func:`_splice_maps` (made once per layout): built stage by stage for
    every call, the maps took 0.2–1 ms, and ``linearisation = "spliced"`` met a new node on 39 of the
    benchmark's 100 updates (session 13).
    """
    if not 0 <= j < lay.N:
        raise IndexError(j)
    w_src, w_at, g_src, g_at = _splice_maps(lay)
    return np.where(w_at <= j, w_src, np.arange(lay.n_w)), np.where(g_at <= j, g_src, np.arange(lay.n_g))


@cache
def _splice_maps(lay: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per entry of w and of g: its source in the shifted head (the next stage's entry) and the least node
    j at which :func:`splice_indices` takes it from there (N: never; stage k's entries move from j = k + 1
    on, the gap of stage k from j = k + 2 on, s_0 and the x̃₀ rows never). Read only (cached)."""
    w_src, w_at = np.arange(lay.n_w), np.full(lay.n_w, lay.N)
    g_src, g_at = np.arange(lay.n_g), np.full(lay.n_g, lay.N)
    for k in range(lay.N - 1):
        for a, b in ((lay.x(k), lay.x(k + 1)), (lay.v(k), lay.v(k + 1))):
            w_src[a], w_at[a] = b, k + 1
        if k >= 1:
            w_src[lay.s(k)], w_at[lay.s(k)] = lay.s(k + 1), k + 1
            g_src[lay.path(k)], g_at[lay.path(k)] = lay.path(k + 1), k + 1
        if k + 1 < lay.N - 1:
            g_src[lay.gap(k)], g_at[lay.gap(k)] = lay.gap(k + 1), k + 2
    for a in (w_src, w_at, g_src, g_at):
        a.flags.writeable = False
    return w_src, w_at, g_src, g_at


def shift_g_indices(lay: Layout) -> np.ndarray:
    """Source row of every constraint multiplier after a shift (the last stage repeated)."""
    src = np.empty(lay.n_g, int)
    for k in range(lay.N):
        src[lay.gap(k)] = lay.gap(min(k + 1, lay.N - 1))
    src[lay.path(0)] = lay.path(0)
    for k in range(1, lay.N + 1):
        src[lay.path(k)] = lay.path(min(k + 1, lay.N))
    return src


# ---------------------------------------------------------------------------
