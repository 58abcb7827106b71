"""Settings of the input-constrained NMPC (the ``[mpc]`` table of a scenario file).

A frozen dataclass that validates itself: every bad value raises
:class:`MPCSettingsError` naming the key and the violated condition (the scenario
loader turns it into a :class:`~wheelbot_cas.config.scenario.ScenarioError` on ``mpc.<key>``).
Kept apart from :mod:`wheelbot_cas.mpc` so that the scenario loader can import it
without building any CasADi graph; the solvers it admits are the records of
:mod:`wheelbot_cas.config.mpc_solvers`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from wheelbot_cas.config.mpc_solvers import SOLVER_RECORDS
from wheelbot_cas.config.numbers import check_number

#: Terminal costs: ``quadratic`` = w_T·½‖q_N − q_p‖²; ``blf`` = w_T·V(q_N) with V the BLF (21).
TERMINALS = ("quadratic", "blf")
#: NLP solvers: the names of the records of :data:`wheelbot_cas.config.mpc_solvers.SOLVER_RECORDS`
#: (IPOPT, general sparse interior point; fatrop, interior point exploiting the stage structure).
SOLVERS = tuple(SOLVER_RECORDS)
#: Where the NLP's functions are evaluated: ``c`` = CasADi-generated C compiled into the build
#: cache (:func:`wheelbot_cas.mpc.solvers.compile_nlp_functions`), ``vm`` = CasADi's virtual machine.
#: ``c`` is the default: 0.55× the fatrop and 0.85× the IPOPT solve time of ``vm`` on the
#: benchmark, for ~8 s of compiling per NLP on a clean cache (README, "MPC").
CODEGEN = ("c", "vm")
#: How the RTI makes its QP convex (``[mpc] convexify``; :mod:`wheelbot_cas.mpc.rti`).
CONVEXIFY = ("stage", "reduced")
#: What the RTI's modified Cholesky does with a negative pivot c (``[mpc] pivots``;
#: :func:`wheelbot_cas.mpc.rti.modified_cholesky`): ``"reflect"`` makes it |c| (Gill–Murray), ``"clip"`` raises it
#: only to the bound that keeps the factor bounded (and to the smallest pivot): the least change that makes the block
#: positive definite.
PIVOTS = ("reflect", "clip")
#: Where the RTI linearises the next update (``[mpc] linearisation``; :mod:`wheelbot_cas.mpc.rti`).
LINEARISATION = ("shifted", "residual", "spliced")
#: How the RTI calls HPIPM (``[mpc] qp_interface``): through CasADi's ``conic`` or directly
#: (:mod:`wheelbot_cas.mpc.hpipm_direct`: HPIPM's structures made once, only the real bounds declared);
#: ``"auto"`` (the default): directly where a C compiler builds the call, else the conic after a warning.
QP_INTERFACE = ("auto", "casadi", "direct")

#: Most RK4 steps in the prediction, N·substeps: the OCP is built (and compiled) as one graph,
#: about 4.5 ms of building per step; a horizon of 10¹¹ ran out of memory (``std::bad_alloc``).
MAX_PREDICTION_STEPS = 10_000
#: Most RK4 steps, N·substeps, with ``codegen = "c"``: gcc compiles the NLP functions as one file.
#: Measured (IPOPT's functions, two obstacles, ``-O1``, 2 shared cores): N = 40: 5 s, 80: 31 s,
#: 160: 45 s, 320: 142 s and 1.2 GB; N = 1000 was still compiling after 9.7 min at 5.4 GB.
MAX_CODEGEN_STEPS = 320


#: Largest ``saddle_escape`` (a weight of ω/ω_max in one QP, like the cost weights of order 1 at the defaults).
MAX_SADDLE_ESCAPE = 100.0

#: The cost weights, each 0 or within [MIN_WEIGHT, MAX_WEIGHT] (w_pos, w_terminal > 0).
WEIGHTS = ("w_pos", "w_u", "w_omega", "w_du", "w_domega", "w_terminal", "w_slack")
#: Largest and smallest nonzero weight. The cost terms are of order 1 at the default weights
#: (0.1 … 1000); fatrop looped inside one solve, ignoring max_iter and Ctrl-C, at w_pos = 1e308
#: (the cost overflows to inf), so the weights stay within 1e6 of order 1.
MAX_WEIGHT = 1e6
MIN_WEIGHT = 1e-6


class MPCSettingsError(ValueError):
    """An MPC setting is invalid: ``key`` (e.g. ``N``; empty: the whole table) violates ``condition``."""

    def __init__(self, key: str, condition: str):
        self.key, self.condition = key, condition
        super().__init__(f"[{self.scenario_key}] {condition}")

    @property
    def scenario_key(self) -> str:
        """The key in a scenario file: ``mpc.<key>``, or ``mpc`` for the table itself."""
        return f"mpc.{self.key}" if self.key else "mpc"


def _check_number(settings, name, **conditions):
    """Validate ``settings.name`` and store it normalised (Python ``int``/``float``) on the frozen dataclass."""
    value = check_number(getattr(settings, name), name, error=MPCSettingsError, **conditions)
    object.__setattr__(settings, name, value)


@dataclass(frozen=True)
class MPCSettings:
    """Receding-horizon controller settings.

    Parameters
    ----------
    N : int
        Horizon length in control intervals (≥ 1; N·substeps ≤ :data:`MAX_PREDICTION_STEPS`).
    Ts : float
        Control update period and shooting interval [s]; the input is held
        (zero-order hold) between updates. Must be a multiple of ``sim.dt``.
    substeps : int
        RK4 steps of the unicycle (1) per shooting interval in the prediction.
    w_pos : float
        Stage weight on ½‖q_k − q_p‖² (position error to the target).
    w_u, w_omega : float
        Stage weights on the input effort (u/u_max)², (ω/ω_max)².
    w_du, w_domega : float
        Stage weights on the input rate ((u_k − u_{k−1})/u_max)², likewise ω;
        u_{−1} is the input applied before the update.
    terminal : {"quadratic", "blf"}
        Terminal cost: w_T·½‖q_N − q_p‖², or w_T·V(q_N) with V the BLF (21),
        the same Function the avoidance law (22) descends.
    w_terminal : float
        Terminal weight w_T.
    margin : float
        Obstacle constraint χᵢ ≥ χ_b + margin at every shooting node (≥ 0).
    slack : bool
        ``False``: hard obstacle constraints. ``True``: softened by slacks
        s ≥ 0 with penalty w_slack·(s + s²).
    w_slack : float
        Penalty weight of the slacks.
    solver : {"ipopt", "fatrop", "rti"}
        NLP solver, a name of :data:`SOLVERS` (one record each).
    max_iter : int
        Iteration limit of the NLP solver (a solve that hits it counts as failed).
    max_iter_warm : int
        Iteration limit of the warm-started solves (0: ``max_iter``). A warm solve that hits it
        counts as failed, and the shifted previous plan is applied: a cap on the tail latency
        (the cold solves keep ``max_iter``; they need more iterations).
    tol : float
        Convergence tolerance of the NLP solver.
    warm_start : bool
        Initialise each solve from the previous plan shifted by one interval;
        otherwise from the current state held with zero inputs.
    warm_duals : bool
        With ``warm_start``, also shift the multipliers and start IPOPT at that
        primal-dual point (``warm_start_init_point``, small ``mu_init``). fatrop
        takes only the primal point; ``warm_duals`` selects its warm options
        (tiny ``mu_init`` and bound push).
    codegen : {"c", "vm"}
        Where the NLP functions run (:data:`CODEGEN`). Without a C compiler ``c``
        warns and uses the virtual machine (the same operations: same results).
    max_solve_time : float
        Wall-clock limit of one solve [s], for real-time use only (≥ 0; 0, the default: none). A
        solve that takes longer counts as failed (status ``max_solve_time``; IPOPT also stops at it,
        ``max_wall_time``), so with a limit the trajectory depends on the machine and its load. Off
        (0) the iteration limits (``max_iter``, ``max_iter_warm``) alone end a solve: every output
        regenerated from the defaults (compare, compare-random) is the same on any machine; the
        wall clock is then only reported (``deadline``).
    condensing : int
        ``solver = "rti"`` only: shooting intervals merged into one stage of the QP (≥ 1; 1 = none,
        at most N are merged): the states inside a block are eliminated through the linearised
        gaps (:mod:`wheelbot_cas.mpc.condensing`), so HPIPM runs over N/condensing larger stages.
        5 (8 stages at N = 40) took 0.57× the QP time of 1 on the benchmark (README, "MPC").
    convexify : {"stage", "reduced"}
        ``solver = "rti"`` only: how the QP Hessian is made positive definite (:data:`CONVEXIFY`):
        ``"stage"`` modifies every stage block alone (Gill–Murray modified Cholesky), ``"reduced"``
        projects the reduced Hessian of the condensed QP (its Riccati pivots, as acados'
        ``PROJECT_REDUC_HESS``), leaving the exact Hessian where it is positive definite on the dynamics.
    pivots : {"reflect", "clip"}
        ``solver = "rti"`` only: what the modified Cholesky of either convexification does with a negative pivot c
        (:data:`PIVOTS`): ``"reflect"`` (Gill–Murray, the default) makes it |c|, ``"clip"`` raises it just to
        max(θ²/β², 1e-6), the bound that keeps the factor bounded — the QP then turns as little of the Hessian's
        negative curvature into positive curvature as the factorisation allows. Measured (session 11): with
        ``linearisation = "residual"``, ``"clip"`` holds all 16 compare pairs within 1 % of converged IPOPT, also
        with the obstacles ±1e-9 m off (target-near/blf included); not the default, because at a rest against an
        obstacle's constraint (the target inside its circle) it leaves the heading a curvature of 1e-6 and the
        robot turns on the spot (TV ω 7.4 against converged IPOPT's 0.78).
    rti_iterations : int
        ``solver = "rti"`` with ``convexify = "reduced"`` only (≥ 1): QPs per update at most. Past the
        first, the preparation solves its QP at the predicted state and prepares again at the solution
        while the reduced Hessian is not positive definite (a pivot raised by more than
        ``wheelbot_cas.mpc.rti.NONCONVEX``: near a saddle of the OCP, which one step a sample leaves
        only slowly); the feedback stays one QP. 1 = one SQP iteration per update.
    linearisation : {"spliced", "shifted", "residual"}
        ``solver = "rti"`` only: the next update's linearisation point (:data:`LINEARISATION`; default ``"spliced"``).
        ``"shifted"``: the plan shifted by one interval. ``"residual"``: of the shifted plan (its
        appended stage's multipliers made stationary, :func:`wheelbot_cas.mpc.rti.candidate_function`)
        and the unshifted one, the one with the smaller KKT residual of the next OCP at the predicted
        state: after arrival, where the plan postpones its motion to the horizon's end (the BLF (21)
        terminal's minimum is not the target), the unshifted plan is the next solution, the shifted
        one is a step off it. Preparation only: the feedback is unchanged. ``"residual"``: with the saddle
        escape 16 of 16 compare pairs within 1 % of converged IPOPT instead of 15 (target-near/blf closed; 15 with
        the obstacles 1e-9 m off one way: that pair's arrival is round-off sensitive), update CPU 1.12× of
        ``"shifted"`` with the direct call (two candidate evaluations), and TV ω up to 1.24× (fig12) where the
        unshifted plan is picked during the arrival: not the default. ``"spliced"``: as ``"residual"``, with the
        unshifted plan spliced at its slowest node (:func:`wheelbot_cas.mpc.ocp.splice_indices`: the head shifted
        on, the tail kept at the horizon's end — the OCP does not depend on time) in place of the unshifted
        plan. Measured (session 12): 16 of 16 compare pairs within 1 % of converged IPOPT at the exact geometry
        and with the obstacles ±1e-9 m off (target-near/blf −0.14 % t_reach, +0.13 % path), the rest at a target
        inside an obstacle's circle kept (TV ω 0.81; ``"residual"`` 1.87 against IPOPT's 0.78), but where no node
        of the plan rests a single pick of a splice a step behind (both residuals far from a KKT point) raised TV ω
        on 6 pairs (up to 1.43×, facing-away/blf). Since session 13 a splice the residual prefers is taken only
        where its QP step, solved in the preparation, is the shorter: 16 of 16 within 1 % at 0 and ±1e-9 m, TV ω
        within 1.5 % of ``"shifted"``'s on every pair, rest test 0.80; update 1.17–1.39× ``"shifted"``'s in the
        benchmark (the two residual evaluations and the splice), three QPs per update at a rest. The default since
        session 16, when the residuals computed stage by stage (:mod:`wheelbot_cas.mpc.blockwise`) brought its update
        within issue 13's targets; ``"shifted"`` was the default before (15 of the 16 pairs: target-near/blf turns in
        place at the target, path +17.6 %).
    qp_tol : float
        ``solver = "rti"`` only: HPIPM's residual tolerances of the RTI's QP (``res_g_max``, ``res_b_max``,
        ``res_d_max``, ``res_m_max``; 0 ≤ qp_tol < 1; 0, the default: ``tol``). The QP's tolerances are
        absolute, while its gradient is of order 40 on the benchmark (17–80): ``tol`` = 1e-6 asks 2.5e-8 of
        it relative to that scale. 1e-4 takes 7 HPIPM iterations instead of 8 (the first input within 1e-4
        of the tol-converged QP's).
    qp_interface : {"auto", "casadi", "direct"}
        ``solver = "rti"`` only: how the QP reaches HPIPM (:data:`QP_INTERFACE`). ``"auto"`` (the default): ``"direct"``
        where a C compiler builds its call, else ``"casadi"`` after a warning (as ``codegen = "c"`` falls back to the
        VM). ``"casadi"``: ``ca.conic(..., "hpipm")``, which builds HPIPM's structures at every call and boxes every
        variable and row (±1e8 where a bound is infinite). ``"direct"``: the same HPIPM library of the casadi wheel
        called through a small C file compiled into the build cache (:mod:`wheelbot_cas.mpc.hpipm_direct`; needs a C
        compiler, refused without one): its structures made once, only the finite bounds and the rows with a bound
        declared, the same QP, options and tolerances. HPIPM call 0.83–0.88× CPU on the benchmark's QPs, same
        iterations, the first input within 1e-6 of the conic's. The default since session 10: with x̃₀ eliminated it
        meets the update and feedback targets of the comparison's benchmark (the conic does not) with the same compare
        quality as the conic (13 of 16 pairs within 1 % of converged IPOPT without the saddle escape); the options'
        escape results near the head-on saddle (``convexify = "reduced"``, ``rti_iterations = 2``) and on
        target-near/blf (``linearisation = "residual"``) were measured with the conic and amplify round-off, so their
        tests name ``"casadi"`` (README, "Real-time iteration").
    qp_eliminate_x0 : bool
        Where the direct call runs (``qp_interface = "direct"``, or ``"auto"`` with a C compiler; the conic fixes
        x̃₀ by its bounds and ignores this key): x̃₀ (fixed by its bounds, lb = ub) taken out of HPIPM's first
        stage (HPIPM's nx₀ = 0; its columns folded into the stage's gap offset, gradient and row bounds at each
        solve, as acados does) instead of two inequalities per component. 7 HPIPM iterations instead of 8 on the
        benchmark (feedback ≈ 0.93× CPU of the direct call without it), the first input within 1e-5 of the
        conic's; compare rows move in the 4th digit of TV ω. Default true.
    saddle_escape : float
        ``solver = "rti"`` only (0 ≤ saddle_escape ≤ :data:`MAX_SADDLE_ESCAPE`; 0: off; default 1): where the plan is
        straight (every |ω_k| < ``wheelbot_cas.mpc.rti.STRAIGHT``·ω_max) against an active constraint of an obstacle
        between the robot and the target and head-on (``RTI.saddle_side``) — the head-on stop, a saddle that the
        stage-wise convexification makes a minimum of every QP, so one SQP step per update never leaves it — that
        update's QP gets the linear cost −side·saddle_escape·Σ_k ω_k/ω_max, side = away from those obstacles
        (multiplier-weighted) seen towards the target, left where they are straight ahead
        (:meth:`wheelbot_cas.mpc.rti.RTI.saddle_side`). The turn it starts has a size set by this weight, not by the
        round-off or the geometric asymmetry the RTI would otherwise have to amplify: 15 of 16 compare pairs within 1 %
        of converged IPOPT (16 with ``linearisation = "residual"``), the same rows with the obstacles moved ±1e-9 m; it
        acted on 1 update of a 400 s compare run on 5 of the 16 pairs, on none of the others.
    deadline : float
        Reporting only: the fraction of ``Ts`` (0 < deadline ≤ 1) a solve should take at most;
        the comparison counts the updates whose solve exceeded it (it never changes a trajectory).
    """

    N: int = 40
    Ts: float = 0.5
    substeps: int = 1
    w_pos: float = 1.0
    w_u: float = 0.1
    w_omega: float = 0.1
    w_du: float = 1.0
    w_domega: float = 1.0
    terminal: str = "quadratic"
    w_terminal: float = 10.0
    margin: float = 0.05
    slack: bool = False
    w_slack: float = 1000.0
    solver: str = "ipopt"
    max_iter: int = 100
    max_iter_warm: int = 0
    tol: float = 1e-6
    warm_start: bool = True
    warm_duals: bool = True
    codegen: str = "c"
    max_solve_time: float = 0.0
    condensing: int = 5
    convexify: str = "stage"
    pivots: str = "reflect"
    rti_iterations: int = 1
    linearisation: str = "spliced"
    qp_tol: float = 0.0
    qp_interface: str = "auto"
    qp_eliminate_x0: bool = True
    saddle_escape: float = 1.0
    deadline: float = 0.01

    def __post_init__(self):
        for name in ("N", "substeps", "max_iter", "condensing", "rti_iterations"):
            _check_number(self, name, integer=True, positive=True)
        if self.N * self.substeps > MAX_PREDICTION_STEPS:
            raise MPCSettingsError(
                "N" if self.N > MAX_PREDICTION_STEPS else "substeps",
                f"N*substeps = {self.N}*{self.substeps} RK4 steps in the prediction, "
                f"more than the {MAX_PREDICTION_STEPS} allowed (the OCP is built as one graph)",
            )
        if self.codegen == "c" and self.N * self.substeps > MAX_CODEGEN_STEPS:
            raise MPCSettingsError(
                "N" if self.N > MAX_CODEGEN_STEPS else "substeps",
                f'N*substeps = {self.N}*{self.substeps} RK4 steps with codegen = "c", more than the '
                f"{MAX_CODEGEN_STEPS} allowed: gcc compiles the NLP as one file (320 steps took 2.4 min and "
                '1.2 GB, 1000 did not finish in 10 min); use codegen = "vm" for a longer horizon',
            )
        for name in ("Ts", "tol", "w_pos", "w_terminal", "deadline"):
            _check_number(self, name, positive=True)
        _check_number(self, "max_solve_time", nonnegative=True)
        _check_number(self, "qp_tol", nonnegative=True)
        _check_number(self, "saddle_escape", nonnegative=True)
        if self.saddle_escape > MAX_SADDLE_ESCAPE:
            raise MPCSettingsError(
                "saddle_escape",
                f"must be <= {MAX_SADDLE_ESCAPE:g} (0: off), got {self.saddle_escape!r}: it is a weight of the "
                "turning inputs ω/ω_max in one QP, of the order of the cost terms (1 at the defaults); a larger one "
                "overrides the QP's own step instead of breaking a tie",
            )
        if self.qp_tol >= 1:
            raise MPCSettingsError(
                "qp_tol",
                f"must be < 1 (0: tol), got {self.qp_tol!r}: HPIPM's residuals are absolute, and the QP's step "
                "is of order 1 (m, rad, the inputs' bounds), so a tolerance of 1 stops it before it is a step",
            )
        _check_number(self, "max_iter_warm", integer=True, nonnegative=True)
        for name in ("w_u", "w_omega", "w_du", "w_domega", "margin", "w_slack"):
            _check_number(self, name, nonnegative=True)
        if self.deadline > 1:
            raise MPCSettingsError("deadline", f"must be a fraction of Ts in (0, 1], got {self.deadline!r}")
        for name in WEIGHTS:
            w = getattr(self, name)
            if w > MAX_WEIGHT or 0 < w < MIN_WEIGHT:
                raise MPCSettingsError(
                    name,
                    f"must be 0 or within [{MIN_WEIGHT:g}, {MAX_WEIGHT:g}], got {w!r}: the cost terms are "
                    "scaled to order 1 (positions in m, inputs by their bounds), and weights 1e6 apart from "
                    'the others already leave the solvers\' tolerances below round-off (README, "MPC")',
                )
        for name in ("slack", "warm_start", "warm_duals", "qp_eliminate_x0"):
            if not isinstance(getattr(self, name), bool):
                raise MPCSettingsError(name, f"must be true or false, got {getattr(self, name)!r}")
        if self.terminal not in TERMINALS:
            raise MPCSettingsError("terminal", f"must be one of {', '.join(TERMINALS)}, got {self.terminal!r}")
        if self.codegen not in CODEGEN:
            raise MPCSettingsError("codegen", f"must be one of {', '.join(CODEGEN)}, got {self.codegen!r}")
        if self.convexify not in CONVEXIFY:
            raise MPCSettingsError("convexify", f"must be one of {', '.join(CONVEXIFY)}, got {self.convexify!r}")
        if self.pivots not in PIVOTS:
            raise MPCSettingsError("pivots", f"must be one of {', '.join(PIVOTS)}, got {self.pivots!r}")
        if self.linearisation not in LINEARISATION:
            raise MPCSettingsError(
                "linearisation", f"must be one of {', '.join(LINEARISATION)}, got {self.linearisation!r}"
            )
        if self.qp_interface not in QP_INTERFACE:
            raise MPCSettingsError(
                "qp_interface", f"must be one of {', '.join(QP_INTERFACE)}, got {self.qp_interface!r}"
            )
        if self.rti_iterations > 1 and self.convexify != "reduced":
            raise MPCSettingsError(
                "rti_iterations",
                f'> 1 needs convexify = "reduced" (its test of the reduced Hessian decides when to iterate), '
                f"got {self.rti_iterations!r} with convexify = {self.convexify!r}",
            )
        if self.solver not in SOLVERS:
            raise MPCSettingsError("solver", f"must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if self.slack and self.w_slack <= 0:
            raise MPCSettingsError("w_slack", f"must be > 0 when slack = true, got {self.w_slack!r}")
        if self.slack and self.solver == "rti":
            raise MPCSettingsError(
                "slack",
                'true is not available with solver = "rti": the slacks are inputs of the last stage, which '
                "CasADi's HPIPM interface cannot take (its init asserts); use hard constraints or another solver",
            )

    @classmethod
    def from_table(cls, table: dict) -> MPCSettings:
        """Settings from a TOML table; unknown keys raise :class:`MPCSettingsError`."""
        if not isinstance(table, dict):
            raise MPCSettingsError("", f"must be a table, got {type(table).__name__}")
        allowed = [f.name for f in dataclasses.fields(cls)]
        for key in table:
            if key not in allowed:
                raise MPCSettingsError(key, f"unknown key; allowed: {', '.join(sorted(allowed))}")
        return cls(**table)  # the dataclass normalises (an integer Ts becomes a float)

    def to_dict(self) -> dict:
        """The settings as a plain dict (the keys of the ``[mpc]`` table)."""
        return dataclasses.asdict(self)
