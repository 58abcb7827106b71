"""Runtime parameters of the generated controllers, checked on the Python side.

The C structs ``wheelbot_positioning_params`` / ``wheelbot_avoidance_params`` are
mirrored by numpy structured dtypes (C layout, ``align=True``) so that many
parameter sets can be handed to the compiled controllers in one call. Before a
struct is built, :class:`PositioningParams` / :class:`AvoidanceParams` refuse values
the law must not run with — including the gain constraints (11) and (25), which the
C side cannot check (it does not know ω_max) — with a :class:`ScenarioError` naming
the key and the violated condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelbot_cas.config.numbers import check_number
from wheelbot_cas.config.scenario import Robot, Scenario, ScenarioError, check_gain_constraints

PRECISIONS = ("double", "float")


def real_dtype(precision: str) -> np.dtype:
    """numpy type of ``wb_real`` in ``precision`` (``"double"`` or ``"float"``)."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    return np.dtype(np.float64 if precision == "double" else np.float32)


def positioning_dtype(precision: str) -> np.dtype:
    """C layout of ``wheelbot_positioning_params``."""
    r = real_dtype(precision)
    return np.dtype([(k, r) for k in ("target_x", "target_y", "K1", "Kp", "Ki", "u_max", "omega_max")], align=True)


def avoidance_dtype(precision: str, max_obstacles: int) -> np.dtype:
    """C layout of ``wheelbot_avoidance_params`` for ``max_obstacles`` slots."""
    r = real_dtype(precision)
    obstacle = np.dtype([(k, r) for k in ("x", "y", "beta", "delta")], align=True)
    fields = [(k, r) for k in ("target_x", "target_y", "K1", "Ks", "u_max", "chi_a", "chi_b", "omega_max")]
    fields += [("n_obstacles", np.int32), ("obstacles", obstacle, (max_obstacles,))]
    return np.dtype(fields, align=True)


def _finite(key: str, v: float, **conditions) -> float:
    return check_number(v, key, error=ScenarioError, **conditions)


@dataclass(frozen=True)
class PositioningParams:
    """Parameters of law (9); ``omega_max`` checks (11) and, with ``clamp_omega``, clamps ω.

    ``clamp_omega=True`` writes ``omega_max`` into the struct's ``omega_max`` field, so the C
    step limits ω to [−ω_max, ω_max] (a departure from the paper's law, which does not
    saturate ω); by default the field is 0 (off) and the step is the paper's law.
    """

    target: tuple[float, float]
    K1: float
    Kp: float
    Ki: float
    u_max: float
    omega_max: float
    clamp_omega: bool = False

    def __post_init__(self):
        for i, k in enumerate(("target.x", "target.y")):
            _finite(k, self.target[i])
        for k in ("K1", "Kp"):
            _finite(f"gains.{k}", getattr(self, k), positive=True)
        _finite("gains.Ki", self.Ki, nonnegative=True)
        _finite("robot.u_max", self.u_max, positive=True)
        _finite("robot.omega_max", self.omega_max, positive=True)
        bad = check_gain_constraints(
            "positioning", {"K1": self.K1, "Kp": self.Kp, "Ki": self.Ki}, Robot(self.u_max, self.omega_max)
        )
        if bad:
            raise ScenarioError(*bad[0])

    def record(self, precision: str = "double") -> np.ndarray:
        """A 0-d array of dtype :func:`positioning_dtype` holding these values."""
        rec = np.zeros((), positioning_dtype(precision))
        rec["target_x"], rec["target_y"] = self.target
        for k in ("K1", "Kp", "Ki", "u_max"):
            rec[k] = getattr(self, k)
        rec["omega_max"] = self.omega_max if self.clamp_omega else 0.0
        return rec


@dataclass(frozen=True)
class AvoidanceParams:
    """Parameters of law (22); ``obstacles`` rows are (x, y, β, δ); ``omega_max`` checks (25).

    ``clamp_omega=True`` also writes ``omega_max`` into the struct (the C step then clamps ω,
    a departure from the paper's law); by default that field is 0 (off).
    """

    target: tuple[float, float]
    K1: float
    Ks: float
    u_max: float
    omega_max: float
    chi_a: float
    chi_b: float
    obstacles: tuple[tuple[float, float, float, float], ...] = ()
    clamp_omega: bool = False

    def __post_init__(self):
        for i, k in enumerate(("target.x", "target.y")):
            _finite(k, self.target[i])
        for k in ("K1", "Ks"):
            _finite(f"gains.{k}", getattr(self, k), positive=True)
        _finite("robot.u_max", self.u_max, positive=True)
        _finite("robot.omega_max", self.omega_max, positive=True)
        _finite("field.chi_b", self.chi_b, positive=True)
        if not _finite("field.chi_a", self.chi_a) > self.chi_b:
            raise ScenarioError("field.chi_a", f"must be > field.chi_b ({self.chi_b:g}), got {self.chi_a:g}")
        for i, o in enumerate(self.obstacles):
            if len(o) != 4:
                raise ScenarioError(f"obstacles[{i}]", f"must be (x, y, beta, delta), got {o!r}")
            _finite(f"obstacles[{i}].x", o[0])
            _finite(f"obstacles[{i}].y", o[1])
            _finite(f"obstacles[{i}].beta", o[2], nonnegative=True)
            _finite(f"obstacles[{i}].delta", o[3], positive=True)
        bad = check_gain_constraints("avoidance", {"K1": self.K1, "Ks": self.Ks}, Robot(self.u_max, self.omega_max))
        if bad:
            raise ScenarioError(*bad[0])

    def record(self, precision: str = "double", max_obstacles: int = 4) -> np.ndarray:
        """A 0-d array of dtype :func:`avoidance_dtype` holding these values.

        Raises
        ------
        ScenarioError
            More obstacles than ``max_obstacles`` (the count fixed at generation).
        """
        if len(self.obstacles) > max_obstacles:
            raise ScenarioError(
                "obstacles",
                f"{len(self.obstacles)} obstacles, but the controller was generated for at most {max_obstacles}",
            )
        rec = np.zeros((), avoidance_dtype(precision, max_obstacles))
        rec["target_x"], rec["target_y"] = self.target
        for k in ("K1", "Ks", "u_max", "chi_a", "chi_b"):
            rec[k] = getattr(self, k)
        rec["omega_max"] = self.omega_max if self.clamp_omega else 0.0
        rec["n_obstacles"] = len(self.obstacles)
        for i, o in enumerate(self.obstacles):
            rec["obstacles"][i] = o
        return rec


def from_scenario(scenario: Scenario) -> PositioningParams | AvoidanceParams:
    """Controller parameters of a ``positioning`` or ``avoidance`` scenario."""
    s = scenario
    if s.law == "positioning":
        g = s.gains
        return PositioningParams(s.target, g["K1"], g["Kp"], g["Ki"], s.robot.u_max, s.robot.omega_max)
    if s.law == "avoidance":
        obstacles = tuple((o.x, o.y, o.beta, o.delta) for o in s.obstacles)
        return AvoidanceParams(
            s.target,
            s.gains["K1"],
            s.gains["Ks"],
            s.robot.u_max,
            s.robot.omega_max,
            s.field.chi_a,
            s.field.chi_b,
            obstacles,
        )
    raise ScenarioError("law", f"C controllers are generated for positioning and avoidance, not {s.law!r}")
