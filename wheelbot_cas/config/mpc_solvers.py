"""The NLP solvers of the MPC: one record per solver, and the registry :data:`SOLVER_RECORDS`.

A record is plain data and pure functions of plain data (no CasADi import): the CasADi
``nlpsol`` plugin, the options of a cold and of a warm-started solve built from the
:class:`~wheelbot_cas.config.mpc_settings.MPCSettings` and the NLP's stage structure, how to
read a solve's status, iterations and timings from the solver's ``stats()``, and its entry in
the comparison benchmark. Everything else derives from the registry: the ``solver`` values
``MPCSettings`` admits, the solvers ``mpc`` builds, the MPC controllers and benchmark variants
of ``wheelbot-cas compare``, and their targets.

The records sit in the config layer, below :mod:`wheelbot_cas.mpc`, because the settings
validate ``solver`` against them when a scenario is loaded (without building a CasADi graph);
the layer above instantiates them (:mod:`wheelbot_cas.mpc.solvers`). Adding a solver is adding
one record here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol


class SolverLimits(Protocol):
    """What a record's options read from the settings (:class:`MPCSettings` has them)."""

    max_iter: int
    max_iter_warm: int
    tol: float
    max_solve_time: float
    qp_tol: float


@dataclass(frozen=True)
class StageStructure:
    """The NLP's stage structure, as a structure-exploiting solver needs it (fatrop's manual structure).

    ``N`` stages; per stage k the state size ``nx[k]`` (k = 0 … N), input size ``nu[k]``
    and number of the stage's own constraints ``ng[k]``; ``equality[i]`` says whether
    constraint row i has equal lower and upper bounds.
    """

    N: int
    nx: tuple[int, ...]
    nu: tuple[int, ...]
    ng: tuple[int, ...]
    equality: tuple[bool, ...]


#: The NLP functions whose ``t_wall_<name>`` CasADi's ``nlpsol`` stats report (any plugin);
#: summed into :attr:`SolveStats.time_functions`.
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


@dataclass(frozen=True)
class SolveStats:
    """What one solve reports, read from the solver's ``stats()`` by :meth:`SolverRecord.read`."""

    success: bool
    status: str  # the solver's return status (a number: "<solver> return code <n>")
    iterations: int  # -1 when the stats hold none
    time_solver: float | None  # wall time inside the solver [s]
    time_functions: float | None  # wall time in the NLP functions (Σ of NLP_FUNCTIONS) [s]
    time_linsol: float | None  # wall time in the linear algebra, where the solver reports it [s]


@dataclass(frozen=True)
class SolverRecord:
    """One NLP solver of the MPC.

    Parameters
    ----------
    name : str
        The ``[mpc] solver`` value.
    plugin : str
        CasADi ``nlpsol`` plugin.
    label : str
        Display name (in the comparison's controller descriptions).
    description : str
        One line: what the solver is.
    group : str
        The option under which the plugin's own options are passed (``nlpsol(..., {group: {...}})``).
    plugin_options : callable
        ``(settings, structure) -> dict``: the plugin's own options of a cold solve.
    solver_options : callable
        ``(settings, structure) -> dict``: ``nlpsol`` options besides the common ones and ``group``.
    warm_options : mapping
        The plugin's own options changed for the warm-started solves.
    linsol_time : callable
        ``stats -> seconds or None``: time in the linear algebra, where the stats report it.
    bench_target : float
        Target median solve time of the benchmark (N = 40, two obstacles) [s].
    bench_variants : tuple of (str, dict)
        The solver's variants in the benchmark: (label, ``[mpc]`` overrides besides ``solver``).
    kind : {"nlpsol", "rti"}
        ``nlpsol``: ``plugin`` is a CasADi NLP solver run to convergence at every update.
        ``rti``: a real-time iteration (one SQP step per update, :mod:`wheelbot_cas.mpc.rti`);
        ``plugin`` is the CasADi QP solver (``conic``) of the step, ``options`` its options.
    """

    name: str
    plugin: str
    label: str
    description: str
    group: str
    plugin_options: Callable[[SolverLimits, StageStructure], dict]
    warm_options: Mapping[str, object]
    bench_target: float
    bench_variants: tuple[tuple[str, Mapping[str, object]], ...]
    solver_options: Callable[[SolverLimits, StageStructure], dict] = lambda _s, _st: {}
    linsol_time: Callable[[dict], float | None] = lambda _stats: None
    kind: str = "nlpsol"

    def options(self, settings: SolverLimits, structure: StageStructure, *, warm: bool) -> dict:
        """``nlpsol`` options of this solver (without the common ones such as ``expand``)."""
        own = self.plugin_options(settings, structure)
        if warm:
            own = {**own, **self.warm_options}
            if settings.max_iter_warm and "max_iter" in own:  # the warm solves' own cap
                own["max_iter"] = settings.max_iter_warm
        return {**self.solver_options(settings, structure), self.group: own}

    def read(self, stats: dict) -> SolveStats:
        """Status, iterations and timings of one solve from the solver's ``stats()``."""
        raw = stats.get("return_status", "unknown")
        functions = [stats.get(f"t_wall_{f}") for f in NLP_FUNCTIONS]
        return SolveStats(
            success=bool(stats.get("success", False)),
            status=raw if isinstance(raw, str) else f"{self.name} return code {raw}",
            iterations=int(stats.get("iter_count", -1)),
            time_solver=stats.get("t_wall_total"),
            time_functions=None if None in functions else sum(functions),
            time_linsol=self.linsol_time(stats),
        )


#: Options of the solvers that end a solve on the clock (wall or CPU time) instead of an iteration
#: count: a record passes one only through :func:`wall_clock_limit`, so it is absent unless
#: ``[mpc] max_solve_time`` > 0 (a real-time run). Tests check no regenerated report's solver has one.
CLOCK_OPTIONS = ("max_wall_time", "max_cpu_time", "max_solve_time", "max_time")


def wall_clock_limit(settings: SolverLimits, option: str) -> dict:
    """``{option: settings.max_solve_time}`` with a limit set, else ``{}`` (the solver's default: none).

    With no limit the iteration limits alone end a solve, so its result does not depend on the
    machine or its load (README, "MPC").
    """
    if option not in CLOCK_OPTIONS:
        raise ValueError(f"{option!r} is not one of the clock options {CLOCK_OPTIONS}")
    return {option: settings.max_solve_time} if settings.max_solve_time > 0 else {}


#: IPOPT options of the warm-started solves (the shifted plan and multipliers are the
#: initial point; a small barrier parameter keeps it). Halves the iterations and the
#: solve time against IPOPT's cold defaults; MUMPS without its permuting scaling takes
#: 0.94× the time, same iterations (README, "MPC").
IPOPT_WARM_OPTIONS = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-4,
    "warm_start_bound_push": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
    "mumps_permuting_scaling": 0,
}
#: fatrop options of the warm-started solves. fatrop takes the shifted plan as its initial
#: primal point (it has no dual warm start); a small barrier parameter and bound push keep that
#: point instead of pushing the inputs at their bounds inwards: 11 → 5 median iterations on the
#: benchmark, no failed update in the comparison suite (``mu_init = 1e-8``, push ``1e-10``: 4
#: iterations, but 2 solves of the suite hit ``max_iter``; README, "MPC").
FATROP_WARM_OPTIONS = {"mu_init": 1e-6, "bound_push": 1e-8, "bound_frac": 1e-8}

IPOPT = SolverRecord(
    name="ipopt",
    plugin="ipopt",
    label="IPOPT",
    description="IPOPT: general sparse interior point (MUMPS), primal-dual warm start",
    group="ipopt",
    plugin_options=lambda s, _st: {
        "print_level": 0,
        "sb": "yes",
        "max_iter": s.max_iter,
        "tol": s.tol,
        "honor_original_bounds": "yes",
        **wall_clock_limit(s, "max_wall_time"),
    },
    warm_options=IPOPT_WARM_OPTIONS,
    bench_target=5e-3,
    bench_variants=(
        ("warm primal-dual (default)", {}),
        ("warm primal-dual, VM functions", {"codegen": "vm"}),
        ("warm primal only", {"warm_duals": False}),
        ("cold (state held)", {"warm_start": False}),
    ),
)

FATROP = SolverRecord(
    name="fatrop",
    plugin="fatrop",
    label="fatrop",
    description="fatrop: interior point exploiting the stage structure (manual), primal warm start only",
    group="fatrop",
    plugin_options=lambda s, _st: {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol},
    solver_options=lambda _s, st: {
        "structure_detection": "manual",
        "N": st.N,
        "nx": list(st.nx),
        "nu": list(st.nu),
        "ng": list(st.ng),
        "equality": list(st.equality),
    },
    warm_options=FATROP_WARM_OPTIONS,
    linsol_time=lambda stats: stats["fatrop"]["compute_sd_time"] if "fatrop" in stats else None,
    bench_target=1e-3,  # the 1 ms target was set for "the SQP path"
    bench_variants=(
        ("warm", {}),
        ("warm, VM functions", {"codegen": "vm"}),
        ("warm, fatrop's default options (warm_duals = false)", {"warm_duals": False}),
        ("warm, max_iter_warm = 10 (then the shifted plan)", {"max_iter_warm": 10}),
    ),
)

#: HPIPM's residual tolerances (stationarity, equalities, inequalities, complementarity): the RTI's QP
#: takes ``[mpc] qp_tol`` for all four (``tol`` when it is 0).
HPIPM_TOLERANCES = ("res_g_max", "res_b_max", "res_d_max", "res_m_max")

RTI = SolverRecord(
    name="rti",
    plugin="hpipm",
    label="RTI (HPIPM)",
    description="real-time iteration: one SQP step per update (exact Hessian, modified Cholesky per stage), "
    "QP by HPIPM; cold start by IPOPT",
    group="hpipm",
    plugin_options=lambda s, _st: {
        "mode": "speed",
        "iter_max": s.max_iter,
        **dict.fromkeys(HPIPM_TOLERANCES, s.qp_tol or s.tol),
    },
    solver_options=lambda _s, st: {
        "N": st.N,
        "nx": list(st.nx),
        "nu": list(st.nu),
        "ng": list(st.ng),
        "print_time": False,
        "error_on_fail": False,
    },
    warm_options={},
    bench_target=0.5e-3,
    bench_variants=(
        ("(default: 5 intervals per QP stage, spliced linearisation)", {}),
        ("VM functions", {"codegen": "vm"}),
        ("no condensing (condensing = 1)", {"condensing": 1}),
        ("10 intervals per QP stage", {"condensing": 10}),
        ("reduced-Hessian projection (convexify = reduced)", {"convexify": "reduced"}),
        (
            "reduced-Hessian projection, up to 2 QPs per update where indefinite (rti_iterations = 2)",
            {"convexify": "reduced", "rti_iterations": 2},
        ),
        (
            "linearised at the shifted or unshifted plan by KKT residual (linearisation = residual)",
            {"linearisation": "residual"},
        ),
        (
            "linearised at the shifted plan only (linearisation = shifted; the default before session 16)",
            {"linearisation": "shifted"},
        ),
        (
            "reduced-Hessian projection, up to 2 QPs per update, linearisation = residual",
            {"convexify": "reduced", "rti_iterations": 2, "linearisation": "residual"},
        ),
        ("QP tolerance 1e-4 (qp_tol = 1e-4)", {"qp_tol": 1e-4}),
        (
            "HPIPM called directly, x0 not eliminated (qp_eliminate_x0 = false)",
            {"qp_interface": "direct", "qp_eliminate_x0": False},
        ),
        ("QP through ca.conic (qp_interface = casadi; the default before session 10)", {"qp_interface": "casadi"}),
        ("without the saddle escape (saddle_escape = 0)", {"saddle_escape": 0.0}),
    ),
    kind="rti",
)

#: The registry: ``[mpc] solver`` value -> record, in the order of the comparison.
#: CasADi's sqpmethod did not converge on this OCP (README, "MPC"); the RTI is one SQP step of
#: our own (:mod:`wheelbot_cas.mpc.rti`) on HPIPM.
SOLVER_RECORDS: dict[str, SolverRecord] = {r.name: r for r in (IPOPT, FATROP, RTI)}
