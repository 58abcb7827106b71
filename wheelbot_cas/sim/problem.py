"""Scenario → the graph: the law Function, its numeric parameters and the initial state.

This is the one place where scenario fields are mapped onto the named inputs of the
law Functions in :mod:`wheelbot_cas.graph.laws`; which law, and whether it takes the
obstacles and the field, is its record in :data:`wheelbot_cas.graph.registry.LAW_SPECS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from wheelbot_cas.config.scenario import Scenario
from wheelbot_cas.graph.registry import LAW_SPECS, LawSpec
from wheelbot_cas.sim.noise import measurement_noise
from wheelbot_cas.sim.plant import PlantModel, plant_model

#: Inputs of a law Function that are states rather than parameters.
STATE_INPUTS = ("q", "z")


def param_names(law: ca.Function) -> list[str]:
    """The law's parameter inputs (every input but the states ``q``, ``z``), in input order."""
    return [n for n in law.name_in() if n not in STATE_INPUTS]


def param_size(law: ca.Function) -> int:
    """Number of scalars in the law's parameters (the length of :meth:`Problem.param_vector`)."""
    return sum(law.numel_in(n) for n in param_names(law))


def controller_state_size(law: ca.Function) -> int:
    """Dimension of the controller state z (1 for positioning and ipc, else 0)."""
    return law.numel_in("z") if "z" in law.name_in() else 0


@dataclass(frozen=True)
class Problem:
    """A scenario bound to the graph.

    Attributes
    ----------
    scenario : Scenario
    law : casadi.Function
        The law, inputs ``q`` (and ``z`` for integrating laws) plus parameters.
    params : dict[str, numpy.ndarray]
        Numeric value of every non-state input of ``law``.
    n_z : int
        Dimension of the controller state z (1 for positioning and ipc, else 0).
    plant : PlantModel or None
        The scenario's plant (:mod:`wheelbot_cas.sim.plant`); ``None``: the ideal plant.
    """

    scenario: Scenario
    law: ca.Function
    params: dict
    n_z: int
    plant: PlantModel | None = None

    @property
    def nx(self) -> int:
        """Dimension of the closed-loop state: 3 + n_z, plus the plant's states."""
        return self.plant.layout.size if self.plant else 3 + self.n_z

    @property
    def x0(self) -> np.ndarray:
        """Initial closed-loop state (x, y, ψ, z…, plant states…), z(0) = 0 and the plant's states 0."""
        x0 = np.zeros(self.nx)
        x0[:3] = self.scenario.start
        return x0

    def noise(self, seed: int | None = None) -> np.ndarray:
        """The measurement noise at the samples, (N + 1, 3) (:func:`~wheelbot_cas.sim.noise.measurement_noise`)."""
        return measurement_noise(self.scenario.plant, self.scenario.sim.steps, seed)

    def param_vector(self) -> np.ndarray:
        """Parameters flattened in the order of the law's inputs (column-major)."""
        return np.concatenate([np.ravel(self.params[n], order="F") for n in self.param_names])

    @property
    def param_names(self) -> list[str]:
        """The law's parameter inputs, in input order (:func:`param_names`)."""
        return param_names(self.law)

    @property
    def spec(self) -> LawSpec:
        """The record of the scenario's law (:data:`wheelbot_cas.graph.registry.LAW_SPECS`)."""
        return LAW_SPECS[self.scenario.law]


def build_problem(scenario: Scenario) -> Problem:
    """Bind ``scenario`` to its law Function (eqs. (9), (22), … per ``scenario.law``).

    Raises
    ------
    ValueError
        For a receding-horizon law (the MPC is not a Function; see :mod:`wheelbot_cas.mpc`).
    """
    s = scenario
    m = len(s.obstacles)
    spec = LAW_SPECS[s.law]
    law = spec.function(n=s.field.n, m=m)
    values: dict[str, object] = {
        "target": np.array(s.target),
        "u_max": s.robot.u_max,
        "omega_max": s.robot.omega_max,
        **s.gains,
    }
    if spec.takes_obstacles:
        values.update(
            obstacles=np.array([[o.x for o in s.obstacles], [o.y for o in s.obstacles]]).reshape(2, m),
            beta=np.array([o.beta for o in s.obstacles]),
            delta=np.array([o.delta for o in s.obstacles]),
            chi_a=s.field.chi_a,
            chi_b=s.field.chi_b,
            delta0=s.field.delta0,
            mu=s.field.mu,
        )
    params = {n: np.asarray(values[n], dtype=float) for n in param_names(law)}
    n_z = controller_state_size(law)
    return Problem(s, law, params, n_z, plant_model(s, n_z))
