"""Parameter sweeps: a grid over gains and field parameters, each point run from a fixed start family.

``--param NAME=LO:HI:N`` (repeatable) sweeps ``NAME`` over N values from LO to HI (linear;
the switch order ``n`` over the integers LO … HI). NAME is a gain of the scenario's law
(``K1``, ``Ks``, ``Kp`` …), a field key it uses (``beta``, ``delta``, ``n``, ``chi_a``,
``chi_b``, ``delta0``, ``mu``; ``beta``/``delta`` set every obstacle's value) or a robot limit
(``u_max``, ``omega_max``). Every point is a validated :class:`Scenario` (gain constraints
(11)/(25) may be violated: they are evaluated on the registry's constraint Functions and
reported, not refused). Each point runs the same starts (a grid × headings over the
extent, plus the scenario's start) in the batch engine, one parameter row per run.

Per point (:data:`POINT_METRICS`): the success rate, the median and worst t_reach of the
reached runs, the min clearance, and the saturation the batch engine can measure: the peak
ratios max|u|/u_max and max|ω|/ω_max over the runs and the fraction of runs whose |u| or
|ω| exceeded its limit at some sample. (The engine accumulates maxima, not the time spent
above a limit, so the *time fraction* above the limit is not available.) The Pareto front
is taken over (median t_reach ↓, min clearance ↑, peak ω ratio ↓).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wheelbot_cas.config.scenario import Scenario, ScenarioError, ScenarioWarning
from wheelbot_cas.graph.registry import LAW_SPECS
from wheelbot_cas.sim.ensembles.basin import OUTCOMES, check_basin, headings, stall_settings
from wheelbot_cas.sim.ensembles.basin import BasinSettings as _Grid
from wheelbot_cas.sim.ensembles.runner import (
    Block,
    EnsembleError,
    check_memory,
    check_simd,
    driver_info,
    run_ensemble,
)
from wheelbot_cas.sim.problem import build_problem

__all__ = [
    "POINT_METRICS",
    "ParamRange",
    "SweepSettings",
    "SweepResult",
    "parse_param",
    "sweepable",
    "sweep_points",
    "sweep_starts",
    "run_sweep",
    "check_sweep",
    "pareto_front",
]

#: metric name -> what it is (per parameter point, over its runs)
POINT_METRICS = {
    "success_rate": "fraction of the runs that reached the target",
    "t_reach_median": "median t_reach of the reached runs [s]",
    "t_reach_worst": "largest t_reach of the reached runs [s]",
    "min_clearance": "smallest distance to an obstacle centre over all runs [m]",
    "sat_u_peak": "max over runs of max|u| / u_max",
    "sat_omega_peak": "max over runs of max|omega| / omega_max",
    "sat_runs_fraction": "fraction of runs with |u| > u_max or |omega| > omega_max at some sample",
}
_ROBOT_KEYS = ("u_max", "omega_max")


def _all_names() -> set[str]:
    names = set(_ROBOT_KEYS)
    for s in LAW_SPECS.values():
        names |= {g.name for g in s.gains} | {k.name for k in s.field}
    return names


def sweepable(law: str) -> tuple[str, ...]:
    """The parameters of ``law`` a sweep may vary: its gains, its field's keys (χ_a/χ_b only where the
    Function takes them), u_max, ω_max."""
    spec = LAW_SPECS[law]
    field = [k.name for k in spec.field if k.function_input or k.name == "n"]
    return (*[g.name for g in spec.gains], *field, *_ROBOT_KEYS)


@dataclass(frozen=True)
class ParamRange:
    """``NAME=LO:HI:N``: N values from LO to HI."""

    name: str
    lo: float
    hi: float
    n: int

    @property
    def values(self) -> np.ndarray:
        if self.name == "n":
            return np.arange(int(self.lo), int(self.hi) + 1, dtype=float)
        return np.linspace(self.lo, self.hi, self.n)

    @property
    def text(self) -> str:
        return f"{self.name}={self.lo:g}:{self.hi:g}:{self.n}"


def parse_param(text: str, law: str | None = None) -> ParamRange:
    """Parse ``NAME=LO:HI:N``; with ``law``, check that the law has NAME.

    Raises
    ------
    EnsembleError
        (option ``--param``) bad syntax, non-finite bounds, N < 1, LO > HI (reversed), LO = HI
        with N > 1 (empty), an unknown NAME or one ``law`` does not have.
    """
    name, eq, rng = text.partition("=")
    name = name.strip()
    parts = rng.split(":")
    if not eq or not name or len(parts) != 3:
        raise EnsembleError("--param", f"must be NAME=LO:HI:N (e.g. K1=0.05:0.2:4), got {text!r}")
    if name not in _all_names():
        raise EnsembleError(
            "--param", f"unknown parameter {name!r} in {text!r}; known: {', '.join(sorted(_all_names()))}"
        )
    if law is not None and name not in sweepable(law):
        raise EnsembleError(
            "--param", f"law {law!r} has no parameter {name!r} (its parameters: {', '.join(sweepable(law))})"
        )
    try:
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise EnsembleError("--param", f"LO and HI must be numbers and N an integer in {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise EnsembleError("--param", f"LO and HI must be finite in {text!r}")
    if n < 1:
        raise EnsembleError("--param", f"N must be >= 1 (an empty range) in {text!r}")
    if lo > hi:
        raise EnsembleError("--param", f"LO > HI (a reversed range) in {text!r}")
    if lo == hi and n > 1:
        raise EnsembleError("--param", f"LO = HI with N = {n} > 1 (an empty range) in {text!r}")
    if name == "n":
        if lo != int(lo) or hi != int(hi) or lo < 1:
            raise EnsembleError("--param", f"the switch order n takes integers >= 1, got {text!r}")
        n = int(hi) - int(lo) + 1
    return ParamRange(name, lo, hi, n)


@dataclass(frozen=True)
class SweepSettings:
    """Settings of a sweep: the ranges and the start family (a grid × headings over the extent).

    ``starts``: (nx, ny, K) of the start family (``--starts``); starts within 1.05·max χ_b of an
    obstacle are left out, the scenario's own start is added first. ``simd`` (``--simd``) and
    ``single`` (``--single``): as :class:`~wheelbot_cas.sim.ensembles.basin.BasinSettings`.
    """

    params: tuple[ParamRange, ...]
    starts: tuple[int, int, int] = (5, 5, 2)
    extent: tuple[float, float, float, float] | None = None
    dt: float | None = None
    stall_radius: float = 0.01
    stall_time: float | None = None
    chunk_size: int = 1024
    simd: bool = False
    single: bool = False


def _point_scenario(base: Scenario, values: dict[str, float]) -> Scenario:
    gains = {k: v for k, v in values.items() if k in base.gains}
    robot = {k: v for k, v in values.items() if k in _ROBOT_KEYS}
    field = {k: (int(v) if k == "n" else v) for k, v in values.items() if k not in gains and k not in robot}
    obst = {k: v for k, v in field.items() if k in ("beta", "delta")}
    kw = {"allow_constraint_violation": True}
    if gains:
        kw["gains"] = {**base.gains, **gains}
    if robot:
        kw["robot"] = dataclasses.replace(base.robot, **robot)
    if field:
        kw["field"] = dataclasses.replace(base.field, **field)
    if obst:
        kw["obstacles"] = tuple(dataclasses.replace(o, **obst) for o in base.obstacles)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)
        return dataclasses.replace(base, **kw)


def sweep_points(base: Scenario, params: tuple[ParamRange, ...]) -> tuple[list[dict], list[Scenario]]:
    """The parameter points (first parameter slowest) and their validated scenarios."""
    points, scenarios = [], []
    for combo in itertools.product(*(p.values for p in params)):
        values = {p.name: float(v) for p, v in zip(params, combo, strict=True)}
        try:
            s = _point_scenario(base, values)
        except ScenarioError as err:
            point = ", ".join(f"{k} = {v:g}" for k, v in values.items())
            msg = f"the point {point} is not a valid scenario: [{err.key}] {err.condition}"
            raise EnsembleError("--param", msg) from None
        points.append(values)
        scenarios.append(s)
    return points, scenarios


def sweep_starts(base: Scenario, settings: SweepSettings, chi_b_max: float) -> np.ndarray:
    """The start family: the scenario's start, then a grid × headings without starts near obstacles."""
    nx, ny, k = settings.starts
    grid, _ = check_basin(base, _Grid(nx=nx, ny=ny, headings=k, extent=settings.extent))
    xmin, xmax, ymin, ymax = grid.extent
    P, Y, X = np.meshgrid(headings(k), np.linspace(ymin, ymax, ny), np.linspace(xmin, xmax, nx), indexing="ij")
    S = np.column_stack([X.ravel(), Y.ravel(), P.ravel()])
    keep = np.ones(S.shape[0], bool)
    if not math.isnan(chi_b_max):
        for o in base.obstacles:
            keep &= (S[:, 0] - o.x) ** 2 + (S[:, 1] - o.y) ** 2 > (1.05 * chi_b_max) ** 2
    return np.vstack([np.asarray(base.start, float)[None], S[keep]])


@dataclass
class SweepResult:
    """A sweep: the points, per-point metrics (arrays shaped like the grid), the per-run arrays."""

    scenario: Scenario
    settings: SweepSettings
    points: list
    shape: tuple
    metrics: dict
    outcome_fractions: dict
    constraints: dict
    starts: np.ndarray
    runs: dict
    stall: tuple
    timings: dict

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.settings.params]

    def axes(self) -> list[np.ndarray]:
        return [p.values for p in self.settings.params]


def check_sweep(base: Scenario, settings: SweepSettings) -> Scenario:
    """Validate ``settings`` for ``base`` (before any work); the scenario at the sweep's step.

    Raises
    ------
    EnsembleError
        Naming the option (``--param``, ``--starts``, ``--chunk``, ``--extent``, ``--dt``).
    """
    spec = LAW_SPECS[base.law]
    if spec.receding_horizon or not spec.c_batch:
        raise EnsembleError("SCENARIO", f"law {base.law!r} does not run in the batch engine (a Function law does)")
    if not settings.params:
        raise EnsembleError("--param", "give at least one NAME=LO:HI:N")
    seen = set()
    for p in settings.params:
        if p.name not in sweepable(base.law):
            raise EnsembleError(
                "--param",
                f"law {base.law!r} has no parameter {p.name!r} (its parameters: {', '.join(sweepable(base.law))})",
            )
        if p.name in seen:
            raise EnsembleError("--param", f"{p.name!r} is given twice")
        seen.add(p.name)
    if len(settings.starts) != 3:
        raise EnsembleError("--starts", f"must be NX NY K, got {settings.starts!r}")
    for v in settings.starts:
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
            raise EnsembleError("--starts", f"must be integers >= 1, got {settings.starts!r}")
    if isinstance(settings.chunk_size, bool) or not isinstance(settings.chunk_size, int) or settings.chunk_size < 1:
        raise EnsembleError("--chunk", f"must be an integer >= 1, got {settings.chunk_size!r}")
    n_points = math.prod(p.n for p in settings.params)
    nx, ny, k = settings.starts
    n_p = build_problem(base).param_vector().size
    check_memory("--param", n_points * (nx * ny * k + 1), per_run_extra=8 * n_p)
    check_simd([base], settings.simd or settings.single)
    _, s = check_basin(base, _Grid(nx=1, ny=1, headings=1, extent=settings.extent, dt=settings.dt,
                                   stall_radius=settings.stall_radius, stall_time=settings.stall_time))  # fmt: skip
    return s


def _constraint_margins(scenarios: list[Scenario]) -> dict[str, np.ndarray]:
    out = {}
    for c in LAW_SPECS[scenarios[0].law].gain_constraints():
        f = c.margin
        vals = []
        for s in scenarios:
            v = {**s.gains, "u_max": s.robot.u_max, "omega_max": s.robot.omega_max}
            vals.append(float(f.call({n: v[n] for n in f.name_in()})["margin"]))
        out[f"{c.equation} {c.text}"] = np.array(vals)
    return out


def run_sweep(base: Scenario, settings: SweepSettings, *, store: Path | None = None, client=None,
              threads: int | None = None, progress: bool = False, on_chunk=None) -> SweepResult:  # fmt: skip
    """Run the sweep (see the module docstring); ``store``/``client`` as :func:`run_basin`.

    Raises
    ------
    EnsembleError
        Bad settings (option named), before any work.
    """
    s0 = check_sweep(base, settings)
    points, scenarios = sweep_points(s0, settings.params)
    chi_b = [s.field.chi_b for s in scenarios if not math.isnan(s.field.chi_b)]
    starts = sweep_starts(s0, settings, max(chi_b) if chi_b else math.nan)
    n_s = starts.shape[0]
    c = min((s.gains["K1"] * s.robot.u_max for s in scenarios if "K1" in s.gains), default=None)
    stall = stall_settings(s0, settings.stall_radius, settings.stall_time, c=c)
    t0 = time.perf_counter()
    blocks, order = [], []
    by_n: dict[int, list[int]] = {}
    for i, s in enumerate(scenarios):
        by_n.setdefault(int(s.field.n), []).append(i)
    for _n, idx in sorted(by_n.items()):
        rows = np.vstack([np.repeat(build_problem(scenarios[i]).param_vector()[None], n_s, axis=0) for i in idx])
        radius = None
        if s0.obstacles:
            radius = np.repeat(np.array([scenarios[i].field.chi_b for i in idx]), n_s)
        blocks.append(Block(scenarios[idx[0]], np.tile(starts, (len(idx), 1)), rows, radius))
        order += idx
    info = {"params": [p.text for p in settings.params], "starts": list(settings.starts), "dt": s0.sim.dt,
            "scenario": s0.name}  # fmt: skip
    run = run_ensemble(blocks, stall=stall, chunk_size=settings.chunk_size, store=store, kind="sweep",
                       settings=info, client=client, threads=threads, progress=progress, on_chunk=on_chunk,
                       simd=settings.simd or settings.single,
                       precision="single" if settings.single else "double")  # fmt: skip
    # per-run arrays back in point order: (points, starts)
    inv = np.argsort(np.array(order))
    runs = {k: v.reshape(len(order), n_s)[inv] for k, v in run.results.items()}
    shape = tuple(p.n for p in settings.params)
    metrics = _point_metrics(runs, scenarios, shape)
    fractions = {name: (np.count_nonzero(runs["status"] == code, axis=1) / n_s).reshape(shape)
                 for code, name in OUTCOMES.items()}  # fmt: skip
    constraints = {k: v.reshape(shape) for k, v in _constraint_margins(scenarios).items()}
    timings = {"simulate_s": time.perf_counter() - t0, "chunks": run.chunks, "chunks_reused": run.chunks_reused,
               "backend": run.backend, **driver_info(run),
               "steps_total": int(np.sum(runs["steps"], dtype=np.int64))}  # fmt: skip
    return SweepResult(s0, settings, points, shape, metrics, fractions, constraints, starts, runs, stall, timings)


def _point_metrics(runs: dict, scenarios: list[Scenario], shape: tuple) -> dict[str, np.ndarray]:
    P = len(scenarios)
    out = {k: np.full(P, np.nan) for k in POINT_METRICS}
    u_max = np.array([s.robot.u_max for s in scenarios])[:, None]
    w_max = np.array([s.robot.omega_max for s in scenarios])[:, None]
    ru, rw = runs["max_abs_u"] / u_max, runs["max_abs_omega"] / w_max
    sat = (runs["max_abs_u"] > u_max) | (runs["max_abs_omega"] > w_max)
    for i in range(P):
        reached = runs["status"][i] == 1
        tr = runs["t_reach"][i][reached]
        out["success_rate"][i] = np.count_nonzero(reached) / reached.size
        if tr.size:
            out["t_reach_median"][i] = np.median(tr)
            out["t_reach_worst"][i] = tr.max()
        cl = runs["min_clearance"][i]
        cl = cl[np.isfinite(cl)]
        if cl.size:
            out["min_clearance"][i] = cl.min()
        out["sat_u_peak"][i] = ru[i].max()
        out["sat_omega_peak"][i] = rw[i].max()
        out["sat_runs_fraction"][i] = np.count_nonzero(sat[i]) / sat.shape[1]
    return {k: v.reshape(shape) for k, v in out.items()}


def pareto_front(t_reach, clearance, saturation) -> np.ndarray:
    """Indices of the non-dominated points of (t_reach ↓, clearance ↑, saturation ↓), NaN points excluded.

    Comparisons only (the same set on every CPU), in index order.
    """
    obj = np.column_stack([np.ravel(t_reach), -np.ravel(clearance), np.ravel(saturation)])
    if not np.isfinite(obj[:, 1]).any():  # no obstacles: two objectives
        obj[:, 1] = 0.0
    ok = np.all(np.isfinite(obj), axis=1)
    idx = np.flatnonzero(ok)
    front = []
    for i in idx:
        dominated = np.all(obj[idx] <= obj[i], axis=1) & np.any(obj[idx] < obj[i], axis=1)
        if not dominated.any():
            front.append(int(i))
    return np.array(front, dtype=int)
