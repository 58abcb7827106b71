"""Simulation results: the sampled trajectory, its metrics and the quantities derived from it.

Everything here reads a :class:`Trajectory` (samples t_k = k·dt of the closed loop); nothing
integrates. The metrics keys (:data:`METRIC_KEYS`) are documented in the README.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelbot_cas.config.scenario import Scenario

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
#: Extra metrics keys of a run on a non-ideal plant (``[plant]``), after :data:`METRIC_KEYS` (README).
PLANT_METRIC_KEYS = (
    "plant",
    "max_abs_u_applied",
    "max_abs_omega_applied",
    "u_saturated_time",
    "u_saturated_fraction",
    "omega_saturated_time",
    "omega_saturated_fraction",
)
#: |u| ≥ this fraction of u_max counts as "at the bound" (Figs. 7–8: the anti-saturation claims)
U_MAX_FRACTION = 0.95


class SimulationError(RuntimeError):
    """The trajectory became NaN or infinite (message gives the time and state)."""


@dataclass(frozen=True)
class Trajectory:
    """Samples t_k = k·dt of the closed loop: states, controller state and inputs.

    ``u``, ``omega`` are the controller's (commanded) inputs; on a non-ideal plant
    ``u_applied``, ``omega_applied`` are those reaching the unicycle (``None`` otherwise: the same).
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    omega: np.ndarray
    z: np.ndarray  # shape (n_z, N+1)
    u_applied: np.ndarray | None = None
    omega_applied: np.ndarray | None = None


@dataclass(frozen=True)
class SimulationResult:
    """A simulated scenario: its trajectory and metrics (keys :data:`METRIC_KEYS`)."""

    scenario: Scenario
    trajectory: Trajectory
    metrics: dict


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


def plant_metrics(scenario: Scenario, traj: Trajectory) -> dict:
    """The :data:`PLANT_METRIC_KEYS` of a run on a non-ideal plant.

    A sample is *at saturation* for an input when the commanded |input| exceeds the robot's limit
    (the plant clips it, ``delay_steps`` later, when it saturates); time = samples · dt, fraction
    of the N + 1 samples.
    """
    dt, n = scenario.sim.dt, traj.t.size
    out = {
        "plant": scenario.plant.describe(),
        "max_abs_u_applied": float(np.max(np.abs(traj.u_applied))),
        "max_abs_omega_applied": float(np.max(np.abs(traj.omega_applied))),
    }
    for name, lim in (("u", scenario.robot.u_max), ("omega", scenario.robot.omega_max)):
        count = int(np.count_nonzero(np.abs(getattr(traj, name)) > lim))
        out[f"{name}_saturated_time"] = count * dt
        out[f"{name}_saturated_fraction"] = count / n
    return out


def total_variation(signal: np.ndarray) -> float:
    """Σ |s_{k+1} − s_k| over the samples."""
    return float(np.sum(np.abs(np.diff(signal))))


def max_rate(result: SimulationResult, name: str) -> float:
    """max |Δs/Δt| over consecutive samples of trajectory signal ``name``."""
    s = getattr(result.trajectory, name)
    return float(np.max(np.abs(np.diff(s))) / result.scenario.sim.dt)


def time_to_fraction_of_u_max(result: SimulationResult, fraction: float = U_MAX_FRACTION):
    """First sample time with |u| ≥ fraction · u_max, else None."""
    hit = np.flatnonzero(np.abs(result.trajectory.u) >= fraction * result.scenario.robot.u_max)
    return float(result.trajectory.t[hit[0]]) if hit.size else None
