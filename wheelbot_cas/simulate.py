"""Closed-loop simulation: the law inside the right-hand side, fixed-step RK4.

The closed loop ẋ = f(x, p) stacks the unicycle (1) driven by the law and, for
integrating laws, the controller state ż. One RK4 step is a CasADi Function; a
chunk of steps is its ``mapaccum``, evaluated by the CasADi virtual machine
(``backend="vm"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from .model import unicycle
from .problem import Problem, build_problem, controller_state_size, param_names, param_size
from .scenario import Scenario, ScenarioError

#: Metrics keys written by :func:`simulate` (documented in the README).
METRIC_KEYS = (
    "scenario",
    "law",
    "reached",
    "t_reach",
    "final_distance",
    "min_clearance",
    "max_abs_u",
    "max_abs_omega",
    "path_length",
    "steps",
)
BACKENDS = ("vm", "c")
_CHUNK = 2000


class SimulationError(RuntimeError):
    """The trajectory became NaN or infinite (message gives the time and state)."""


@dataclass(frozen=True)
class Trajectory:
    """Samples t_k = k·dt of the closed loop: states, controller state and inputs."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    omega: np.ndarray
    z: np.ndarray  # shape (n_z, N+1)


@dataclass(frozen=True)
class SimulationResult:
    """A simulated scenario: its trajectory and metrics (keys :data:`METRIC_KEYS`)."""

    scenario: Scenario
    trajectory: Trajectory
    metrics: dict


def _split_params(law: ca.Function, p: ca.SX) -> dict:
    out, k = {}, 0
    for name in param_names(law):
        sp = law.sparsity_in(name)
        n = sp.numel()
        out[name] = ca.reshape(p[k : k + n], sp.size1(), sp.size2())
        k += n
    return out


@cache
def closed_loop(law: ca.Function) -> ca.Function:
    """Closed-loop right-hand side ``f(x, p) -> xdot`` of the unicycle (1) under ``law``.

    ``x = (x, y, ψ, z…)``; ``p`` stacks the law's parameter inputs in input order.
    """
    n_z, n_p = controller_state_size(law), param_size(law)
    x = ca.SX.sym("x", 3 + n_z)
    p = ca.SX.sym("p", n_p)
    args = {"q": x[:3], **_split_params(law, p)}
    if n_z:
        args["z"] = x[3:]
    res = law.call(args)
    qdot = unicycle()(x[:3], ca.vertcat(res["u"], res["omega"]))
    xdot = ca.vertcat(qdot, res["z_dot"]) if n_z else qdot
    return ca.Function(f"closed_loop_{law.name()}", [x, p], [xdot], ["x", "p"], ["xdot"])


@cache
def rk4_step(law: ca.Function) -> ca.Function:
    """One classic RK4 step ``(x, p, dt) -> x_next`` of :func:`closed_loop`."""
    f = closed_loop(law)
    x = ca.SX.sym("x", f.size1_in(0))
    p = ca.SX.sym("p", f.size1_in(1))
    h = ca.SX.sym("dt")
    k1 = f(x, p)
    k2 = f(x + h / 2 * k1, p)
    k3 = f(x + h / 2 * k2, p)
    k4 = f(x + h * k3, p)
    x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(f"rk4_{law.name()}", [x, p, h], [x_next], ["x", "p", "dt"], ["x_next"])


@cache
def _chunk(law: ca.Function, n: int) -> ca.Function:
    return rk4_step(law).mapaccum(f"rk4_{law.name()}_x{n}", n)


def non_finite_error(problem: Problem, k: int, good: np.ndarray) -> SimulationError:
    """The error for a state that is finite at sample ``k`` (value ``good``) and not at k + 1."""
    dt = problem.scenario.sim.dt
    return SimulationError(
        f"{problem.scenario.name}: the state became non-finite at t = {(k + 1) * dt:.6g} s; "
        f"last finite state (x, y, psi{', z' if problem.n_z else ''}) = "
        f"{np.array2string(good, precision=6)} at t = {k * dt:.6g} s"
    )


def integrate(problem: Problem, backend: str = "vm") -> np.ndarray:
    """States at t_k = k·dt, k = 0 … N (shape (3 + n_z, N + 1)), RK4 at ``sim.dt``.

    Raises
    ------
    SimulationError
        At the first sample where the state is NaN or infinite.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; available: {', '.join(BACKENDS)}")
    if backend == "c":
        from .batch import integrate_c

        return integrate_c(problem)
    sim = problem.scenario.sim
    N, dt = sim.steps, sim.dt
    p = problem.param_vector()
    X = np.empty((problem.x0.size, N + 1))
    X[:, 0] = problem.x0
    k = 0
    while k < N:
        n = min(_CHUNK, N - k)
        block = _chunk(problem.law, n)(X[:, k], p, dt).full()
        bad = ~np.all(np.isfinite(block), axis=0)
        if bad.any():
            j = int(np.argmax(bad))
            raise non_finite_error(problem, k + j, X[:, k] if j == 0 else block[:, j - 1])
        X[:, k + 1 : k + 1 + n] = block
        k += n
    return X


def _inputs(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    law = problem.law
    F = law.map(X.shape[1])
    args = {"q": X[:3], **problem.params}
    if problem.n_z:
        args["z"] = X[3:]
    res = F.call(args)
    return res["u"].full().ravel(), res["omega"].full().ravel()


def target_distance(scenario: Scenario, traj: Trajectory) -> np.ndarray:
    """Distance to the target at every sample [m]."""
    return np.hypot(traj.x - scenario.target[0], traj.y - scenario.target[1])


def obstacle_clearances(scenario: Scenario, traj: Trajectory) -> list[float]:
    """Minimum over the samples of the distance to each obstacle centre [m], one per obstacle."""
    return [float(np.min(np.hypot(traj.x - o.x, traj.y - o.y))) for o in scenario.obstacles]


def metrics(scenario: Scenario, traj: Trajectory) -> dict:
    """Metrics of a trajectory (keys :data:`METRIC_KEYS`, documented in the README)."""
    d = target_distance(scenario, traj)
    hit = np.flatnonzero(d <= scenario.sim.tol)
    clearances = obstacle_clearances(scenario, traj)
    min_clearance = min(clearances) if clearances else None
    return {
        "scenario": scenario.name,
        "law": scenario.law,
        "reached": bool(hit.size),
        "t_reach": float(traj.t[hit[0]]) if hit.size else None,
        "final_distance": float(d[-1]),
        "min_clearance": min_clearance,
        "max_abs_u": float(np.max(np.abs(traj.u))),
        "max_abs_omega": float(np.max(np.abs(traj.omega))),
        "path_length": float(np.sum(np.hypot(np.diff(traj.x), np.diff(traj.y)))),
        "steps": int(traj.t.size - 1),
    }


def simulate(scenario: Scenario, backend: str = "vm") -> SimulationResult:
    """Simulate a scenario in closed loop with fixed-step RK4.

    Parameters
    ----------
    scenario : Scenario
    backend : {"vm", "c"}
        ``"vm"``: the CasADi virtual machine; ``"c"``: the same RK4 step as generated C
        (:mod:`wheelbot_cas.batch`, needs a C compiler).

    Returns
    -------
    SimulationResult
    """
    if scenario.law == "mpc":  # receding horizon: not a Function law, same RK4 plant (wheelbot_cas.mpc)
        from .mpc import simulate_mpc

        if backend != "vm":  # the C backend integrates whole runs of a Function law, not held segments
            raise ScenarioError("--backend", f"law 'mpc' runs its plant on backend 'vm' only, got {backend!r}")
        return simulate_mpc(scenario)
    problem = build_problem(scenario)
    X = integrate(problem, backend)
    u, omega = _inputs(problem, X)
    t = np.arange(X.shape[1]) * scenario.sim.dt
    traj = Trajectory(t, X[0], X[1], X[2], u, omega, X[3:])
    return SimulationResult(scenario, traj, metrics(scenario, traj))
