"""Basin maps: a scenario's law from every start of a grid × K headings, in the batch engine.

Each start ends in one outcome (the batch engine's status, :data:`OUTCOMES`): ``reached``
(distance to the target ≤ ``sim.tol``), ``stalled`` (stayed within ``stall_radius`` of one
point for ``stall_time`` seconds away from the target: the engine's stall exit stops the
run there), ``collision`` (χ ≤ χ_b for some obstacle: the engine's collision exit),
``timeout`` (none of these by ``sim.t_final``) or ``non-finite`` (a NaN/inf state). Starts
within χ_b of an obstacle are collisions at t = 0. Per start: the outcome, t_reach and the
min clearance (distance to the nearest obstacle centre over the run).

The work is cut into chunks and may run on Dask (:mod:`wheelbot_cas.sim.ensembles.runner`);
the critical points of the field come from :mod:`wheelbot_cas.sim.ensembles.critical`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wheelbot_cas.base import stable
from wheelbot_cas.config.scenario import MAX_STEPS, Scenario, ScenarioError, Sim
from wheelbot_cas.graph.registry import LAW_SPECS
from wheelbot_cas.sim.ensembles import critical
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
    "OUTCOMES",
    "SEVERITY",
    "BasinSettings",
    "BasinResult",
    "basin_starts",
    "check_basin",
    "default_extent",
    "headings",
    "run_basin",
    "stall_settings",
    "outcome_agreement",
]

#: outcome code (the batch engine's status) -> name
OUTCOMES = {1: "reached", 4: "stalled", 2: "collision", 0: "timeout", 3: "non-finite"}
#: outcome codes from best to worst (for "the worst over headings")
SEVERITY = (1, 0, 4, 2, 3)

#: stall exit defaults: radius [m]; time = STALL_TIME_CONSTANTS / (K₁ u_max), at most STALL_TIME_CAP [s]
STALL_RADIUS = 0.01
STALL_TIME_CONSTANTS = 4.0
STALL_TIME_CAP = 100.0


@dataclass(frozen=True)
class BasinSettings:
    """Settings of a basin map.

    Attributes
    ----------
    nx, ny : int
        Grid points in x and y (``--grid NX NY``), including the extent's edges.
    headings : int
        K initial headings ψ_k = 2πk/K (wrapped to (−π, π]; ``--headings K``).
    extent : (xmin, xmax, ymin, ymax) or None
        The grid's rectangle (``--extent``); None: :func:`default_extent`.
    dt : float or None
        RK4 step (``--dt``); None: the scenario's ``sim.dt``.
    stall_radius, stall_time : float
        The stall exit; ``stall_time`` None: 4/(K₁ u_max), at most 100 s.
    chunk_size : int
        Closed loops per chunk (``--chunk``).
    critical_seeds : int
        Newton seeds per axis for the critical points.
    simd : bool
        Opt-in (``--simd``): the runs on the SIMD lanes (:func:`~wheelbot_cas.sim.ensembles.runner.run_ensemble`);
        not byte-reproducible across CPUs, refused for a scenario with a ``[plant]``.
    single : bool
        Opt-in (``--single``, implies ``simd``): the SIMD lanes in float, twice as many per vector;
        metrics float-accurate, outcomes those of double on almost every start.
    """

    nx: int = 64
    ny: int = 64
    headings: int = 4
    extent: tuple[float, float, float, float] | None = None
    dt: float | None = None
    stall_radius: float = STALL_RADIUS
    stall_time: float | None = None
    chunk_size: int = 4096
    critical_seeds: int = 24
    simd: bool = False
    single: bool = False

    @property
    def runs(self) -> int:
        return self.nx * self.ny * self.headings


def _integer(option: str, value, lo: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < lo:
        raise EnsembleError(option, f"must be an integer >= {lo}, got {value!r}")
    return int(value)


def default_extent(scenario: Scenario) -> tuple[float, float, float, float]:
    """A rectangle around the start, the target and each obstacle's χ_a disc, padded."""
    fld = scenario.field
    r = fld.chi_a if not math.isnan(fld.chi_a) else 0.0
    xs = (
        [scenario.start[0], scenario.target[0]]
        + [o.x - r for o in scenario.obstacles]
        + [o.x + r for o in scenario.obstacles]
    )
    ys = (
        [scenario.start[1], scenario.target[1]]
        + [o.y - r for o in scenario.obstacles]
        + [o.y + r for o in scenario.obstacles]
    )
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1.0)
    pad = max(r, 0.1 * span)
    return (min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad)


def check_basin(scenario: Scenario, settings: BasinSettings) -> tuple[BasinSettings, Scenario]:
    """Validate ``settings`` for ``scenario`` (before any work); the settings with the extent filled in
    and the scenario at the basin's step.

    Raises
    ------
    EnsembleError
        Naming the option: ``--grid``, ``--headings``, ``--extent``, ``--dt``, ``--chunk``,
        ``--stall``, or ``SCENARIO`` for a law the batch engine cannot run.
    """
    spec = LAW_SPECS[scenario.law]
    if spec.receding_horizon or not spec.c_batch:
        raise EnsembleError("SCENARIO", f"law {scenario.law!r} does not run in the batch engine (a Function law does)")
    nx = _integer("--grid", settings.nx)
    ny = _integer("--grid", settings.ny)
    k = _integer("--headings", settings.headings)
    _integer("--chunk", settings.chunk_size)
    _integer("--critical-seeds", settings.critical_seeds)
    check_memory("--grid", nx * ny * k)
    check_simd([scenario], settings.simd or settings.single)
    extent = settings.extent if settings.extent is not None else default_extent(scenario)
    if len(extent) != 4 or not all(isinstance(v, int | float) and math.isfinite(v) for v in extent):
        raise EnsembleError("--extent", f"must be four finite numbers XMIN XMAX YMIN YMAX, got {extent!r}")
    xmin, xmax, ymin, ymax = (float(v) for v in extent)
    if not (xmin < xmax and ymin < ymax):
        raise EnsembleError("--extent", f"needs XMIN < XMAX and YMIN < YMAX (an empty or reversed range), got {extent}")
    if not (settings.stall_radius >= 0 and math.isfinite(settings.stall_radius)):
        raise EnsembleError("--stall", f"radius must be >= 0, got {settings.stall_radius!r}")
    if settings.stall_time is not None and not (settings.stall_time > 0 and math.isfinite(settings.stall_time)):
        raise EnsembleError("--stall", f"time must be > 0, got {settings.stall_time!r}")
    s = scenario
    if settings.dt is not None:
        dt = settings.dt
        if not (isinstance(dt, int | float) and math.isfinite(dt) and 0 < dt < s.sim.t_final):
            raise EnsembleError("--dt", f"must be in (0, sim.t_final = {s.sim.t_final:g}), got {dt!r}")
        ratio = s.sim.t_final / dt
        if not math.isfinite(ratio) or round(ratio) > MAX_STEPS:  # inf: a subnormal dt (round would overflow)
            raise EnsembleError("--dt", f"gives more than {MAX_STEPS:.0e} steps")
        try:
            s = dataclasses.replace(s, sim=Sim(s.sim.t_final, float(dt), s.sim.tol))
        except ScenarioError as err:
            raise EnsembleError("--dt", err.condition) from None
    return dataclasses.replace(settings, extent=(xmin, xmax, ymin, ymax)), s


def headings(k: int) -> np.ndarray:
    """ψ_j = 2πj/K, j = 0 … K−1, wrapped to (−π, π] (IEEE arithmetic only)."""
    psi = np.arange(k) * (2.0 * math.pi / k)
    return np.where(psi > math.pi, psi - 2.0 * math.pi, psi)


def grid_axes(settings: BasinSettings) -> tuple[np.ndarray, np.ndarray]:
    xmin, xmax, ymin, ymax = settings.extent
    return np.linspace(xmin, xmax, settings.nx), np.linspace(ymin, ymax, settings.ny)


def basin_starts(settings: BasinSettings) -> np.ndarray:
    """Starts (K·ny·nx, 3) in heading-major, then row-major order (reshape to (K, ny, nx))."""
    x, y = grid_axes(settings)
    psi = headings(settings.headings)
    P, Y, X = np.meshgrid(psi, y, x, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel(), P.ravel()])


def stall_settings(scenario: Scenario, radius: float = STALL_RADIUS, time_: float | None = None, c=None):
    """The stall exit (radius, time, distance) for the batch engine.

    ``time`` default: 4 time constants 1/(K₁ u_max) of the final approach (``c`` = K₁ u_max, the
    smallest over an ensemble), at most 100 s; ``distance`` ≥ radius/(1 − e^{−c·time}) so that a
    robot still converging (it moves at least d(1 − e^{−c t}) in t) is never called stalled.
    """
    if c is None:
        g = scenario.gains
        c = g["K1"] * scenario.robot.u_max if "K1" in g else 1.0 / STALL_TIME_CAP
    t = time_ if time_ is not None else min(STALL_TIME_CONSTANTS / c, STALL_TIME_CAP)
    t = min(t, scenario.sim.t_final)
    d = 1.05 * radius / (1.0 - float(stable.exp(-c * t)))
    return (float(radius), float(t), float(d))


@dataclass
class BasinResult:
    """A basin map: per-start arrays of shape (K, ny, nx) and the summary.

    Attributes
    ----------
    scenario : Scenario
        At the basin's step.
    settings : BasinSettings
    x, y, psi : ndarray
        Grid axes and headings.
    status : ndarray (K, ny, nx) of int8
        Outcome codes (:data:`OUTCOMES`).
    t_reach, min_clearance, steps : ndarray (K, ny, nx)
    critical : list of CriticalPoint
        Critical points of the field inside the extent (empty for a law without a potential).
    stall : (radius, time, distance)
    timings : dict
    run : EnsembleRun
    """

    scenario: Scenario
    settings: BasinSettings
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    status: np.ndarray
    t_reach: np.ndarray
    min_clearance: np.ndarray
    steps: np.ndarray
    critical: list
    stall: tuple
    timings: dict
    run: object

    def fractions(self) -> dict[str, float]:
        """Fraction of the starts per outcome (all outcomes, in :data:`OUTCOMES` order)."""
        n = self.status.size
        return {name: int(np.count_nonzero(self.status == code)) / n for code, name in OUTCOMES.items()}

    def worst(self) -> np.ndarray:
        """Outcome code per grid point, the worst over the headings (:data:`SEVERITY`)."""
        rank = np.argsort(np.array(SEVERITY))  # code -> rank
        r = np.max(rank[self.status], axis=0)
        return np.array(SEVERITY)[r]


def run_basin(
    scenario: Scenario,
    settings: BasinSettings = BasinSettings(),
    *,
    store: Path | None = None,
    client=None,
    threads: int | None = None,
    progress: bool = False,
    on_chunk=None,
) -> BasinResult:
    """The basin map of ``scenario``'s law (see the module docstring).

    ``store``: folder of the chunk store (a rerun skips stored chunks); ``client``: a Dask client.

    Raises
    ------
    EnsembleError
        Bad settings (:func:`check_basin`), before any work.
    """
    settings, s = check_basin(scenario, settings)
    t0 = time.perf_counter()
    starts = basin_starts(settings)
    stall = stall_settings(s, settings.stall_radius, settings.stall_time)
    block = Block(s, starts)
    info = {"nx": settings.nx, "ny": settings.ny, "headings": settings.headings, "extent": list(settings.extent),
            "dt": s.sim.dt, "scenario": s.name}  # fmt: skip
    run = run_ensemble(
        [block], stall=stall, chunk_size=settings.chunk_size, store=store, kind="basin", settings=info,
        client=client, threads=threads, progress=progress, on_chunk=on_chunk, simd=settings.simd or settings.single,
        precision="single" if settings.single else "double",
    )  # fmt: skip
    t_sim = time.perf_counter() - t0
    shape = (settings.headings, settings.ny, settings.nx)
    r = run.results
    t1 = time.perf_counter()
    problem = build_problem(s)
    crit = []
    if "grad_V" in problem.law.name_out():
        crit = critical.critical_points(problem, settings.extent, seeds=settings.critical_seeds)
    x, y = grid_axes(settings)
    timings = {
        "simulate_s": t_sim,
        "critical_points_s": time.perf_counter() - t1,
        "chunks": run.chunks,
        "chunks_reused": run.chunks_reused,
        "backend": run.backend,
        **driver_info(run),
        "steps_total": int(np.sum(r["steps"], dtype=np.int64)),
    }
    return BasinResult(
        s, settings, x, y, headings(settings.headings), r["status"].reshape(shape).astype(np.int8),
        r["t_reach"].reshape(shape), r["min_clearance"].reshape(shape), r["steps"].reshape(shape), crit, stall,
        timings, run,
    )  # fmt: skip


def outcome_agreement(scenario: Scenario, settings: BasinSettings, dt: float, dt_ref: float = 0.01, sub: int = 32):
    """Fraction of a sub × sub subgrid (× the headings) whose outcome at ``dt`` equals the one at ``dt_ref``.

    The subgrid takes every (nx // sub)-th point of the basin's grid (the convergence test of a
    coarser step). Returns (fraction, n_starts, status_dt, status_ref).
    """
    settings, _ = check_basin(scenario, settings)
    x, y = grid_axes(settings)
    ix = np.linspace(0, settings.nx - 1, min(sub, settings.nx)).round().astype(int)
    iy = np.linspace(0, settings.ny - 1, min(sub, settings.ny)).round().astype(int)
    sub_settings = dataclasses.replace(
        settings, nx=ix.size, ny=iy.size, extent=(x[ix[0]], x[ix[-1]], y[iy[0]], y[iy[-1]])
    )
    a = run_basin(scenario, dataclasses.replace(sub_settings, dt=dt))
    b = run_basin(scenario, dataclasses.replace(sub_settings, dt=dt_ref))
    same = a.status == b.status
    return float(np.count_nonzero(same)) / same.size, same.size, a.status, b.status
