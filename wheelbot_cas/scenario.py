"""Scenario files (TOML) → validated, frozen dataclasses.

The schema is documented in the README ("Scenario files"). Every violated condition
raises :class:`ScenarioError` naming the file, the key and the condition; the CLI
turns it into exit code 2 before anything is written.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
import warnings
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .laws import ALL_LAWS, FIELD_LAWS, gain_constraints
from .mpc_settings import MPCSettings, MPCSettingsError
from .validation import check_number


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

    def __init__(self, key: str, condition: str, file: str | None = None):
        self.key, self.condition, self.file = key, condition, file
        where = f"{file}: " if file else ""
        super().__init__(f"{where}[{key}] {condition}")


class ScenarioWarning(UserWarning):
    """A scenario is valid but questionable (e.g. a target inside an obstacle's field)."""


# ---------------------------------------------------------------------------
# schema: per law, the gain keys (None = required, else the default) and field keys
_GAINS: dict[str, dict[str, float | None]] = {
    "positioning": {"K1": None, "Kp": None, "Ki": None},
    "ipc": {"K1": None, "Kp": None, "Ki": None, "K_r": 0.025, "sample_time": 0.05},
    "villela": {"K_r": 0.025},
    "siegwart": {"k_rho": None, "k_alpha": None, "k_beta": None, "psi_goal": 0.0},
    "avoidance": {"K1": None, "Ks": None},
    "apf": {"K1": None, "Ks": None},
    "gaussian": {"K1": None, "Ks": None},
    "mpc": {},
}
#: gains that may be any real number (all others must be > 0, k_beta < 0)
_SIGNED_GAINS = {"psi_goal"}
_NEGATIVE_GAINS = {"k_beta"}

_FIELD: dict[str, dict[str, float | int | None]] = {
    "avoidance": {"beta": None, "delta": None, "n": None, "chi_a": None, "chi_b": None},
    "gaussian": {"beta": None, "delta": None, "delta0": None, "chi_a": math.nan, "chi_b": math.nan},
    "apf": {"beta": None, "delta0": None, "mu": 1.0, "chi_a": math.nan, "chi_b": math.nan},
    # MPC: the field (20)/(21) of the avoidance law, for the obstacle constraints and the BLF terminal cost
    "mpc": {"beta": None, "delta": None, "n": None, "chi_a": None, "chi_b": None},
}
_OBSTACLE_KEYS = {
    "avoidance": ("beta", "delta"),
    "gaussian": ("beta", "delta"),
    "apf": ("beta",),
    "mpc": ("beta", "delta"),
}
_TOP = {"name", "description", "law", "robot", "start", "target", "gains", "field", "obstacles", "sim", "mpc"}
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


def _number(value, key: str, **conditions):
    return check_number(value, key, error=ScenarioError, **conditions)


def _table(data, key: str, allowed, required=()) -> dict:
    if not isinstance(data, dict):
        raise ScenarioError(key, f"must be a table, got {type(data).__name__}")
    for k in data:
        if k not in allowed:
            raise ScenarioError(f"{key}.{k}" if key else k, f"unknown key; allowed: {', '.join(sorted(allowed))}")
    for k in required:
        if k not in data:
            raise ScenarioError(f"{key}.{k}" if key else k, "missing required key")
    return data


@dataclass(frozen=True)
class Robot:
    """Input limits of the unicycle (1): |u| ≤ u_max, |ω| ≤ ω_max = u_max / R_min."""

    u_max: float
    omega_max: float

    def __post_init__(self):
        _number(self.u_max, "robot.u_max", positive=True)
        _number(self.omega_max, "robot.omega_max", positive=True)


@dataclass(frozen=True)
class Obstacle:
    """A circular obstacle centre; ``beta``/``delta`` override the field's values."""

    x: float
    y: float
    beta: float
    delta: float


@dataclass(frozen=True)
class Field:
    """Field parameters: β, δ, n, χ_a, χ_b of (19)–(21), δ₀ and µ of (6)–(7), (18)."""

    beta: float = math.nan
    delta: float = math.nan
    n: int = 1
    chi_a: float = math.nan
    chi_b: float = math.nan
    delta0: float = math.nan
    mu: float = 1.0


#: Most RK4 steps a scenario may ask for: the samples are kept in memory (and written as CSV),
#: and the C backend counts steps in a C ``int``.
MAX_STEPS = 10_000_000


@dataclass(frozen=True)
class Sim:
    """Fixed-step RK4 settings: samples t_k = k·dt, k = 0 … round(t_final/dt)."""

    t_final: float
    dt: float
    tol: float

    def __post_init__(self):
        _number(self.t_final, "sim.t_final", positive=True)
        _number(self.dt, "sim.dt", positive=True)
        _number(self.tol, "sim.tol", positive=True)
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
    """A validated scenario: law, robot limits, start, target, gains, field, obstacles, sim."""

    name: str
    law: str
    robot: Robot
    start: tuple[float, float, float]
    target: tuple[float, float]
    gains: dict[str, float]
    sim: Sim
    field: Field = Field()
    obstacles: tuple[Obstacle, ...] = ()
    mpc: MPCSettings | None = None
    description: str = ""
    source: str | None = None
    warnings: tuple[str, ...] = dataclasses.field(default=(), compare=False)


# ---------------------------------------------------------------------------
def check_gain_constraints(law: str, gains: dict[str, float], robot: Robot) -> list[tuple[str, str]]:
    """Violations of the law's gain constraints ((11), (25), [8]), as (key, condition) pairs.

    The constraints are the Functions of :func:`wheelbot_cas.laws.gain_constraints`.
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


def _parse(data: dict, allow_constraint_violation: bool) -> tuple[dict, list[str]]:
    """Validate raw TOML data; returns Scenario keyword arguments and warnings."""
    notes: list[str] = []
    gains_required = () if data.get("law") == "mpc" else ("gains",)
    _table(data, "", _TOP, required=("name", "law", "robot", "start", "target", *gains_required, "sim"))
    name = data["name"]
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ScenarioError("name", f"must be a file stem of letters, digits, '_', '-', '.', got {name!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError("description", "must be a string")
    law = data["law"]
    if law not in ALL_LAWS:
        raise ScenarioError("law", f"must be one of {', '.join(ALL_LAWS)}, got {law!r}")

    rob = _table(data["robot"], "robot", {"u_max", "omega_max", "r_min"}, required=("u_max",))
    u_max = _number(rob["u_max"], "robot.u_max", positive=True)
    if ("omega_max" in rob) == ("r_min" in rob):
        raise ScenarioError("robot.omega_max", "give exactly one of robot.omega_max and robot.r_min")
    if "omega_max" in rob:
        omega_max = _number(rob["omega_max"], "robot.omega_max", positive=True)
    else:
        omega_max = u_max / _number(rob["r_min"], "robot.r_min", positive=True)
    robot = Robot(u_max, omega_max)

    st = _table(data["start"], "start", {"x", "y", "psi"}, required=("x", "y", "psi"))
    start = tuple(_number(st[k], f"start.{k}") for k in ("x", "y", "psi"))
    tg = _table(data["target"], "target", {"x", "y"}, required=("x", "y"))
    target = tuple(_number(tg[k], f"target.{k}") for k in ("x", "y"))

    spec = _GAINS[law]
    g = _table(data.get("gains", {}), "gains", set(spec), required=[k for k, v in spec.items() if v is None])
    gains = {}
    for k, default in spec.items():
        value = g.get(k, default)
        gains[k] = _number(
            value,
            f"gains.{k}",
            positive=k not in _SIGNED_GAINS | _NEGATIVE_GAINS,
            negative=k in _NEGATIVE_GAINS,
        )
    for key, condition in check_gain_constraints(law, gains, robot):
        if not allow_constraint_violation:
            raise ScenarioError(key, condition + " (use --allow-constraint-violation to run anyway)")
        notes.append(f"[{key}] {condition}; running anyway (--allow-constraint-violation)")

    fld = Field()
    field_needed = law in FIELD_LAWS or (law == "mpc" and data.get("obstacles"))
    if field_needed or (law == "mpc" and "field" in data):
        fspec = _FIELD[law]
        if "field" not in data:
            what = "with obstacles (constraints chi >= chi_b + margin, BLF terminal cost)" if law == "mpc" else ""
            raise ScenarioError("field", f"missing required table for law {law!r} {what}".rstrip())
        f = _table(data["field"], "field", set(fspec), required=[k for k, v in fspec.items() if v is None])
        values = {}
        for k, default in fspec.items():
            if k in f:
                values[k] = _number(f[k], f"field.{k}", positive=True, integer=(k == "n"))
            else:
                values[k] = default
        fld = Field(**values)
        if fld.chi_a <= fld.chi_b:
            raise ScenarioError("field.chi_a", f"must be > field.chi_b ({fld.chi_b:g}), got {fld.chi_a:g}")
        if math.isnan(fld.chi_a) != math.isnan(fld.chi_b):
            raise ScenarioError("field.chi_a", "give both field.chi_a and field.chi_b, or neither")
    elif "field" in data:
        raise ScenarioError("field", f"law {law!r} uses no potential field; remove the [field] table")

    obstacles = []
    raw_obs = data.get("obstacles", [])
    if not isinstance(raw_obs, list):
        raise ScenarioError("obstacles", "must be an array of tables ([[obstacles]])")
    if raw_obs and law not in _OBSTACLE_KEYS:  # the law would ignore them: the robot would not avoid them
        raise ScenarioError(
            "obstacles",
            f"law {law!r} does not avoid obstacles (only {', '.join(_OBSTACLE_KEYS)} do); "
            "remove the [[obstacles]] tables",
        )
    per_obstacle = _OBSTACLE_KEYS.get(law, ())
    for i, ob in enumerate(raw_obs):
        key = f"obstacles[{i}]"
        o = _table(ob, key, {"x", "y", *per_obstacle}, required=("x", "y"))
        obstacles.append(
            Obstacle(
                x=_number(o["x"], f"{key}.x"),
                y=_number(o["y"], f"{key}.y"),
                beta=_number(o["beta"], f"{key}.beta", positive=True) if "beta" in o else fld.beta,
                delta=_number(o["delta"], f"{key}.delta", positive=True) if "delta" in o else fld.delta,
            )
        )
    for i, ob in enumerate(obstacles):
        chi_start = math.hypot(start[0] - ob.x, start[1] - ob.y)
        if chi_start <= fld.chi_b:
            raise ScenarioError(
                "start",
                f"start is within chi_b = {fld.chi_b:g} of obstacles[{i}] (distance {chi_start:.4g})",
            )
        chi_target = math.hypot(target[0] - ob.x, target[1] - ob.y)
        if chi_target < fld.chi_a:
            notes.append(
                f"[target] target is within chi_a = {fld.chi_a:g} of obstacles[{i}] "
                f"(distance {chi_target:.4g}); the robot may stop short of it"
            )

    s = _table(data["sim"], "sim", {"t_final", "dt", "tol"}, required=("t_final", "dt", "tol"))
    sim = Sim(
        _number(s["t_final"], "sim.t_final", positive=True),
        _number(s["dt"], "sim.dt", positive=True),
        _number(s["tol"], "sim.tol", positive=True),
    )
    if law == "ipc" and sim.tol < gains["K_r"]:
        notes.append(
            f"[sim.tol] tol = {sim.tol:g} < gains.K_r = {gains['K_r']:g}: the law of [17] stops (u = 0) "
            "once d < K_r, so the run may never count as reached"
        )
    mpc = None
    if law == "mpc":
        try:
            mpc = MPCSettings.from_table(data.get("mpc", {}))
        except MPCSettingsError as err:
            raise ScenarioError(f"mpc.{err.key}", err.condition) from None
        ratio = mpc.Ts / sim.dt
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise ScenarioError("mpc.Ts", f"must be a positive multiple of sim.dt = {sim.dt:g}, got {mpc.Ts:g}")
        if mpc.Ts > sim.t_final:
            raise ScenarioError("mpc.Ts", f"must be <= sim.t_final = {sim.t_final:g}, got {mpc.Ts:g}")
    elif "mpc" in data:
        raise ScenarioError("mpc", f"law {law!r} is not the MPC; remove the [mpc] table")
    kwargs = dict(
        name=name,
        law=law,
        robot=robot,
        start=start,
        target=target,
        gains=gains,
        sim=sim,
        field=fld,
        obstacles=tuple(obstacles),
        mpc=mpc,
        description=description,
    )
    return kwargs, notes


def parse_scenario(data: dict, *, source: str | None = None, allow_constraint_violation=False) -> Scenario:
    """Validate a scenario given as a dict (the parsed TOML); see :func:`load_scenario`."""
    try:
        kwargs, notes = _parse(data, allow_constraint_violation)
    except ScenarioError as err:
        raise ScenarioError(err.key, err.condition, source) from None
    for note in notes:
        warnings.warn(f"{source or kwargs['name']}: {note}", ScenarioWarning, stacklevel=2)
    return Scenario(**kwargs, source=source, warnings=tuple(notes))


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
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError("(file)", f"is not valid TOML: {err}", str(path)) from None
    except UnicodeDecodeError as err:
        raise ScenarioError(
            "(file)", f"is not UTF-8 text (TOML must be): {err.reason} at byte {err.start}", str(path)
        ) from None
    except OSError as err:
        raise ScenarioError("(file)", f"cannot be read: {err.strerror}", str(path)) from None
    return parse_scenario(data, source=str(path), allow_constraint_violation=allow_constraint_violation)


def bundled_scenarios() -> list[Path]:
    """Paths of the paper's scenarios shipped with the package, sorted by name."""
    root = resources.files("wheelbot_cas") / "scenarios"
    return sorted(Path(str(p)) for p in root.iterdir() if p.name.endswith(".toml"))


def resolve_scenario(path: str | Path) -> Path:
    """A path as given, or the bundled scenario of that stem when no such file exists."""
    p = Path(path)
    if p.exists() or p.suffix == ".toml":
        return p
    for b in bundled_scenarios():
        if b.stem == str(path):
            return b
    return p
