"""Settings of the plant between the law and the unicycle (the ``[plant]`` table of a scenario file).

A frozen dataclass that validates itself: every bad value raises :class:`PlantSettingsError`
naming the key(s) and the violated condition(s), all of them at once (the scenario loader turns
it into a :class:`~wheelbot_cas.config.scenario.ScenarioError` on ``plant.<key>``). The default,
``PlantSettings()``, is the ideal plant of the paper: the law's (u, ω) reach the unicycle (1)
unchanged, evaluated at every RK4 stage. The conditions that need the ``[sim]`` table (the delay
against the horizon, the control period against ``sim.dt``) are checked by the scenario.

What each setting does to the closed loop (the graph of :mod:`wheelbot_cas.sim.plant`), in the
order a command passes through them::

    measured q + noise ─▶ law, every control_period (held) ─▶ delay ─▶ saturation ─▶ lag ─▶ unicycle (1)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from wheelbot_cas.config.numbers import check_number

#: The measurement-noise standard deviations, per axis of q = (x, y, ψ).
SIGMA_KEYS = ("sigma_x", "sigma_y", "sigma_psi")
#: Largest seed (numpy's ``default_rng`` takes any non-negative int; a C-free bound keeps files portable).
MAX_SEED = 2**63 - 1


class PlantSettingsError(ValueError):
    """Plant settings are invalid: ``key`` violates ``condition`` (``others``: further (key, condition) pairs)."""

    def __init__(self, key: str, condition: str, others: tuple[tuple[str, str], ...] = ()):
        self.key, self.condition, self.others = key, condition, tuple(others)
        super().__init__("\n".join(f"[plant.{k}] {c}" if k else f"[plant] {c}" for k, c in self.pairs))

    @property
    def pairs(self) -> tuple[tuple[str, str], ...]:
        """Every (key, condition) of this error, the first included."""
        return ((self.key, self.condition), *self.others)

    @property
    def scenario_keys(self) -> tuple[tuple[str, str], ...]:
        """The pairs with the keys as in a scenario file: ``plant.<key>`` (``plant`` for the table)."""
        return tuple((f"plant.{k}" if k else "plant", c) for k, c in self.pairs)


@dataclass(frozen=True)
class PlantSettings:
    """The plant between the law and the unicycle (1); the default is the ideal plant (all off).

    Parameters
    ----------
    saturate : bool
        Clip the applied inputs to |u| ≤ u_max, |ω| ≤ ω_max (the scenario's ``[robot]``) before they
        reach the unicycle. The law computes its own (u, ω) as before; the metrics record both.
    tau : float
        Time constant [s] of a first-order actuator lag on both inputs (ȧ = (v − a)/τ, a(0) = 0,
        the unicycle driven by a); 0: no lag. ≥ 0.
    delay_steps : int
        Pure input delay in whole ``sim.dt`` steps: the input applied at step k is the one commanded
        at step k − delay_steps (zero before). ≥ 0, less than the simulation's steps.
    sigma_x, sigma_y, sigma_psi : float
        Standard deviations [m, m, rad] of Gaussian noise added to the state the law measures (the
        plant's state and every metric stay the true ones). ≥ 0.
    seed : int
        Seed of the noise: the noise at sample k is row k of
        ``numpy.random.default_rng(seed).standard_normal((N + 1, 3))`` times (σ_x, σ_y, σ_ψ)
        (:func:`wheelbot_cas.sim.noise.measurement_noise`). 0 … 2⁶³ − 1.
    control_period : float
        Sample-and-hold controller: the law is evaluated every ``control_period`` seconds (a
        multiple of ``sim.dt``) and its output held in between. 0 (the default): the law runs at
        every RK4 stage (a continuous-time controller), unless noise or a delay is given, which
        need a sampled controller: then it runs every ``sim.dt``.
    """

    saturate: bool = False
    tau: float = 0.0
    delay_steps: int = 0
    sigma_x: float = 0.0
    sigma_y: float = 0.0
    sigma_psi: float = 0.0
    seed: int = 0
    control_period: float = 0.0

    def __post_init__(self):
        errors: list[tuple[str, str]] = []

        def check(name: str, **conditions):
            try:
                object.__setattr__(self, name, check_number(getattr(self, name), name, error=_Pair, **conditions))
            except _Pair as err:
                errors.append((err.key, err.condition))

        if not isinstance(self.saturate, bool):
            errors.append(("saturate", f"must be true or false, got {self.saturate!r}"))
        for name in ("tau", *SIGMA_KEYS, "control_period"):
            check(name, nonnegative=True)
        for name in ("delay_steps", "seed"):
            check(name, nonnegative=True, integer=True)
        if isinstance(self.seed, int) and self.seed > MAX_SEED:
            errors.append(("seed", f"must be <= 2**63 - 1, got {self.seed}"))
        if errors:
            raise PlantSettingsError(*errors[0], others=tuple(errors[1:]))

    @property
    def ideal(self) -> bool:
        """Whether this is the ideal plant (every setting at its default): results as without ``[plant]``."""
        return self == PlantSettings()

    @property
    def noisy(self) -> bool:
        """Whether any σ is > 0."""
        return any(getattr(self, k) > 0 for k in SIGMA_KEYS)

    @property
    def sampled(self) -> bool:
        """Whether the law is evaluated at samples (control period, delay or noise given), not at RK4 stages."""
        return self.control_period > 0 or self.delay_steps > 0 or self.noisy

    @property
    def sigma(self) -> tuple[float, float, float]:
        """(σ_x, σ_y, σ_ψ)."""
        return tuple(getattr(self, k) for k in SIGMA_KEYS)

    @classmethod
    def from_table(cls, table: dict) -> PlantSettings:
        """Settings from a TOML table; unknown keys raise :class:`PlantSettingsError` (with the value errors)."""
        if not isinstance(table, dict):
            raise PlantSettingsError("", f"must be a table, got {type(table).__name__}")
        allowed = [f.name for f in dataclasses.fields(cls)]
        unknown = [(k, f"unknown key; allowed: {', '.join(sorted(allowed))}") for k in table if k not in allowed]
        try:
            settings = cls(**{k: v for k, v in table.items() if k in allowed})
        except PlantSettingsError as err:
            unknown.extend(err.pairs)
        if unknown:
            raise PlantSettingsError(*unknown[0], others=tuple(unknown[1:]))
        return settings

    def describe(self) -> str:
        """The non-default settings in words, e.g. ``saturate; tau = 0.2 s; delay 3 steps`` (``ideal`` if none)."""
        parts = ["saturate"] if self.saturate else []
        if self.tau:
            parts.append(f"tau = {self.tau:g} s")
        if self.delay_steps:
            parts.append(f"delay {self.delay_steps} steps")
        if self.noisy:
            parts.append(f"sigma (x, y, psi) = ({', '.join(f'{v:g}' for v in self.sigma)}), seed {self.seed}")
        if self.control_period:
            parts.append(f"control period {self.control_period:g} s")
        return "; ".join(parts) or "ideal"

    def to_dict(self) -> dict:
        """The settings as a plain dict (the keys of the ``[plant]`` table)."""
        return dataclasses.asdict(self)


class _Pair(Exception):
    """One (key, condition) from :func:`check_number`, collected by :class:`PlantSettings`."""

    def __init__(self, key: str, condition: str):
        self.key, self.condition = key, condition
        super().__init__(key, condition)
