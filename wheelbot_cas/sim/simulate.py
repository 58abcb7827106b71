"""Closed-loop simulation of a feedback law of the graph: one table of backends.

A backend integrates a :class:`~wheelbot_cas.sim.problem.Problem` with fixed-step RK4 at
``sim.dt`` and returns the states at t_k = k·dt. ``"vm"`` is the CasADi virtual machine
(:func:`wheelbot_cas.sim.integrator.integrate_vm`), ``"c"`` the same RK4 step as generated C
(:func:`wheelbot_cas.sim.batch.integrate_c`, bit-identical, needs a C compiler). Receding-
horizon laws (the MPC) are not Functions of the state; :func:`wheelbot_cas.simulation.simulate`
dispatches them to :mod:`wheelbot_cas.mpc`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from wheelbot_cas.config.scenario import Scenario
from wheelbot_cas.sim.batch import integrate_c
from wheelbot_cas.sim.integrator import integrate_vm, law_inputs
from wheelbot_cas.sim.plant_graph import integrate_plant_vm, plant_inputs
from wheelbot_cas.sim.problem import Problem, build_problem
from wheelbot_cas.sim.result import SimulationResult, Trajectory, metrics, plant_metrics

#: backend name -> integrator ``(problem) -> states (nx, N + 1)`` (the C one runs the plant too)
INTEGRATORS: dict[str, Callable[[Problem], np.ndarray]] = {"vm": integrate_vm, "c": integrate_c}
#: the same for a problem with a plant (:attr:`Problem.plant` not ``None``)
PLANT_INTEGRATORS: dict[str, Callable[[Problem], np.ndarray]] = {"vm": integrate_plant_vm, "c": integrate_c}
BACKENDS = tuple(INTEGRATORS)


def integrate(problem: Problem, backend: str = "vm") -> np.ndarray:
    """States at t_k = k·dt, k = 0 … N (shape (3 + n_z, N + 1)), RK4 at ``sim.dt``.

    Parameters
    ----------
    problem : Problem
    backend : {"vm", "c"}

    Raises
    ------
    ValueError
        For an unknown backend.
    SimulationError
        At the first sample where the state is NaN or infinite.
    """
    if backend not in INTEGRATORS:
        raise ValueError(f"unknown backend {backend!r}; available: {', '.join(BACKENDS)}")
    return (PLANT_INTEGRATORS if problem.plant else INTEGRATORS)[backend](problem)


def simulate_feedback(scenario: Scenario, backend: str = "vm") -> SimulationResult:
    """Simulate a scenario whose law is a Function of the graph, in closed loop with fixed-step RK4.

    Parameters
    ----------
    scenario : Scenario
    backend : {"vm", "c"}
        ``"vm"``: the CasADi virtual machine; ``"c"``: the same RK4 step as generated C.

    Returns
    -------
    SimulationResult
    """
    problem = build_problem(scenario)
    X = integrate(problem, backend)
    t = np.arange(X.shape[1]) * scenario.sim.dt
    if problem.plant is None:
        u, omega = law_inputs(problem, X)
        traj = Trajectory(t, X[0], X[1], X[2], u, omega, X[3:])
        return SimulationResult(scenario, traj, metrics(scenario, traj))
    inputs = plant_inputs(problem, X)
    traj = Trajectory(t, X[0], X[1], X[2], z=X[3 : 3 + problem.n_z], **inputs)
    return SimulationResult(scenario, traj, {**metrics(scenario, traj), **plant_metrics(scenario, traj)})
