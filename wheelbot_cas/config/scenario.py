"""Scenario files (TOML) → validated, frozen dataclasses.

The schema is documented in the README ("Scenario files"). Every violated condition
raises :class:`ScenarioError` naming the file, the key and the condition; the CLI
turns it into exit code 2 before anything is written.

The values are checked by the dataclasses themselves (``__post_init__``), so an object
built in Python or by :func:`dataclasses.replace` gets the same checks and messages as
a file; :func:`parse_scenario` checks only the TOML's structure (tables, unknown and
required keys) and adds the file name to the error.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType

from wheelbot_cas.config.mpc_settings import MPCSettings, MPCSettingsError
from wheelbot_cas.config.numbers import check_number
from wheelbot_cas.config.plant import PlantSettings, PlantSettingsError
from wheelbot_cas.graph.registry import LAW_SPECS, gain_constraints


class ScenarioError(ValueError):
    """A scenario violates the schema or a condition of the paper.

    Attributes
    ----------
    file : str or None
        The scenario file, when the scenario came from one.
    key : str
        Dotted key path, e.g. ``gains.Kp`` or ``obstacles[1].x``.
    condition : str
        The violated condition in words.
    """

    def __init__(self, key: str, condition: str, file: str | None = None, others: tuple = ()):
        self.key, self.condition, self.file = key, condition, file
        #: further errors of the same file, reported together (:attr:`errors` has them all)
        self.others = tuple(ScenarioError(o.key, o.condition, file) for o in others)
        where = f"{file}: " if file else ""
        text = f"{where}[{key}] {condition}"
        if self.others:
            text += "".join(f"\n{where}[{o.key}] {o.condition}" for o in self.others)
        super().__init__(text)

    @property
    def errors(self) -> tuple[ScenarioError, ...]:
        """Every error of this report, the first (:attr:`key`, :attr:`condition`) included."""
        return (ScenarioError(self.key, self.condition, self.file), *self.others)

    @classmethod
    def combined(cls, errors: list[ScenarioError]) -> ScenarioError:
        """One error reporting all of ``errors`` (at least one), in order, duplicates dropped."""
        seen, unique = set(), []
        for e in errors:
            if (e.key, e.condition) not in seen:
                seen.add((e.key, e.condition))
                unique.append(e)
        first = unique[0]
        return cls(first.key, first.condition, first.file, tuple(unique[1:]))

    def in_file(self, file: str | None) -> ScenarioError:
        """The same error, naming ``file`` (e.g. when a scenario file was being parsed)."""
        return ScenarioError(self.key, self.condition, file, self.others)

    def renamed(self, old: str, new: str) -> ScenarioError:
        """The same error with the key's leading ``old`` replaced by ``new`` (``obstacle`` → ``obstacles[1]``)."""
        key = new + self.key[len(old) :] if self.key.startswith(old) else self.key
        return ScenarioError(key, self.condition, self.file, tuple(o.renamed(old, new) for o in self.others))


class ScenarioWarning(UserWarning):
    """A scenario is valid but questionable (e.g. a target inside an obstacle's field)."""


# ---------------------------------------------------------------------------
# schema: per law, the gain keys, field keys and obstacle keys are the registry's
# (wheelbot_cas.graph.registry.LAW_SPECS); here only the tables every scenario has
_TOP = {"name", "description", "law", "robot", "start", "target", "gains", "field", "obstacles", "sim", "mpc", "plant"}
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _number(value, key: str, **conditions):
    return check_number(value, key, error=ScenarioError, **conditions)


#: largest |coordinate| [m] of a start, target or obstacle (and |ψ| [rad]): squares of larger ones overflow
#: the distances (1.7e308 passed validation and broke the plots); 1e9 m is a million kilometres
MAX_COORDINATE = 1e9


def _coordinate(value, key: str) -> float:
    v = _number(value, key)
    if abs(v) > MAX_COORDINATE:
        raise ScenarioError(key, f"must be within ±{MAX_COORDINATE:.0e} (squared distances overflow beyond), got {v!r}")
    return v


def _unset_or_positive(value, key: str) -> float:
    """A parameter that a law may not use: NaN (not given) or a finite number > 0."""
    if isinstance(value, float) and math.isnan(value):
        return value
    return _number(value, key, positive=True)


def _refuse_nan(table: dict, key: str) -> None:
    """In a file, ``nan`` is a value given (and refused as non-finite), not the dataclasses' "not given"."""
    for k, v in table.items():
        if isinstance(v, float) and math.isnan(v):
            _number(v, f"{key}.{k}")  # raises: must be finite


def _set(obj, name: str, value) -> None:
    """Store a validated (normalised) value on a frozen dataclass, in ``__post_init__``."""
    object.__setattr__(obj, name, value)


def _table(data, key: str, allowed, required=()) -> dict:
    if not isinstance(data, dict):
        raise ScenarioError(key, f"must be a table, got {type(data).__name__}")
    for k in data:
        if k not in allowed:
            keys = ", ".join(sorted(allowed)) or "none (this law takes no such key)"
            raise ScenarioError(f"{key}.{k}" if key else k, f"unknown key; allowed: {keys}")
    for k in required:
        if k not in data:
            raise ScenarioError(f"{key}.{k}" if key else k, "missing required key")
    return data


@dataclass(frozen=True)
class Robot:
    """Input limits of the unicycle (1): |u| ≤ u_max, |ω| ≤ ω_max = u_max / R_min.

    Validated on construction (both finite and > 0); errors name ``robot.<key>``.
    """

    u_max: float
    omega_max: float

    def __post_init__(self):
        _set(self, "u_max", _number(self.u_max, "robot.u_max", positive=True))
        _set(self, "omega_max", _number(self.omega_max, "robot.omega_max", positive=True))


@dataclass(frozen=True)
class Obstacle:
    """A circular obstacle centre (x, y) and its field parameters β, δ.

    ``beta``/``delta`` NaN (the default) mean "the field's value": a :class:`Scenario`
    fills them from its :class:`Field`. Validated on construction (x, y finite; β, δ NaN
    or > 0); errors name ``obstacle.<key>``, ``obstacles[i].<key>`` in a scenario file.
    """

    x: float
    y: float
    beta: float = math.nan
    delta: float = math.nan

    def __post_init__(self):
        _set(self, "x", _coordinate(self.x, "obstacle.x"))
        _set(self, "y", _coordinate(self.y, "obstacle.y"))
        _set(self, "beta", _unset_or_positive(self.beta, "obstacle.beta"))
        _set(self, "delta", _unset_or_positive(self.delta, "obstacle.delta"))


@dataclass(frozen=True)
class Field:
    """Field parameters: β, δ, n, χ_a, χ_b of (19)–(21), δ₀ and µ of (6)–(7), (18).

    NaN means "not given"; which ones a law needs is checked by :class:`Scenario`.
    Validated on construction (given values > 0, n an integer ≥ 1, χ_a > χ_b, both
    or neither of χ_a, χ_b); errors name ``field.<key>``.
    """

    beta: float = math.nan
    delta: float = math.nan
    n: int = 1
    chi_a: float = math.nan
    chi_b: float = math.nan
    delta0: float = math.nan
    mu: float = 1.0

    def __post_init__(self):
        for k in ("beta", "delta"):
            _set(self, k, _unset_or_positive(getattr(self, k), f"field.{k}"))
        _set(self, "n", _number(self.n, "field.n", positive=True, integer=True))
        for k in ("chi_a", "chi_b", "delta0"):
            _set(self, k, _unset_or_positive(getattr(self, k), f"field.{k}"))
        _set(self, "mu", _number(self.mu, "field.mu", positive=True))
        if self.chi_a <= self.chi_b:
            raise ScenarioError("field.chi_a", f"must be > field.chi_b ({self.chi_b:g}), got {self.chi_a:g}")
        if math.isnan(self.chi_a) != math.isnan(self.chi_b):
            raise ScenarioError("field.chi_a", "give both field.chi_a and field.chi_b, or neither")

    @property
    def given(self) -> bool:
        """Whether any of β, δ, χ_a, χ_b, δ₀ is given (not NaN)."""
        return any(not math.isnan(getattr(self, k)) for k in _FIELD_FLOATS)


#: Field parameters that are NaN when not given (n and mu have numeric defaults).
_FIELD_FLOATS = tuple(
    f.name for f in dataclasses.fields(Field) if isinstance(f.default, float) and math.isnan(f.default)
)


#: Most RK4 steps a scenario may ask for: the samples are kept in memory (and written as CSV),
#: and the C backend counts steps in a C ``int``.
MAX_STEPS = 10_000_000


@dataclass(frozen=True)
class Sim:
    """Fixed-step RK4 settings: samples t_k = k·dt, k = 0 … round(t_final/dt).

    Validated on construction (all > 0, dt < t_final, at most :data:`MAX_STEPS` steps);
    errors name ``sim.<key>``.
    """

    t_final: float
    dt: float
    tol: float

    def __post_init__(self):
        _set(self, "t_final", _number(self.t_final, "sim.t_final", positive=True))
        _set(self, "dt", _number(self.dt, "sim.dt", positive=True))
        _set(self, "tol", _number(self.tol, "sim.tol", positive=True))
        if self.dt >= self.t_final:
            raise ScenarioError("sim.dt", f"must be < sim.t_final ({self.t_final}), got {self.dt}")
        ratio = self.t_final / self.dt
        if not math.isfinite(ratio) or round(ratio) > MAX_STEPS:  # inf: a subnormal dt
            raise ScenarioError(
                "sim.dt",
                f"gives round(t_final/dt) = {ratio:.4g} steps, more than the {MAX_STEPS:.0e} allowed "
                f"(every sample is kept), with t_final = {self.t_final:g}, dt = {self.dt:g}",
            )

    @property
    def steps(self) -> int:
        """Number of RK4 steps, round(t_final/dt)."""
        return round(self.t_final / self.dt)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: law, robot limits, start, target, gains, field, obstacles, sim.

    Validated on construction, whether built by :func:`parse_scenario` or by hand (and
    again by :func:`dataclasses.replace`): every violated condition raises
    :class:`ScenarioError` naming the key as in a scenario file (``gains.K1``,
    ``field.chi_b``, ``obstacles[1].delta``, ``mpc.Ts``). Construction normalises:
    numbers become ``float``, ``gains`` gets the law's defaults, obstacles without
    β/δ take the field's, law ``mpc`` without settings gets ``MPCSettings()``.

    Parameters
    ----------
    plant : PlantSettings
        The plant between the law and the unicycle (:mod:`wheelbot_cas.config.plant`); the default
        is the ideal plant of the paper.
    allow_constraint_violation : bool
        Turn violations of the gain constraints ((11), (25), [8]) into warnings.

    Attributes
    ----------
    warnings : tuple of str
        The :class:`ScenarioWarning` messages of this scenario (also issued on construction).
    """

    name: str
    law: str
    robot: Robot
    start: tuple[float, float, float]
    target: tuple[float, float]
    gains: Mapping[str, float]
    sim: Sim
    field: Field = Field()
    obstacles: tuple[Obstacle, ...] = ()
    mpc: MPCSettings | None = None
    description: str = ""
    source: str | None = None
    plant: PlantSettings = PlantSettings()
    allow_constraint_violation: bool = dataclasses.field(default=False, compare=False)
    warnings: tuple[str, ...] = dataclasses.field(default=(), compare=False, init=False)

    def __post_init__(self):
        notes = self._validate()  # ScenarioError; parse_scenario adds the file
        _set(self, "warnings", tuple(notes))
        for note in notes:
            warnings.warn(f"{self.source or self.name}: {note}", ScenarioWarning, stacklevel=3)

    def _validate(self) -> list[str]:
        """Check and normalise every field; returns the warnings."""
        if not isinstance(self.name, str) or not _NAME_RE.match(self.name):
            raise ScenarioError("name", f"must be a file stem of letters, digits, '_', '-', '.', got {self.name!r}")
        if not isinstance(self.description, str):
            raise ScenarioError("description", "must be a string")
        law = self.law
        if not isinstance(law, str) or law not in LAW_SPECS:
            raise ScenarioError("law", f"must be one of {', '.join(LAW_SPECS)}, got {law!r}")
        for key, cls in (("robot", Robot), ("sim", Sim), ("field", Field)):
            if not isinstance(getattr(self, key), cls):
                raise ScenarioError(key, f"must be a {cls.__name__}, got {type(getattr(self, key)).__name__}")
        if not isinstance(self.allow_constraint_violation, bool):
            raise ScenarioError("allow_constraint_violation", "must be true or false")
        _set(self, "start", self._point("start", self.start, ("x", "y", "psi")))
        _set(self, "target", self._point("target", self.target, ("x", "y")))
        notes = self._check_gains()
        self._check_field()
        notes += self._check_obstacles()
        sim = self.sim
        if law == "ipc" and sim.tol < self.gains["K_r"]:
            notes.append(
                f"[sim.tol] tol = {sim.tol:g} < gains.K_r = {self.gains['K_r']:g}: the law of [17] stops (u = 0) "
                "once d < K_r, so the run may never count as reached"
            )
        self._check_mpc()
        self._check_plant()
        return notes

    @staticmethod
    def _point(key: str, value, names: tuple[str, ...]) -> tuple[float, ...]:
        if not isinstance(value, tuple | list) or len(value) != len(names):
            raise ScenarioError(key, f"must be ({', '.join(names)}), got {value!r}")
        return tuple(_coordinate(v, f"{key}.{k}") for k, v in zip(names, value, strict=True))

    def _check_gains(self) -> list[str]:
        """The law's gains: known keys, required ones given, signs, defaults; the constraints (11)/(25)/[8]."""
        if not isinstance(self.gains, Mapping):
            raise ScenarioError("gains", f"must be a table (dict), got {type(self.gains).__name__}")
        spec = LAW_SPECS[self.law].gains
        _table(dict(self.gains), "gains", {g.name for g in spec}, required=[g.name for g in spec if g.required])
        gains = {}
        for g in spec:
            gains[g.name] = _number(
                self.gains.get(g.name, g.default),
                f"gains.{g.name}",
                positive=g.sign == "positive",
                negative=g.sign == "negative",
            )
        # read-only: a validated scenario cannot be changed behind its checks (s.gains["K1"] = 1000 raises)
        _set(self, "gains", MappingProxyType(gains))
        notes = []
        for key, condition in check_gain_constraints(self.law, gains, self.robot):
            if not self.allow_constraint_violation:
                raise ScenarioError(key, condition + " (use --allow-constraint-violation to run anyway)")
            notes.append(f"[{key}] {condition}; running anyway (--allow-constraint-violation)")
        return notes

    def _check_field(self) -> None:
        """The field parameters the law needs are given; a law without a field has none."""
        law, fld = self.law, self.field
        spec = LAW_SPECS[law]
        if not spec.field:
            if fld.given:
                raise ScenarioError("field", f"law {law!r} uses no potential field; remove the [field] table")
            return
        if spec.field_only_with_obstacles and not (self.obstacles or fld.given):
            return
        required = [k.name for k in spec.field if k.required and k.name in _FIELD_FLOATS]
        missing = [k for k in required if math.isnan(getattr(fld, k))]
        if missing == required:
            raise ScenarioError("field", f"missing required table for law {law!r} {spec.field_note}".rstrip())
        if missing:
            raise ScenarioError(f"field.{missing[0]}", f"missing required key (law {law!r} uses it)")

    def _check_obstacles(self) -> list[str]:
        """Obstacles: only for laws that avoid them, β/δ from the field, start outside χ_b (target: warning)."""
        if not isinstance(self.obstacles, tuple | list):
            raise ScenarioError("obstacles", "must be an array of tables ([[obstacles]])")
        law, fld = self.law, self.field
        if self.obstacles and not LAW_SPECS[law].takes_obstacles:  # the robot would not avoid them
            avoiding = [n for n, s in LAW_SPECS.items() if s.takes_obstacles]
            raise ScenarioError(
                "obstacles",
                f"law {law!r} does not avoid obstacles (only {', '.join(avoiding)} do); "
                "remove the [[obstacles]] tables",
            )
        obstacles, notes = [], []
        for i, ob in enumerate(self.obstacles):
            key = f"obstacles[{i}]"
            if not isinstance(ob, Obstacle):
                raise ScenarioError(key, f"must be an Obstacle, got {type(ob).__name__}")
            # an obstacle without its own beta/delta takes the field's (which _check_field required)
            own = {k: getattr(fld, k) for k in ("beta", "delta") if math.isnan(getattr(ob, k))}
            ob = dataclasses.replace(ob, **own) if own else ob
            obstacles.append(ob)
            chi_start = math.hypot(self.start[0] - ob.x, self.start[1] - ob.y)
            if chi_start <= fld.chi_b:
                raise ScenarioError(
                    "start",
                    f"start is within chi_b = {fld.chi_b:g} of obstacles[{i}] (distance {chi_start:.4g})",
                )
            chi_target = math.hypot(self.target[0] - ob.x, self.target[1] - ob.y)
            if chi_target < fld.chi_a:
                notes.append(
                    f"[target] target is within chi_a = {fld.chi_a:g} of obstacles[{i}] "
                    f"(distance {chi_target:.4g}); the robot may stop short of it"
                )
        _set(self, "obstacles", tuple(obstacles))
        return notes

    def _check_mpc(self) -> None:
        """MPC settings only for a receding-horizon law (default ``MPCSettings()``); Ts = k·sim.dt ≤ t_final."""
        if not LAW_SPECS[self.law].receding_horizon:
            if self.mpc is not None:
                raise ScenarioError("mpc", f"law {self.law!r} is not the MPC; remove the [mpc] table")
            return
        if self.mpc is None:
            _set(self, "mpc", MPCSettings())
        mpc, sim = self.mpc, self.sim
        if not isinstance(mpc, MPCSettings):
            raise ScenarioError("mpc", f"must be MPCSettings, got {type(mpc).__name__}")
        if not _multiple_of(mpc.Ts, sim.dt):
            raise ScenarioError("mpc.Ts", f"must be a positive multiple of sim.dt = {sim.dt:g}, got {mpc.Ts:g}")
        if mpc.Ts > sim.t_final:
            raise ScenarioError("mpc.Ts", f"must be <= sim.t_final = {sim.t_final:g}, got {mpc.Ts:g}")

    def _check_plant(self) -> None:
        """The plant against the sim: delay shorter than the run, control period k·sim.dt ≤ t_final (not MPC)."""
        plant, sim = self.plant, self.sim
        if not isinstance(plant, PlantSettings):
            raise ScenarioError("plant", f"must be PlantSettings, got {type(plant).__name__}")
        errors = []
        if plant.delay_steps >= sim.steps:
            errors.append(
                ScenarioError(
                    "plant.delay_steps",
                    f"must be < the run's {sim.steps} steps (round(sim.t_final/sim.dt)): a delay of "
                    f"{plant.delay_steps} steps ({plant.delay_steps * sim.dt:g} s) never lets an input reach "
                    "the robot",
                )
            )
        if 0 < plant.tau < sim.dt / 2:
            errors.append(
                ScenarioError(
                    "plant.tau",
                    f"must be 0 (no lag) or >= sim.dt / 2 = {sim.dt / 2:g}: the RK4 step of the lag is "
                    f"inaccurate beyond dt/tau = 2 and diverges beyond 2.79, got {plant.tau:g}",
                )
            )
        if plant.control_period > 0:
            if LAW_SPECS[self.law].receding_horizon:
                errors.append(
                    ScenarioError(
                        "plant.control_period",
                        f"law {self.law!r} updates every mpc.Ts; remove plant.control_period (got "
                        f"{plant.control_period:g})",
                    )
                )
            else:
                if not _multiple_of(plant.control_period, sim.dt):
                    errors.append(
                        ScenarioError(
                            "plant.control_period",
                            f"must be a positive multiple of sim.dt = {sim.dt:g}, got {plant.control_period:g}",
                        )
                    )
                elif plant.control_period > sim.t_final:
                    errors.append(
                        ScenarioError(
                            "plant.control_period",
                            f"must be <= sim.t_final = {sim.t_final:g}, got {plant.control_period:g}",
                        )
                    )
        if errors:
            raise ScenarioError.combined(errors)

    @property
    def samples_per_control(self) -> int:
        """Simulation samples per evaluation of a sampled law, round(plant.control_period / sim.dt) (1 if 0)."""
        return max(round(self.plant.control_period / self.sim.dt), 1)

    @property
    def samples_per_update(self) -> int:
        """Law ``mpc``: simulation samples per control update, round(mpc.Ts / sim.dt) (≥ 1)."""
        return round(self.mpc.Ts / self.sim.dt)


def _multiple_of(period: float, dt: float) -> bool:
    """Whether ``period`` is k·dt for an integer k ≥ 1 (to 1e-9 relative: 0.3/0.1 is 2.9999999999999996)."""
    ratio = period / dt
    return abs(ratio - round(ratio)) <= 1e-9 * max(1.0, ratio) and round(ratio) >= 1


# ---------------------------------------------------------------------------
def check_gain_constraints(law: str, gains: dict[str, float], robot: Robot) -> list[tuple[str, str]]:
    """Violations of the law's gain constraints ((11), (25), [8]), as (key, condition) pairs.

    The constraints are the Functions of the law's record,
    :meth:`wheelbot_cas.graph.registry.LawSpec.gain_constraints`.
    """
    values = {**gains, "u_max": robot.u_max, "omega_max": robot.omega_max}
    out = []
    for c in gain_constraints(law):
        f = c.margin
        margin = float(f.call({n: values[n] for n in f.name_in()})["margin"])
        if not (margin > 0 if c.strict else margin >= 0):
            args = ", ".join(f"{n} = {values[n]:g}" for n in f.name_in())
            out.append((c.key, f"violates {c.equation}: {c.text} fails ({args}; margin {margin:.4g})"))
    return out


def _from_toml(data: dict, source: str | None, allow_constraint_violation: bool) -> Scenario:
    """The TOML's structure (tables, known and required keys) → the dataclasses, which check the values.

    Every table is checked even when another one is wrong, and all their errors are reported
    together (:meth:`ScenarioError.combined`); the checks across tables (gains and their
    constraint, the start against the obstacles) run once the tables they need are valid.
    """
    law = data.get("law") if isinstance(data, dict) else None
    known = LAW_SPECS.get(law) if isinstance(law, str) else None  # per-law keys; Scenario reports a bad law
    gains_required = ("gains",) if known is None or known.gains else ()  # a law without gains needs no table
    _table(data, "", _TOP, required=("name", "law", "robot", "start", "target", *gains_required, "sim"))
    errors: list[ScenarioError] = []
    failed: set[str] = set()

    def attempt(table: str, build):
        try:
            return build()
        except ScenarioError as err:
            errors.extend(err.errors)
            failed.add(table)
            return None

    robot = attempt("robot", lambda: _robot(data["robot"]))
    st = attempt("start", lambda: _table(data["start"], "start", {"x", "y", "psi"}, required=("x", "y", "psi")))
    tg = attempt("target", lambda: _table(data["target"], "target", {"x", "y"}, required=("x", "y")))
    fld = attempt("field", lambda: _field(data, known)) if "field" in data else Field()
    obstacles = attempt("obstacles", lambda: _obstacles(data, known))
    s = attempt("sim", lambda: _table(data["sim"], "sim", {"t_final", "dt", "tol"}, required=("t_final", "dt", "tol")))
    sim = attempt("sim", lambda: Sim(s["t_final"], s["dt"], s["tol"])) if s is not None else None
    mpc = attempt("mpc", lambda: _mpc(data["mpc"])) if "mpc" in data else None
    plant = attempt("plant", lambda: _plant(data["plant"])) if "plant" in data else PlantSettings()

    def build(check_constraints: bool) -> Scenario:
        return Scenario(
            name=data["name"],
            law=law,
            robot=robot if robot is not None else Robot(1.0, 1.0),
            start=tuple(st[k] for k in ("x", "y", "psi")) if st is not None else (1e9, 1e9, 0.0),
            target=tuple(tg[k] for k in ("x", "y")) if tg is not None else (0.0, 0.0),
            gains=data.get("gains", {}),
            sim=sim if sim is not None else Sim(2.0, 1.0, 1.0),
            field=fld if fld is not None else Field(),
            obstacles=tuple(obstacles or ()),
            mpc=mpc,
            description=data.get("description", ""),
            source=source,
            plant=plant if plant is not None else PlantSettings(),
            allow_constraint_violation=allow_constraint_violation or not check_constraints,
        )

    if not errors:
        return build(True)
    # the checks across tables, on stand-ins for the broken tables; their errors about a stand-in are dropped
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            build(check_constraints="robot" not in failed)
    except ScenarioError as err:
        # the plant's checks against [sim] are about the stand-in when [sim] failed
        dropped = failed | {"start"} | ({"plant"} if "sim" in failed else set())
        errors.extend(e for e in err.errors if e.key.split(".")[0].split("[")[0] not in dropped)
    raise ScenarioError.combined(errors)


def _robot(table) -> Robot:
    rob = _table(table, "robot", {"u_max", "omega_max", "r_min"}, required=("u_max",))
    if ("omega_max" in rob) == ("r_min" in rob):
        raise ScenarioError("robot.omega_max", "give exactly one of robot.omega_max and robot.r_min")
    if "omega_max" in rob:
        return Robot(rob["u_max"], rob["omega_max"])
    # ω_max = u_max / R_min; a bad u_max is reported by Robot, which checks it first
    r_min = _number(rob["r_min"], "robot.r_min", positive=True)
    u_max = rob["u_max"]
    omega_max = u_max / r_min if isinstance(u_max, int | float) and not isinstance(u_max, bool) else math.nan
    if math.isinf(omega_max):  # a finite u_max over a subnormal r_min
        raise ScenarioError("robot.r_min", f"gives omega_max = u_max / r_min = inf (r_min = {r_min:g}); must be larger")
    return Robot(u_max, omega_max)


def _field(data: dict, known) -> Field:
    spec = known.field_defaults if known else None
    allowed = set(spec) if spec else {f.name for f in dataclasses.fields(Field)}  # Scenario refuses it
    # n has a Python default (1), but a file must give it where the law uses it (README schema)
    f = _table(data["field"], "field", allowed, required=("n",) if spec and "n" in spec else ())
    _refuse_nan(f, "field")
    return Field(**f)


def _obstacles(data: dict, known) -> list[Obstacle]:
    raw_obs = data.get("obstacles", [])
    if not isinstance(raw_obs, list):
        raise ScenarioError("obstacles", "must be an array of tables ([[obstacles]])")
    obstacles, errors = [], []
    for i, ob in enumerate(raw_obs):
        key = f"obstacles[{i}]"
        try:
            o = _table(ob, key, {"x", "y", *(known.obstacle_keys if known else ())}, required=("x", "y"))
            _refuse_nan(o, key)
        except ScenarioError as err:
            errors.extend(err.errors)
            continue
        try:
            obstacles.append(Obstacle(**o))
        except ScenarioError as err:  # a lone Obstacle names its keys obstacle.<key>
            errors.extend(err.renamed("obstacle", key).errors)
    if errors:
        raise ScenarioError.combined(errors)
    return obstacles


def _mpc(table) -> MPCSettings:
    try:
        return MPCSettings.from_table(table)
    except MPCSettingsError as err:
        raise ScenarioError(err.scenario_key, err.condition) from None


def _plant(table) -> PlantSettings:
    try:
        return PlantSettings.from_table(table)
    except PlantSettingsError as err:
        raise ScenarioError.combined([ScenarioError(k, c) for k, c in err.scenario_keys]) from None


def parse_scenario(data: dict, *, source: str | None = None, allow_constraint_violation=False) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML); see :func:`load_scenario`.

    Only the TOML's structure is checked here; the values are checked by the dataclasses
    (:class:`Scenario` and its parts), the same checks as for objects built by hand.

    Parameters
    ----------
    data : dict
        The tables of a scenario file (``tomllib.load`` of it, or built in Python).
    source : str, optional
        The file name errors carry.
    allow_constraint_violation : bool
        Turn violations of the gain constraints (11)/(25)/[8] into warnings.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Naming ``source``, the key and the violated condition.
    """
    try:
        return _from_toml(data, source, allow_constraint_violation)
    except ScenarioError as err:
        raise err.in_file(source) from None


def load_scenario(path: str | Path, *, allow_constraint_violation: bool = False) -> Scenario:
    """Load and validate a scenario TOML file.

    Parameters
    ----------
    path : str or Path
        A TOML file, or the name of a bundled scenario (see :func:`bundled_scenarios`).
    allow_constraint_violation : bool
        Turn violations of the gain constraints (11)/(25) into warnings.

    Raises
    ------
    ScenarioError
        Naming the file, the key and the violated condition.
    """
    path = resolve_scenario(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
        # a UTF-8 byte-order mark (some Windows editors write one) is not TOML: read past it
        data = tomllib.loads(raw.removeprefix(b"\xef\xbb\xbf").decode("utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError("(file)", f"is not valid TOML: {err}", str(path)) from None
    except UnicodeDecodeError as err:
        raise ScenarioError(
            "(file)", f"is not UTF-8 text (TOML must be): {err.reason} at byte {err.start}", str(path)
        ) from None
    except OSError as err:
        hint = _close_bundled_names(path) if isinstance(err, FileNotFoundError) else ""
        raise ScenarioError("(file)", f"cannot be read: {err.strerror}{hint}", str(path)) from None
    return parse_scenario(data, source=str(path), allow_constraint_violation=allow_constraint_violation)


def bundled_scenarios() -> list[Path]:
    """Paths of the paper's scenarios shipped with the package, sorted by name."""
    root = resources.files("wheelbot_cas.config") / "scenarios"
    return sorted(Path(str(p)) for p in root.iterdir() if p.name.endswith(".toml"))


def _close_bundled_names(path: Path) -> str:
    """For a file not found: the bundled scenarios of a close name, as a hint (empty if none)."""
    names = [b.stem for b in bundled_scenarios()]
    stem = path.stem.lower()
    # a partial name (`fig12`, `start3`) matches every bundled name containing it; else the close spellings
    partial = [n for n in names if stem and stem in n.lower()]
    close = partial or difflib.get_close_matches(path.stem, names, n=3, cutoff=0.6)
    what = "matching" if partial else "of a close name"
    return f"; bundled scenarios {what}: {', '.join(close)} (see `wheelbot-cas list`)" if close else ""


def resolve_scenario(path: str | Path) -> Path:
    """A path as given, or the bundled scenario of that stem when no such file exists.

    A folder of that name does not hide the bundled scenario (``simulate NAME --out NAME``
    creates one).
    """
    p = Path(path)
    if p.is_file() or p.suffix == ".toml":
        return p
    for b in bundled_scenarios():
        if b.stem == str(path):
            return b
    return p
