"""The plant of a scenario as the simulator sees it: which blocks it has and its augmented state.

A :class:`PlantModel` is the structure of the plant between the law and the unicycle (1)
(:class:`~wheelbot_cas.config.plant.PlantSettings` plus the robot's limits and ``sim.dt``), hashable,
so the graph of :mod:`wheelbot_cas.sim.plant_graph` and the compiled C are cached per model. The
closed-loop state of a plant run is the law's state (x, y, ψ, z…) followed by the plant's own
(:class:`PlantLayout`): the actuator states a = (a_u, a_ω) of the lag, the held law output
(u, ω, ż…) and the sample counter of a sample-and-hold controller, and the 2·delay commands in
flight of a delay, oldest first. All of them start at 0 (the actuator at rest, the first sample at
t = 0, no command in flight: the robot gets (0, 0) for the first ``delay_steps`` steps).
"""

from __future__ import annotations

from dataclasses import dataclass

from wheelbot_cas.config.scenario import Scenario


@dataclass(frozen=True)
class PlantModel:
    """The blocks of a non-ideal plant.

    Attributes
    ----------
    saturate : bool
        Clip (u, ω) to [−u_max, u_max] × [−ω_max, ω_max].
    u_max, omega_max : float
        The limits (the scenario's robot).
    tau : float
        First-order lag time constant [s] (0: none).
    delay : int
        Input delay in steps.
    hold : int
        Steps per law evaluation of a sampled controller (1: every step).
    sampled : bool
        The law is evaluated at the samples (its output held over each step), not at the RK4 stages.
    noise_axes : tuple of bool
        Per axis of (x, y, ψ): whether the law's measurement has noise added (σ > 0).
    n_z : int
        The law's controller-state dimension.
    """

    saturate: bool
    u_max: float
    omega_max: float
    tau: float
    delay: int
    hold: int
    sampled: bool
    noise_axes: tuple[bool, bool, bool]
    n_z: int

    @property
    def layout(self) -> PlantLayout:
        """Where the plant's states sit in the closed-loop state."""
        return PlantLayout(self)

    @property
    def tag(self) -> str:
        """A short text naming the model, unique per model (part of the Function names)."""
        parts = []
        if self.saturate:
            parts.append(f"sat{self.u_max!r}_{self.omega_max!r}")
        if self.tau:
            parts.append(f"lag{self.tau!r}")
        if self.delay:
            parts.append(f"delay{self.delay}")
        if self.sampled:
            parts.append(f"hold{self.hold}")
        if any(self.noise_axes):
            parts.append("noise" + "".join("xyp"[i] for i, on in enumerate(self.noise_axes) if on))
        return "_".join(parts).replace(".", "p").replace("-", "m").replace("+", "") or "none"


@dataclass(frozen=True)
class PlantLayout:
    """Offsets of the blocks of the closed-loop state (x, y, ψ, z…, a…, held…, counter, in flight…)."""

    model: PlantModel

    @property
    def n_law(self) -> int:
        """3 + n_z: the law's part of the state."""
        return 3 + self.model.n_z

    @property
    def n_act(self) -> int:
        """2 with a lag (a_u, a_ω), else 0."""
        return 2 if self.model.tau > 0 else 0

    @property
    def n_held(self) -> int:
        """2 + n_z for a sample-and-hold controller with hold > 1 (held u, ω, ż…), else 0."""
        return 2 + self.model.n_z if self.model.sampled and self.model.hold > 1 else 0

    @property
    def n_counter(self) -> int:
        """1 with held outputs (steps since the last sample), else 0."""
        return 1 if self.n_held else 0

    @property
    def n_delay(self) -> int:
        """2·delay: the commands in flight."""
        return 2 * self.model.delay

    @property
    def size(self) -> int:
        """The whole closed-loop state's dimension."""
        return self.n_law + self.n_act + self.n_held + self.n_counter + self.n_delay

    def blocks(self, x):
        """``x`` split into (law state, actuator, held, counter, in flight); absent blocks are empty slices."""
        out, k = [], 0
        for n in (self.n_law, self.n_act, self.n_held, self.n_counter, self.n_delay):
            out.append(x[k : k + n])
            k += n
        return out


def plant_model(scenario: Scenario, n_z: int, zoh: bool = False) -> PlantModel | None:
    """The :class:`PlantModel` of ``scenario`` (``None`` for the ideal plant).

    ``zoh``: the plant of a controller that is not a Function of the graph (the MPC): it runs
    outside the graph, measures with the noise itself and hands in a held input; the model keeps
    the saturation, the lag and the delay.
    """
    p = scenario.plant
    if p.ideal:
        return None
    noise_axes = (False, False, False) if zoh else tuple(s > 0 for s in p.sigma)
    return PlantModel(
        saturate=p.saturate,
        u_max=scenario.robot.u_max,
        omega_max=scenario.robot.omega_max,
        tau=p.tau,
        delay=p.delay_steps,
        hold=1 if zoh else scenario.samples_per_control,
        sampled=p.delay_steps > 0 if zoh else p.sampled,
        noise_axes=noise_axes,
        n_z=n_z,
    )
