"""Input-constrained nonlinear MPC on the same graph (Canudas de Wit–style point stabilisation).

The prediction model is the unicycle (1) of :func:`wheelbot_cas.graph.model.unicycle`, under a
zero-order-hold input, stepped by the very RK4 Function the simulator uses
(:func:`wheelbot_cas.sim.simulate.rk4_step` of :func:`held_input`). The optional terminal cost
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
ordered stage by stage, so the one NLP suits IPOPT and fatrop (a structure-exploiting
interior point method) alike.

The closed loop (:func:`simulate_mpc`) integrates the plant with the simulator's RK4 at
``sim.dt`` between updates every ``Ts``; a failed solve is counted and the previous plan,
shifted, is applied (a safe stop v = 0 when no plan is left).
"""

from __future__ import annotations

import dataclasses
import tempfile
import time
import warnings
from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.build import compiler as cbuild
from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.scenario import Scenario, ScenarioError
from wheelbot_cas.graph import fields
from wheelbot_cas.sim.integrator import chunk, rk4_step
from wheelbot_cas.sim.result import SimulationError, SimulationResult, Trajectory, metrics

#: Extra metrics keys of an MPC closed loop (after :data:`wheelbot_cas.sim.simulate.METRIC_KEYS`).
#: ``solve_time_*`` are wall-clock seconds per control update (machine dependent).
MPC_METRIC_KEYS = (
    "solver",
    "terminal",
    "updates",
    "failed_updates",
    "status_counts",
    "iterations_total",
    "iterations_median",
    "solve_time_median",
    "solve_time_p95",
    "solve_time_max",
)
#: IPOPT options of the warm-started solves (the shifted plan and multipliers are the
#: initial point; a small barrier parameter keeps it). Halves the iterations and the
#: solve time against IPOPT's cold defaults; MUMPS without its permuting scaling takes
#: 0.94× the time, same iterations (README, "MPC").
IPOPT_WARM_OPTIONS = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-4,
    "ipopt.warm_start_bound_push": 1e-6,
    "ipopt.warm_start_mult_bound_push": 1e-6,
    "ipopt.mumps_permuting_scaling": 0,
}
#: fatrop options of the warm-started solves. fatrop takes the shifted plan as its initial
#: primal point (it has no dual warm start); a small barrier parameter and bound push keep that
#: point instead of pushing the inputs at their bounds inwards: 11 → 5 median iterations on the
#: benchmark, no failed update in the comparison suite (``mu_init = 1e-8``, push ``1e-10``: 4
#: iterations, but 2 solves of the suite hit ``max_iter``; README, "MPC").
FATROP_WARM_OPTIONS = {"mu_init": 1e-6, "bound_push": 1e-8, "bound_frac": 1e-8}
#: Optimisation flag of the compiled NLP functions (``codegen``): ``-O1`` gave the run time of
#: ``-O2`` for half its compile time (README, "MPC").
CODEGEN_FLAGS = ("-O1",)
#: Status recorded when the solver raised instead of returning.
STATUS_EXCEPTION = "exception"


@cache
def held_input() -> ca.Function:
    """The zero-order hold as a "law": ``(q, v) -> (u, ω) = v`` (input held over a step).

    Plugged into :func:`wheelbot_cas.sim.simulate.closed_loop`, it turns the simulator's RK4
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
class _Layout:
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

    def fatrop_structure(self) -> dict:
        """The ``nx``, ``nu``, ``ng``, ``N`` options of fatrop's manual structure."""
        return {
            "N": self.N,
            "nx": [5] * (self.N + 1),
            "nu": [2 + self.ns] * self.N + [self.ns],
            "ng": [5] + [self.m] * self.N,
        }


def _param_layout(m: int) -> dict[str, int]:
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


@dataclass
class _NLP:
    solver: ca.Function  # cold start (no multipliers)
    warm_solver: ca.Function  # warm start from a shifted plan and its multipliers
    layout: _Layout
    lbg: np.ndarray
    ubg: np.ndarray
    settings: MPCSettings
    functions: str  # where the NLP's functions run: "c" (compiled library) or "vm"


def compile_nlp_functions(solver: ca.Function, name: str) -> str | None:
    """The NLP functions ``solver`` evaluates, as CasADi-generated C compiled into the build cache.

    The oracle ``nlp`` and the functions the solver derived from it (``nlp_f``, ``nlp_g``,
    their derivatives, ``nlp_hess_l``) are generated
    from the solver's own (expanded) graph and compiled by
    :func:`wheelbot_cas.build.compiler.build_shared` with :data:`CODEGEN_FLAGS`; the cache
    key hashes the source and the flags, so an unchanged NLP is compiled once.

    Returns
    -------
    str or None
        Path of the shared library to pass to ``nlpsol``; ``None``, after a
        :class:`RuntimeWarning` saying why, when there is no compiler or the build fails
        (the caller then keeps the CasADi virtual machine: same operations, same results).
    """
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    cg.add(solver.oracle())  # what Function.generate_dependencies writes, into a folder of ours
    for fname in solver.get_function():
        cg.add(solver.get_function(fname))
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + "/")
        with open(f"{tmp}/{name}.c") as fh:
            src = fh.read()
    try:
        build = cbuild.build_shared(name, {f"{name}.c": src}, CODEGEN_FLAGS, strict=False)
    except (cbuild.CompilerNotFoundError, cbuild.CompileError) as err:
        warnings.warn(
            f"mpc codegen: {err}; the NLP functions run in the CasADi virtual machine instead "
            '(same results, slower; set [mpc] codegen = "vm" to silence this)',
            RuntimeWarning,
            stacklevel=2,
        )
        return None
    return str(build.path)


@cache
def build_nlp(settings: MPCSettings, n: int, m: int) -> _NLP:
    """The OCP of the module docstring as a CasADi ``nlpsol`` (IPOPT or fatrop, ``expand=True``).

    ``n`` is the switch order of (19) (used by the ``blf`` terminal), ``m`` the number
    of obstacles. Parameters p stack ``q0, target, v_prev, obstacles, beta, delta,
    chi_a, chi_b, r_safe = χ_b + margin, u_max, omega_max``. The variables and
    constraints are ordered stage by stage (:class:`_Layout`), as fatrop requires.
    """
    s = settings
    N, lay = s.N, _Layout(s.N, m, s.slack)
    sizes = _param_layout(m)
    P = ca.MX.sym("p", sum(sizes.values()))
    par, k0 = {}, 0
    for name, size in sizes.items():
        par[name] = P[k0 : k0 + size]
        k0 += size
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
    base = {"expand": True, "print_time": False, "record_time": True, "error_on_fail": False}
    functions = "vm"

    def make(name, plugin, opts, warm_opts):
        """Cold and warm solver; with ``codegen``, both on one compiled library of the functions."""
        nonlocal functions
        cold = ca.nlpsol(name, plugin, nlp, opts)
        lib = compile_nlp_functions(cold, f"wb_{name}_nlp") if s.codegen == "c" else None
        if lib is None:
            return cold, ca.nlpsol(f"{name}_warm", plugin, nlp, warm_opts)
        functions = "c"
        unexpanded = [{k: v for k, v in o.items() if k != "expand"} for o in (opts, warm_opts)]
        return ca.nlpsol(name, plugin, lib, unexpanded[0]), ca.nlpsol(f"{name}_warm", plugin, lib, unexpanded[1])

    if s.solver == "ipopt":
        opts = {
            **base,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_iter,
            "ipopt.tol": s.tol,
            "ipopt.honor_original_bounds": "yes",
        }
        solver, warm = make("mpc_ipopt", "ipopt", opts, {**opts, **IPOPT_WARM_OPTIONS})
    elif s.solver == "fatrop":
        opts = {
            **base,
            "structure_detection": "manual",
            **lay.fatrop_structure(),
            "equality": [bool(lo == hi) for lo, hi in zip(lbg, ubg, strict=True)],
            "fatrop": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol},
        }
        warm_opts = {**opts, "fatrop": {**opts["fatrop"], **FATROP_WARM_OPTIONS}}
        solver, warm = make("mpc_fatrop", "fatrop", opts, warm_opts)
    else:  # pragma: no cover - MPCSettings admits only the solvers of SOLVERS
        raise ValueError(f"unknown solver {s.solver!r}")
    return _NLP(solver, warm, lay, lbg, ubg, s, functions)


def _shift_w_indices(lay: _Layout) -> np.ndarray:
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


def _shift_g_indices(lay: _Layout) -> np.ndarray:
    """Source row of every constraint multiplier after a shift (the last stage repeated)."""
    src = np.empty(lay.n_g, int)
    for k in range(lay.N):
        src[lay.gap(k)] = lay.gap(min(k + 1, lay.N - 1))
    src[lay.path(0)] = lay.path(0)
    for k in range(1, lay.N + 1):
        src[lay.path(k)] = lay.path(min(k + 1, lay.N))
    return src


# ---------------------------------------------------------------------------
# the controller
@dataclass(frozen=True)
class UpdateLog:
    """One record per control update k (time t_k = k·Ts)."""

    t: np.ndarray  # (K,)
    v: np.ndarray  # (2, K) input applied over [t_k, t_k + Ts)
    success: np.ndarray  # (K,) bool
    status: tuple[str, ...]
    iterations: np.ndarray  # (K,) int
    solve_time: np.ndarray  # (K,) wall-clock seconds of the solver call


class _BufferedCall:
    """A solver ``Function`` called on numpy arrays bound once (CasADi ``Function.buffer``).

    The inputs are copied into arrays the Function reads in place, and its outputs are
    written into arrays of ours, so a call converts no ``DM``: with the keyword call
    ``solver(x0=..., ...)`` the conversions of 8 inputs and 3 outputs cost ~0.4 ms per
    solve, a third of a warm fatrop solve (README, "MPC"). ``fixed`` inputs (the bounds)
    are set once; inputs not passed to a call are zero (the multipliers of a cold start).
    """

    def __init__(self, solver: ca.Function, fixed: dict[str, np.ndarray]):
        self._buffer, self._eval = solver.buffer()
        self._args = {solver.name_in(i): np.zeros(solver.nnz_in(i)) for i in range(solver.n_in())}
        self._res = {solver.name_out(i): np.zeros(solver.nnz_out(i)) for i in range(solver.n_out())}
        self._fixed = set(fixed)
        self._totals: dict = {}
        self._t_wall = 0.0
        for name, value in fixed.items():
            self._args[name][:] = value
        for i, arr in enumerate(self._args.values()):
            self._buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self._res.values()):
            self._buffer.set_res(i, memoryview(arr))

    def __call__(self, **inputs: np.ndarray) -> dict[str, np.ndarray]:
        """Evaluate with ``inputs`` (the others: fixed or zero); returns copies of the outputs."""
        for name, arr in self._args.items():
            if name in inputs:
                arr[:] = inputs[name]
            elif name not in self._fixed:
                arr[:] = 0.0
        t0 = time.perf_counter()
        self._eval()
        self._t_wall = time.perf_counter() - t0
        return {name: arr.copy() for name, arr in self._res.items()}

    def stats(self) -> dict:
        """The solver's ``stats()`` of the last call, as the keyword call would report them.

        The buffer has its own solver memory, whose ``n_call_*``, ``t_wall_*`` and
        ``t_proc_*`` counters add up over the calls and whose ``t_wall_total`` stays 0:
        the counters are returned as differences to the previous call, ``t_wall_total``
        as the wall time of the evaluation. (With compiled functions CasADi keeps the
        counters with the solver, so a call of it by another path in between is counted in.)
        """
        st = self._buffer.stats()
        totals = {k: v for k, v in st.items() if k.startswith(("n_call_", "t_wall_", "t_proc_"))}
        st.update({k: v - self._totals.get(k, 0) for k, v in totals.items()})
        self._totals = totals
        st["t_wall_total"] = self._t_wall
        return st


class MPCController:
    """Receding-horizon controller for one scenario (law ``mpc``).

    Call :meth:`update` with the measured state and the input applied before; it solves
    the OCP, and returns the first input of the plan. A failed or non-converged solve
    (or an exception) is counted; the previous plan, shifted, is applied instead, or
    v = 0 (safe stop) when no plan is left.
    """

    def __init__(self, scenario: Scenario, settings: MPCSettings | None = None):
        if scenario.law != "mpc":
            raise ScenarioError("law", f"must be 'mpc' for the MPC controller, got {scenario.law!r}", scenario.source)
        if settings is not None and settings != scenario.mpc:  # re-validated with them (mpc.Ts vs sim.dt)
            scenario = dataclasses.replace(scenario, mpc=settings)
        s = scenario.mpc
        self.scenario, self.settings = scenario, s
        m = len(scenario.obstacles)
        self.nlp = build_nlp(s, scenario.field.n, m)
        lay = self.nlp.layout
        self._fixed = self._fixed_params(scenario, s)
        self.lbw = np.full(lay.n_w, -np.inf)
        self.ubw = np.full(lay.n_w, np.inf)
        for k in range(s.N):
            self.lbw[lay.v(k)] = [-scenario.robot.u_max, -scenario.robot.omega_max]
            self.ubw[lay.v(k)] = [scenario.robot.u_max, scenario.robot.omega_max]
        for k in range(s.N + 1):
            self.lbw[lay.s(k)] = 0.0
        self.ubw[lay.s(0)] = 0.0  # node 0 has no obstacle constraint
        bounds = {"lbx": self.lbw, "ubx": self.ubw, "lbg": self.nlp.lbg, "ubg": self.nlp.ubg}
        self._calls = {
            "cold": _BufferedCall(self.nlp.solver, bounds),
            "warm": _BufferedCall(self.nlp.warm_solver, bounds),
        }
        self._w_src = _shift_w_indices(lay)
        self._g_src = _shift_g_indices(lay)
        self.last_stats: dict = {}  # the solver's stats() of the last solve
        self._plan: np.ndarray | None = None  # decision vector valid at the *current* update
        self._lam: tuple[np.ndarray, np.ndarray] | None = None
        self._plan_age = 0

    @staticmethod
    def _fixed_params(sc: Scenario, s: MPCSettings) -> np.ndarray:
        m = len(sc.obstacles)
        obstacles = np.array([[o.x for o in sc.obstacles], [o.y for o in sc.obstacles]]).reshape(2, m)
        nan_free = lambda x: 0.0 if np.isnan(x) else x  # noqa: E731  (unused field entries: no obstacles)
        return np.concatenate(
            [
                np.asarray(sc.target, float),
                np.ravel(obstacles, order="F"),
                [nan_free(o.beta) for o in sc.obstacles],
                [nan_free(o.delta) for o in sc.obstacles],
                [nan_free(sc.field.chi_a), nan_free(sc.field.chi_b), nan_free(sc.field.chi_b) + s.margin],
                [sc.robot.u_max, sc.robot.omega_max],
            ]
        )

    def params(self, q: np.ndarray, v_prev: np.ndarray) -> np.ndarray:
        """The NLP parameter vector for state ``q`` and previous input ``v_prev``."""
        f = self._fixed
        return np.concatenate([q, f[:2], v_prev, f[2:]])

    def cold_guess(self, q: np.ndarray) -> np.ndarray:
        """The state held over the horizon, zero inputs, zero slacks (feasible outside the margin)."""
        lay = self.nlp.layout
        w = np.zeros(lay.n_w)
        for k in range(lay.N + 1):
            w[lay.q(k)] = q
        return w

    def shift(self, w: np.ndarray) -> np.ndarray:
        """Plan ``w`` moved one interval on: drop the first stage, repeat the last input.

        The appended last state is the prediction of the repeated input.
        """
        lay, s = self.nlp.layout, self.settings
        src = self._w_src
        out = np.where(src >= 0, w[np.maximum(src, 0)], 0.0)
        v_last = w[lay.v(lay.N - 1)]
        q_next = prediction_step(s.substeps)(w[lay.q(lay.N)], v_last, s.Ts).full().ravel()
        out[lay.x(lay.N)] = np.concatenate([q_next, v_last])
        return out

    def shift_multipliers_x(self, lam: np.ndarray) -> np.ndarray:
        """Bound multipliers moved one interval on (the index map of :meth:`shift`)."""
        src = self._w_src.copy()
        lay = self.nlp.layout
        src[lay.x(lay.N)] = lay.x(lay.N)
        return lam[src]

    def shift_multipliers_g(self, lam: np.ndarray) -> np.ndarray:
        """Constraint multipliers moved one interval on, stage by stage (last stage repeated)."""
        return lam[self._g_src]

    def solve(self, w0: np.ndarray, p: np.ndarray, lam_x0=None, lam_g0=None):
        """One NLP solve; returns (w, lam_x, lam_g, success, status, iterations)."""
        if lam_x0 is None:
            call = self._calls["cold"]
            res = call(x0=w0, p=p)
        else:
            call = self._calls["warm"]
            res = call(x0=w0, p=p, lam_x0=lam_x0, lam_g0=lam_g0)
        st = self.last_stats = call.stats()
        raw = st.get("return_status", "unknown")
        status = raw if isinstance(raw, str) else f"{self.settings.solver} return code {raw}"
        iters = int(st.get("iter_count", -1))
        w = res["x"]
        success = bool(st.get("success", False)) and bool(np.all(np.isfinite(w)))
        return w, res["lam_x"], res["lam_g"], success, status, iters

    def update(self, q: np.ndarray, v_prev: np.ndarray) -> tuple[np.ndarray, bool, str, int, float]:
        """Solve at state ``q``; returns (v, success, status, iterations, solve wall time [s])."""
        s = self.settings
        q = np.asarray(q, float)
        warm = s.warm_start and self._plan is not None
        w0 = self._plan.copy() if warm else self.cold_guess(q)
        if warm:
            w0[self.nlp.layout.q(0)] = q
        lam = self._lam if (warm and s.warm_duals and self._lam is not None) else (None, None)
        t0 = time.perf_counter()
        try:
            w, lam_x, lam_g, success, status, iters = self.solve(w0, self.params(q, v_prev), *lam)
        except RuntimeError:
            w, lam_x, lam_g, success, status, iters = None, None, None, False, STATUS_EXCEPTION, -1
        elapsed = time.perf_counter() - t0
        lay = self.nlp.layout
        if success:
            self._plan_age = 0
            v = w[lay.v(0)].copy()
            self._plan = self.shift(w)
            self._lam = (self.shift_multipliers_x(lam_x), self.shift_multipliers_g(lam_g))
        elif self._plan is not None and self._plan_age < lay.N - 1:
            self._plan_age += 1
            v = self._plan[lay.v(0)].copy()
            self._plan = self.shift(self._plan)
            self._lam = None
        else:
            v = np.zeros(2)  # safe stop: no plan left
            self._plan = None
            self._lam = None
        return v, success, status, iters, elapsed


# ---------------------------------------------------------------------------
# closed loop
@dataclass(frozen=True)
class MPCSimulationResult(SimulationResult):
    """A :class:`~wheelbot_cas.sim.simulate.SimulationResult` plus the per-update log."""

    log: UpdateLog | None = None


def simulate_mpc(
    scenario: Scenario, settings: MPCSettings | None = None, controller: MPCController | None = None
) -> MPCSimulationResult:
    """Receding-horizon closed loop of ``scenario`` (law ``mpc``).

    The plant is the simulator's RK4 of (1) at ``sim.dt`` with the input held between
    updates every ``Ts`` (zero-order hold); samples t_k = k·dt as for every other law.

    Returns
    -------
    MPCSimulationResult
        Trajectory and metrics (:data:`~wheelbot_cas.sim.simulate.METRIC_KEYS` followed by
        :data:`MPC_METRIC_KEYS`), and the per-update log; its scenario carries the
        settings the controller ran with.

    Raises
    ------
    ScenarioError
        ``mpc.Ts`` when the settings' Ts is not a positive multiple of ``sim.dt``
        (checked by :class:`~wheelbot_cas.config.scenario.Scenario`, re-validated with them).
    """
    ctrl = controller or MPCController(scenario, settings)
    s = ctrl.settings
    if s != scenario.mpc:  # run with the controller's settings: Scenario re-validates them (mpc.Ts vs sim.dt)
        scenario = dataclasses.replace(scenario, mpc=s)
    sim = scenario.sim
    n_per = scenario.samples_per_update
    steps = sim.steps
    X = np.empty((3, steps + 1))
    X[:, 0] = scenario.start
    Vs = np.empty((2, steps + 1))
    v_prev = np.zeros(2)
    rec = {"t": [], "v": [], "success": [], "status": [], "iterations": [], "solve_time": []}
    k = 0
    while k < steps:
        v, ok, status, iters, elapsed = ctrl.update(X[:, k], v_prev)
        for key, val in zip(rec, (k * sim.dt, v, ok, status, iters, elapsed), strict=True):
            rec[key].append(val)
        n = min(n_per, steps - k)
        block = chunk(held_input(), n)(X[:, k], v, sim.dt).full()
        if not np.all(np.isfinite(block)):
            raise SimulationError(f"{scenario.name}: the state became non-finite after t = {k * sim.dt:.6g} s")
        X[:, k + 1 : k + 1 + n] = block
        Vs[:, k : k + n] = v[:, None]
        v_prev = v
        k += n
    Vs[:, steps] = v_prev
    t = np.arange(steps + 1) * sim.dt
    traj = Trajectory(t, X[0], X[1], X[2], Vs[0], Vs[1], np.zeros((0, steps + 1)))
    log = UpdateLog(
        t=np.array(rec["t"]),
        v=np.array(rec["v"]).T.reshape(2, -1),
        success=np.array(rec["success"], bool),
        status=tuple(rec["status"]),
        iterations=np.array(rec["iterations"], int),
        solve_time=np.array(rec["solve_time"]),
    )
    met = metrics(scenario, traj)
    met.update(mpc_metrics(s, log))
    return MPCSimulationResult(scenario, traj, met, log)


def mpc_metrics(s: MPCSettings, log: UpdateLog) -> dict:
    """The :data:`MPC_METRIC_KEYS` of a run: solver, terminal, update counts, status counts, times.

    The iteration counts are over the solves that returned (a solver that raised has no count).
    """
    counts: dict[str, int] = {}
    for st in log.status:
        counts[st] = counts.get(st, 0) + 1
    times = log.solve_time
    its = log.iterations[log.iterations >= 0]
    return {
        "solver": s.solver,
        "terminal": s.terminal,
        "updates": int(log.t.size),
        "failed_updates": int(np.count_nonzero(~log.success)),
        "status_counts": dict(sorted(counts.items())),
        "iterations_total": int(np.sum(its)),
        "iterations_median": float(np.median(its)) if its.size else None,
        "solve_time_median": float(np.median(times)) if times.size else None,
        "solve_time_p95": float(np.percentile(times, 95)) if times.size else None,
        "solve_time_max": float(np.max(times)) if times.size else None,
    }
