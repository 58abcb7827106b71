"""The MPC's closed loop: the plant between control updates, the per-update log and the MPC metrics.

:func:`simulate_mpc` integrates the plant with the simulator's RK4 at ``sim.dt`` between
updates every ``Ts`` (the input held); a failed solve is counted and the controller applies its
previous plan, shifted (:class:`~wheelbot_cas.mpc.controller.MPCController`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.scenario import Scenario
from wheelbot_cas.mpc.controller import MPCController
from wheelbot_cas.mpc.ocp import held_input
from wheelbot_cas.sim.integrator import chunk
from wheelbot_cas.sim.noise import measurement_noise
from wheelbot_cas.sim.plant import plant_model
from wheelbot_cas.sim.plant_graph import plant_chunk, plant_step
from wheelbot_cas.sim.result import SimulationError, SimulationResult, Trajectory, metrics, plant_metrics

#: Extra metrics keys of an MPC closed loop (after :data:`wheelbot_cas.sim.result.METRIC_KEYS`).
#: ``solve_time_*`` are wall-clock seconds per control update (machine dependent).
MPC_METRIC_KEYS = (
    "solver",
    "qp_interface",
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


@dataclass(frozen=True)
class UpdateLog:
    """One record per control update k (time t_k = k·Ts)."""

    t: np.ndarray  # (K,)
    v: np.ndarray  # (2, K) input applied over [t_k, t_k + Ts)
    success: np.ndarray  # (K,) bool
    status: tuple[str, ...]
    iterations: np.ndarray  # (K,) int
    solve_time: np.ndarray  # (K,) wall-clock seconds of the whole update (RTI: feedback + next preparation)
    feedback_time: np.ndarray | None = None  # (K,) the part after the state was known (NLP solvers: all of it)
    cold: np.ndarray | None = None  # (K,) bool: a cold solve (no previous plan)


@dataclass(frozen=True)
class MPCSimulationResult(SimulationResult):
    """A :class:`~wheelbot_cas.sim.result.SimulationResult` plus the per-update log."""

    log: UpdateLog | None = None


def simulate_mpc(
    scenario: Scenario, settings: MPCSettings | None = None, controller: MPCController | None = None
) -> MPCSimulationResult:
    """Receding-horizon closed loop of ``scenario`` (law ``mpc``).

    The plant is the simulator's RK4 of (1) at ``sim.dt`` with the input held between
    updates every ``Ts`` (zero-order hold); samples t_k = k·dt as for every other law.
    A ``[plant]`` (:mod:`wheelbot_cas.config.plant`) puts its delay, saturation and lag between
    the held input and the unicycle (the graph of :mod:`wheelbot_cas.sim.plant_graph` with the
    held input as its law), and the controller measures the state plus the plant's noise at
    each update (:func:`wheelbot_cas.sim.noise.measurement_noise`, the samples k = update·Ts/dt).

    Returns
    -------
    MPCSimulationResult
        Trajectory and metrics (:data:`~wheelbot_cas.sim.result.METRIC_KEYS` followed by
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
    model = plant_model(scenario, 0, zoh=True)
    noise = measurement_noise(scenario.plant, steps) if scenario.plant.noisy else None
    if model is None:

        def advance(x, v, k, n):
            return chunk(held_input(), n)(x, v, sim.dt)

    else:

        def advance(x, v, k, n):
            return plant_chunk(held_input(), model, n)(x, v, sim.dt, np.zeros((3, n)))[0]

    X = np.zeros((model.layout.size if model else 3, steps + 1))
    X[:3, 0] = scenario.start
    Vs = np.empty((2, steps + 1))
    v_prev = np.zeros(2)
    rec = {"t": [], "v": [], "success": [], "status": [], "iterations": [], "solve_time": []}
    feedback, cold = [], []
    k = 0
    while k < steps:
        v, ok, status, iters, elapsed = ctrl.update(X[:3, k] + noise[k] if noise is not None else X[:3, k], v_prev)
        for key, val in zip(rec, (k * sim.dt, v, ok, status, iters, elapsed), strict=True):
            rec[key].append(val)
        feedback.append(ctrl.last_feedback_time)
        cold.append(ctrl.last_cold)
        n = min(n_per, steps - k)
        block = advance(X[:, k], v, k, n).full()
        bad = ~np.all(np.isfinite(block), axis=0)
        if bad.any():  # as the feedback laws' simulator reports it (sim.integrator.non_finite_error)
            j = int(np.argmax(bad))
            good = X[:3, k] if j == 0 else block[:3, j - 1]
            raise SimulationError(
                f"{scenario.name}: the state became non-finite at t = {(k + j + 1) * sim.dt:.6g} s; "
                f"last finite state (x, y, psi) = {np.array2string(good, precision=6)} at t = {(k + j) * sim.dt:.6g} s "
                f"(input v = (u, omega) = {np.array2string(np.asarray(v), precision=6)})"
            )
        X[:, k + 1 : k + 1 + n] = block
        Vs[:, k : k + n] = v[:, None]
        v_prev = v
        k += n
    Vs[:, steps] = v_prev
    t = np.arange(steps + 1) * sim.dt
    applied = {}
    if model is not None:  # the inputs reaching the unicycle: the plant step's outputs at dt = 0
        res = plant_step(held_input(), model).map(steps + 1)(X, Vs, 0.0, np.zeros((3, steps + 1)))
        applied = {"u_applied": res[3].full().ravel(), "omega_applied": res[4].full().ravel()}
    traj = Trajectory(t, X[0], X[1], X[2], Vs[0], Vs[1], np.zeros((0, steps + 1)), **applied)
    log = UpdateLog(
        t=np.array(rec["t"]),
        v=np.array(rec["v"]).T.reshape(2, -1),
        success=np.array(rec["success"], bool),
        status=tuple(rec["status"]),
        iterations=np.array(rec["iterations"], int),
        solve_time=np.array(rec["solve_time"]),
        feedback_time=np.array(feedback),
        cold=np.array(cold, bool),
    )
    met = metrics(scenario, traj)
    if not scenario.plant.ideal:
        met.update(plant_metrics(scenario, traj))
    met.update(mpc_metrics(s, log, None if ctrl.nlp.rti is None else ctrl.nlp.rti.qp_interface))
    return MPCSimulationResult(scenario, traj, met, log)


def mpc_metrics(s: MPCSettings, log: UpdateLog, qp_interface: str | None = None) -> dict:
    """The :data:`MPC_METRIC_KEYS` of a run: solver, the RTI's QP interface, terminal, update counts, status
    counts, times.

    ``qp_interface`` is the interface the RTI ran (``[mpc] qp_interface`` resolved: ``"direct"`` or
    ``"casadi"``; ``"auto"`` is ``"casadi"`` without a C compiler, and its results differ in round-off from
    the direct call's), None for the NLP solvers. The iteration counts are over the solves that returned (a
    solver that raised has no count).
    """
    counts: dict[str, int] = {}
    for st in log.status:
        counts[st] = counts.get(st, 0) + 1
    times = log.solve_time
    its = log.iterations[log.iterations >= 0]
    return {
        "solver": s.solver,
        "qp_interface": qp_interface,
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
