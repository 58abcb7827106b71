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
#: |u| ≥ this fraction of u_max counts as "at the bound" (Figs. 7–8: the anti-saturation claims)
U_MAX_FRACTION = 0.95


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
