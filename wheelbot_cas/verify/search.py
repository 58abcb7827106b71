"""Falsify Theorems 1 and 2 by search: many sampled closed-loop runs in the batch C engine.

A stability claim that *holds* must survive a serious search for a counterexample. The
hand-picked runs of the claims (Fig. 6 gains, Table 1, obstacles at (4, 4)) are a small
corner of what the theorems state; here each theorem's assumptions define a FAMILY of
closed loops, a seeded sample of it is simulated in C
(:func:`wheelbot_cas.sim.batch.simulate_batch`, per-run parameters, early exit on reach,
collision, stall, non-finite state), a derivative-free local search starts from the worst
runs, and every failure is re-simulated on the ``vm`` backend before it counts.

* :func:`search_theorem1` — law (9) under (11): gains (K₁, K_p, K_i, u_max, ω_max) inside
  (11), starts (distance, bearing), headings and the integrator state z(0).
* :func:`search_theorem2` — law (22) under (25): switch order n ∈ {1, 2, 3}, one to three
  obstacles at 1 m … 200 m from the target with lateral offsets from the start–target
  line, β, δ, χ_a, χ_b, K₁, K_s, u_max, starts and headings. A run fails by collision
  (χ < χ_b for some obstacle), by a stall (stays within a small disc for a set time away
  from the target) or by a non-finite state.

Each run is a point U of a unit cube (one coordinate per sampled quantity); the maps
U → scenario are :func:`theorem1_runs` / :func:`theorem2_runs`, so a run is reproducible
from (family, U) alone, and the local search moves U. Samples are drawn with numpy's
``Generator`` (IEEE arithmetic only) and mapped with the correctly rounded functions of
:mod:`wheelbot_cas.base.stable`, choices among runs use :func:`stable.stable_order`: the
same seed gives the same counterexample files on any x86-64 CPU.

Runs that end at the horizon still moving are *open*: neither a pass nor a failure; the
result states their fraction.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wheelbot_cas.base import stable
from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import Field, Obstacle, Robot, Scenario, Sim
from wheelbot_cas.graph import registry
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.problem import Problem, build_problem
from wheelbot_cas.verify import checkers

__all__ = [
    "DEFAULT_BUDGET",
    "DEEP_BUDGET",
    "FAMILIES",
    "Family",
    "integrate_from",
    "Run",
    "scale_out",
    "simulate_runs",
    "SearchOutcome",
    "search_theorem1",
    "search_family",
    "search_theorem2",
    "theorem1_runs",
    "theorem2_runs",
    "scenario_toml",
]

#: closed-loop runs per theorem in the default audit
DEFAULT_BUDGET = 10_000
#: runs per theorem with ``deep=True``
DEEP_BUDGET = 1_000_000
#: smallest and largest budgets accepted (a sample, then the local search)
MIN_BUDGET, MAX_BUDGET = 200, 20_000_000
#: sampled runs repeated at dt/2 to check the step
DT_CHECK_RUNS = 256
#: far away: an obstacle slot a run does not use (beyond χ_a + dt·u_max, it adds exactly zero)
_FAR = 1.0e7


# ---------------------------------------------------------------------------
# families: unit cube → parameters
@dataclass(frozen=True)
class Family:
    """A family of closed loops: the ranges its unit-cube coordinates map to (for the evidence)."""

    name: str
    law: str
    coordinates: tuple[str, ...]
    ranges: dict
    dt: float
    tol: float
    t_cap: float
    #: the plant the runs drive (default: the paper's ideal plant)
    plant: PlantSettings = PlantSettings()
    #: unit-cube coordinates held at a value, as (name, value) pairs (the sample and the local search
    #: move them; the map sets them back): e.g. the robot's limits of a saturating plant, compiled into its C
    pinned: tuple = ()
    #: (u_max, ω_max) of every run when the limits are pinned (the saturating plant clips to them)
    limits: tuple | None = None

    @property
    def dim(self) -> int:
        return len(self.coordinates)

    def pin(self, U: np.ndarray) -> np.ndarray:
        """``U`` with the pinned coordinates set (a copy when there are any)."""
        U = np.asarray(U, float)
        if not self.pinned:
            return U
        U = U.copy()
        for name, value in self.pinned:
            U[:, self.coordinates.index(name)] = value
        return U


@dataclass(frozen=True)
class Run:
    """The runs of one family at the points ``U`` (arrays of length M, one per run)."""

    family: Family
    U: np.ndarray
    values: dict  # name -> ndarray (M,) or (M, k)
    starts: np.ndarray  # (M, 3 + n_z)
    horizon: np.ndarray  # (M,) seconds

    def __post_init__(self):
        _check_hypothesis(self)


def _check_hypothesis(run: Run) -> None:
    """Every run satisfies its law's gain constraints ((11) or (25), the graph's margin Functions): a family whose
    map leaves them would search outside the theorem's hypothesis, and a "counterexample" there refutes nothing.

    Raises
    ------
    RuntimeError
        naming the family, the constraint, how many runs violate it and the first one's unit-cube point.
    """
    M = run.U.shape[0]
    if M == 0:
        return
    for c in registry.gain_constraints(run.family.law):
        f = c.margin
        args = [np.broadcast_to(np.asarray(run.values[name], float), (M,)).reshape(1, M) for name in f.name_in()]
        margin = np.asarray(f.map(M)(*args)).ravel()
        bad = ~(margin > 0) if c.strict else ~(margin >= 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise RuntimeError(
                f"family {run.family.name}: {int(bad.sum())} of {M} runs violate {c.equation} {c.text} "
                f"(the first at U = {run.U[i].tolist()}, margin {margin[i]!r}): the family's map must stay inside "
                "the theorem's hypothesis"
            )


def _log_uniform(u, lo, hi):
    """lo·(hi/lo)^u (correctly rounded exp/log: the same doubles on every CPU)."""
    lo, hi = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
    return lo * stable.exp(u * stable.log(hi / lo))


def _uniform(u, lo, hi):
    return lo + u * (hi - lo)


THM1 = Family(
    name="theorem1-law9-under-eq11",
    law="positioning",
    coordinates=("Kp", "f", "u_max", "omega_max", "Ki", "d0", "bearing", "psi0", "z0_kind", "z0"),
    ranges={
        "Kp": "log-uniform [0.05, 2]",
        "u_max": "log-uniform [0.02, 1] m/s",
        "K1": "K1 = f·Kp/u_max with f log-uniform [max(0.02, 0.02/Kp), 0.98] (0 < u_max·K1 < Kp; K1·u_max ≥ 0.02/s)",
        "omega_max": "Kp·(1.02 … 4), uniform",
        "Ki": "log-uniform [min(1e-6, k/2), k], k = 0.98·((omega_max − Kp)/π)² (Kp + √Ki·π < omega_max)",
        "d0": "log-uniform [0.02, 20] m from the target (the origin), bearing uniform [−π, π)",
        "psi0": "uniform [−π, π)",
        "z0": "0 for a quarter of the runs, else Ki·z0 uniform in ±0.9·(Kp − K1·u_max)",
    },
    dt=0.2,
    tol=0.01,
    t_cap=1200.0,
)


def theorem1_runs(U: np.ndarray, family: Family = THM1) -> Run:
    """Law (9) runs at the unit-cube points ``U`` (M × 10): gains inside (11), start, heading, z(0)."""
    U = family.pin(U)
    Kp = _log_uniform(U[:, 0], 0.05, 2.0)
    f = _log_uniform(U[:, 1], np.maximum(0.02, 0.02 / Kp), 0.98)
    u_max = _log_uniform(U[:, 2], 0.02, 1.0)
    K1 = f * Kp / u_max
    omega_max = Kp * _uniform(U[:, 3], 1.02, 4.0)
    # below 2e-6 the upper end sets the range: a fixed low end 1e-6 above it would invert it and leave (11)
    Ki_hi = 0.98 * ((omega_max - Kp) / math.pi) ** 2
    Ki = _log_uniform(U[:, 4], np.minimum(1e-6, 0.5 * Ki_hi), Ki_hi)
    d0 = _log_uniform(U[:, 5], 0.02, 20.0)
    bearing = _uniform(U[:, 6], -math.pi, math.pi)
    psi0 = _uniform(U[:, 7], -math.pi, math.pi)
    c = K1 * u_max
    z0 = np.where(U[:, 8] < 0.25, 0.0, _uniform(U[:, 9], -0.9, 0.9) * (Kp - c) / Ki)
    x0, y0 = d0 * stable.cos(bearing), d0 * stable.sin(bearing)
    starts = np.column_stack([x0, y0, psi0, z0])
    # travel at u_max, the exponential approach at rate K1·u_max, heading transients (Kp, Ki/Kp)
    horizon = 1.5 * d0 / u_max + 1.5 * stable.log(1.0 + d0 / family.tol) / c + 20.0 / Kp + 60.0
    values = {"K1": K1, "Kp": Kp, "Ki": Ki, "u_max": u_max, "omega_max": omega_max}
    return Run(family, U, values, starts, np.minimum(horizon, family.t_cap))


THM2 = Family(
    name="theorem2-law22-under-eq25",
    law="avoidance",
    coordinates=(
        "n",
        "m",
        "chi_b",
        "chi_a",
        "u_max",
        "c",
        "Ks",
        "D1",
        "bearing",
        "start_gap",
        "collinear",
        "psi0",
        "beta1",
        "beta2",
        "beta3",
        "delta1",
        "delta2",
        "delta3",
        "v2",
        "v3",
        "lat1",
        "lat2",
        "lat3",
    ),  # fmt: skip
    ranges={
        "n": "{1, 2, 3} (switch order of (19)), uniform",
        "obstacles": "1, 2 or 3, uniform",
        "chi_b": "log-uniform [0.2, 2] m",
        "chi_a": "chi_b·(1 + r), r log-uniform [0.05, 3]",
        "u_max": "log-uniform [0.1, 1] m/s",
        "K1": "K1 = c/u_max, c log-uniform [0.02, 0.5]/s (K1·u_max ≤ omega_max = max(1, c))",
        "Ks": "log-uniform [0.1, 5]",
        "beta": "per obstacle, log-uniform [1, 1000]",
        "delta": "per obstacle, log-uniform [0.1, 10]",
        "D": "first obstacle log-uniform [max(1, 1.05·chi_a), 200] m from the target (the origin); "
        "the others at D1·(0.5 … 1.5), at least 1.05·chi_a",
        "lateral": "offset from the start–target line: 0 for 10 % of the runs (collinear, heading at the "
        "target), ±(0 … 0.05·chi_b) for 40 %, ±(0 … 1.5·chi_a) otherwise",
        "start": "on the line, beyond the farthest obstacle by chi_b·1.1 … 3·chi_a; bearing uniform; "
        "heading uniform (collinear runs: at the target)",
    },
    dt=0.2,
    tol=0.05,
    t_cap=1500.0,
)


def theorem2_runs(U: np.ndarray, family: Family = THM2) -> Run:
    """Law (22) runs at the unit-cube points ``U`` (M × 23); see :data:`THM2` for the ranges."""
    U = family.pin(U)
    M = U.shape[0]
    n = np.minimum((U[:, 0] * 3).astype(int), 2) + 1
    m = np.minimum((U[:, 1] * 3).astype(int), 2) + 1
    chi_b = _log_uniform(U[:, 2], 0.2, 2.0)
    chi_a = chi_b * (1.0 + _log_uniform(U[:, 3], 0.05, 3.0))
    u_max = _log_uniform(U[:, 4], 0.1, 1.0)
    c = _log_uniform(U[:, 5], 0.02, 0.5)
    K1 = c / u_max
    Ks = _log_uniform(U[:, 6], 0.1, 5.0)
    d_min = np.maximum(1.0, 1.05 * chi_a)
    D = np.empty((M, 3))
    D[:, 0] = _log_uniform(U[:, 7], d_min, 200.0)
    for j, k in ((1, 18), (2, 19)):
        D[:, j] = np.maximum(D[:, 0] * _uniform(U[:, k], 0.5, 1.5), d_min)
    bearing = _uniform(U[:, 8], -math.pi, math.pi)
    kind = U[:, 10]
    lat = np.empty((M, 3))
    for j, k in enumerate((20, 21, 22)):
        s = 2.0 * U[:, k] - 1.0  # [-1, 1]
        lat[:, j] = np.where(kind < 0.1, 0.0, np.where(kind < 0.5, 0.05 * chi_b * s, 1.5 * chi_a * s))
    used = np.arange(3)[None, :] < m[:, None]
    beta = _log_uniform(U[:, 12:15], 1.0, 1000.0)
    delta = _log_uniform(U[:, 15:18], 0.1, 10.0)
    ex, ey = stable.cos(bearing), stable.sin(bearing)
    ox = np.where(used, ex[:, None] * D - ey[:, None] * lat, _FAR * (1 + np.arange(3)))
    oy = np.where(used, ey[:, None] * D + ex[:, None] * lat, _FAR)
    r0 = np.max(np.where(used, D, 0.0), axis=1) + _uniform(U[:, 9], 1.1 * chi_b, 3.0 * chi_a)
    # the start is at least the gap (≥ 1.1 χ_b) from every obstacle it uses: obstacle j lies D_j along the bearing
    # (plus a lateral offset), the start r0 ≥ D_j + gap along it, so their distance is ≥ r0 − D_j (session 18: a
    # line moving starts within 1.02 χ_b of an obstacle farther out never fired, and was removed)
    x0, y0 = ex * r0, ey * r0
    at_target = stable.wrap_angle(bearing + math.pi)
    psi0 = np.where(kind < 0.1, at_target, _uniform(U[:, 11], -math.pi, math.pi))
    starts = np.column_stack([x0, y0, psi0])
    horizon = 1.5 * r0 / u_max + 1.5 * stable.log(1.0 + r0 / family.tol) / c + 30.0 / Ks + 60.0
    values = {
        "n": n, "m": m, "chi_a": chi_a, "chi_b": chi_b, "K1": K1, "Ks": Ks, "u_max": u_max,
        "omega_max": np.maximum(1.0, c), "ox": ox, "oy": oy, "beta": beta, "delta": delta,
    }  # fmt: skip
    return Run(family, U, values, starts, np.minimum(horizon, family.t_cap))


# ---------------------------------------------------------------------------
# scenarios of single runs (the counterexamples) and the batch calls
def _num(x, digits=10):
    return float(f"{float(x):.{digits}g}")


def run_scenario(run: Run, i: int, name: str, t_final: float | None = None, dt: float | None = None) -> Scenario:
    """Run ``i`` as a :class:`Scenario` (numbers rounded to 10 digits; only the obstacles it uses)."""
    v, fam = run.values, run.family
    st = run.starts[i]
    t_final = float(t_final if t_final is not None else run.horizon[i])
    sim = Sim(_num(t_final), dt or fam.dt, fam.tol)
    robot = Robot(_num(v["u_max"][i]), _num(v["omega_max"][i]))
    if fam.law == "positioning":
        gains = {k: _num(v[k][i]) for k in ("K1", "Kp", "Ki")}
        # z(0) is not a scenario key: a start with z(0) ≠ 0 is written with its z as a comment
        start = (_num(st[0]), _num(st[1]), _num(st[2]))
        return Scenario(name, "positioning", robot, start, (0.0, 0.0), gains, sim, plant=fam.plant)
    m = int(v["m"][i])
    obstacles = tuple(
        Obstacle(_num(v["ox"][i, j]), _num(v["oy"][i, j]), _num(v["beta"][i, j]), _num(v["delta"][i, j]))
        for j in range(m)
    )
    fld = Field(
        beta=obstacles[0].beta, delta=obstacles[0].delta, n=int(v["n"][i]), chi_a=_num(v["chi_a"][i]),
        chi_b=_num(v["chi_b"][i]),
    )  # fmt: skip
    gains = {"K1": _num(v["K1"][i]), "Ks": _num(v["Ks"][i])}
    start = (_num(st[0]), _num(st[1]), _num(st[2]))
    return Scenario(
        name, "avoidance", robot, start, (0.0, 0.0), gains, sim, field=fld, obstacles=obstacles, plant=fam.plant
    )


def _base_scenario(family: Family, n: int) -> Scenario:
    s = _ideal_base_scenario(family, n)
    if family.limits is None:
        return s
    return dataclasses.replace(s, robot=Robot(*family.limits), plant=family.plant)


def _ideal_base_scenario(family: Family, n: int) -> Scenario:
    if family.law == "positioning":
        gains = {"K1": 1.0, "Kp": 1.0, "Ki": 1e-4}
        return Scenario("search", "positioning", Robot(0.5, 10.0), (1.0, 0.0, 0.0), (0.0, 0.0), gains,
                        Sim(10.0, family.dt, family.tol))  # fmt: skip
    obstacles = tuple(Obstacle(_FAR * (1 + j), _FAR) for j in range(3))
    fld = Field(beta=1.0, delta=1.0, n=n, chi_a=2.0, chi_b=1.0)
    return Scenario("search", "avoidance", Robot(0.5, 10.0), (1.0, 0.0, 0.0), (0.0, 0.0), {"K1": 0.1, "Ks": 1.0},
                    Sim(10.0, family.dt, family.tol), field=fld, obstacles=obstacles)  # fmt: skip


def _param_rows(run: Run, idx: np.ndarray) -> np.ndarray:
    v = run.values
    if run.family.law == "positioning":  # target(2), K1, Kp, Ki, u_max
        cols = [np.zeros(idx.size), np.zeros(idx.size), v["K1"][idx], v["Kp"][idx], v["Ki"][idx], v["u_max"][idx]]
        return np.column_stack(cols)
    # target(2), obstacles(2·3, column-major: x1 y1 x2 y2 x3 y3), beta(3), delta(3), chi_a, chi_b, K1, Ks, u_max
    obs = np.stack([v["ox"][idx], v["oy"][idx]], axis=2).reshape(idx.size, 6)
    tail = [v[k][idx] for k in ("chi_a", "chi_b", "K1", "Ks", "u_max")]
    return np.column_stack([np.zeros((idx.size, 2)), obs, v["beta"][idx], v["delta"][idx], *tail])


#: stall: within this radius (m) …
STALL_RADIUS = {"positioning": 0.002, "avoidance": 0.01}
#: … for this many time constants 1/(K₁ u_max) of the approach (at most STALL_TIME_CAP seconds)
STALL_TIME_CONSTANTS = 4.0
STALL_TIME_CAP = 400.0


@dataclass
class SearchOutcome:
    """Per-run outcome arrays of one batch of runs (status as :data:`batch.STATUS`)."""

    status: np.ndarray
    min_clearance: np.ndarray
    final_distance: np.ndarray
    t_reach: np.ndarray
    steps: np.ndarray
    runs: int = 0
    steps_total: int = 0
    #: the commanded peaks max |u|, max |ω| over each run's samples (the law's, before a saturating plant)
    max_abs_u: np.ndarray | None = None
    max_abs_omega: np.ndarray | None = None


def _groups(run: Run):
    """The batch calls of ``run``: (scenario, run indices, stall exit, keywords) per law (n) and horizon.

    The stall exit of a group depends on its slowest approach rate, so the groups, not the chunks a
    scale-out cuts them into, fix every run's settings (the same results however they are chunked).
    """
    fam = run.family
    M = run.U.shape[0]
    ns = run.values["n"] if fam.law == "avoidance" else np.ones(M, int)
    c = run.values["K1"] * run.values["u_max"]
    edges = 60.0 * 2.0 ** np.arange(0, 12)
    bucket = np.searchsorted(edges, run.horizon)  # comparisons only
    for n in (1, 2, 3):
        for b in np.unique(bucket):
            idx = np.flatnonzero((ns == n) & (bucket == b))
            if idx.size == 0:
                continue
            t_final = float(min(edges[min(b, edges.size - 1)], fam.t_cap))
            base = _base_scenario(fam, n)
            s = dataclasses.replace(base, sim=Sim(t_final, fam.dt, fam.tol))
            r_stall = STALL_RADIUS[fam.law]
            c_min = float(np.min(c[idx]))
            t_stall = min(STALL_TIME_CONSTANTS / c_min, STALL_TIME_CAP)
            # a converging robot at distance d moves ≥ d(1 − e^{−c·t}) in t: no stall beyond d_stall
            d_stall = 1.05 * r_stall / (1.0 - float(stable.exp(-c_min * t_stall)))
            kw = {}
            if fam.law == "avoidance":
                obs = np.stack([run.values["ox"][idx], run.values["oy"][idx]], axis=2)
                kw = {"obstacles": obs, "collision_radius": run.values["chi_b"][idx]}
            yield s, idx, (r_stall, t_stall, d_stall), kw


def simulate_runs(run: Run, threads: int | None = None) -> SearchOutcome:
    """All runs of ``run`` in the batch engine: grouped by law (n) and horizon (powers of 2).

    Inside :func:`scale_out` (``verify --dask``) a call of at least its ``chunk_size`` runs goes through
    :func:`wheelbot_cas.sim.ensembles.runner.run_ensemble` instead: chunks on the Dask workers, stored as
    they finish; the same scalar driver and settings per run, so the same outcome arrays.
    """
    M = run.U.shape[0]
    out = SearchOutcome(np.zeros(M, int), np.full(M, np.nan), np.zeros(M), np.full(M, np.nan), np.zeros(M, int))
    out.max_abs_u, out.max_abs_omega = np.full(M, np.nan), np.full(M, np.nan)
    so = _SCALE_OUT.get("active")
    if so is not None and so.owner == os.getpid() and M >= so.chunk_size:
        results = so.run(run, list(_groups(run)), threads)
    else:
        results = []
        for s, idx, stall, kw in _groups(run):
            r = batch.simulate_batch(s, run.starts[idx], params=_param_rows(run, idx), stall=stall, threads=threads,
                                     simd=False, **kw)  # fmt: skip
            results.append((idx, {"status": r.status, **r.metrics}))
    for idx, r in results:
        out.status[idx] = r["status"]
        for k in ("min_clearance", "final_distance", "t_reach", "steps", "max_abs_u", "max_abs_omega"):
            getattr(out, k)[idx] = r[k]
    out.runs, out.steps_total = M, int(out.steps.sum())
    return out


# ---------------------------------------------------------------------------
# scale-out (``verify --dask``)
#: runs per chunk of a scaled-out search
CHUNK_SIZE = 4096
#: the chunk store's folder inside ``verify``'s output folder
STORE = ".search.chunks"
#: the active :class:`_ScaleOut` (key "active"), set by :func:`scale_out`
_SCALE_OUT: dict = {}


@dataclass
class _ScaleOut:
    """The searches' chunked runs: a Dask cluster (created on first use), a chunk store, progress."""

    dask: str | None
    store: object
    chunk_size: int
    progress: bool
    on_chunk: Callable | None
    owner: int
    client: object = None
    calls: int = 0

    def run(self, run: Run, groups: list, threads: int | None) -> list:
        from wheelbot_cas.sim.ensembles.runner import Block, dask_client, run_ensemble

        if self.dask is not None and self.client is None:
            self.client = dask_client(self.dask)  # here: after the audit's pool is forked
        blocks = [
            Block(s, run.starts[idx], params=_param_rows(run, idx), collision_radius=kw.get("collision_radius"),
                  obstacles=kw.get("obstacles"), stall=stall)
            for s, idx, stall, kw in groups
        ]  # fmt: skip
        self.calls += 1
        info = {"family": run.family.name, "runs": int(run.U.shape[0])}
        r = run_ensemble(
            blocks, stall=None, chunk_size=self.chunk_size, store=self.store, kind=f"search {run.family.name}",
            settings=info, client=self.client, threads=threads, progress=self.progress, on_chunk=self.on_chunk,
        )  # fmt: skip
        out, lo = [], 0
        for (_, idx, _, _), blk in zip(groups, blocks, strict=True):
            out.append((idx, {k: v[lo : lo + blk.size] for k, v in r.results.items()}))
            lo += blk.size
        return out


@contextlib.contextmanager
def scale_out(dask: str | None = None, store=None, *, chunk_size: int = CHUNK_SIZE, progress: bool = True,
              on_chunk: Callable | None = None):  # fmt: skip
    """Run the searches' large batches (``verify --dask``) in chunks: on a Dask cluster, stored as they finish.

    Inside the ``with`` block every :func:`simulate_runs` call of at least ``chunk_size`` runs (the
    sample of each search) is cut into chunks of the same groups (law, horizon, stall exit) and run
    by :func:`wheelbot_cas.sim.ensembles.runner.run_ensemble`: on the workers of ``dask`` (a scheduler
    address or ``local[:N]``; None: in this process), each chunk written to ``store`` as it finishes
    (a rerun skips the chunks there, a killed run loses only those in flight), with chunks done /
    total and an ETA on stderr. Every run is the same scalar C code with the same settings, so the
    outcomes, verdicts and counterexample files equal those of the plain run.

    Parameters
    ----------
    dask : str, optional
        ``--dask``: checked now (installed, ``local:N`` well formed, the scheduler reachable), the
        client created at the first chunked call (after the audit has forked its worker pool) and
        closed on exit.
    store : path-like, optional
        Folder of the chunk store (None: nothing stored).
    chunk_size : int
        Runs per chunk (and the smallest call that is chunked).
    progress : bool
        The progress bar.
    on_chunk : callable(i), optional
        Called after each chunk is stored (tests interrupt a run with it).

    Raises
    ------
    EnsembleError
        (option ``--dask``) as :func:`wheelbot_cas.sim.ensembles.runner.check_dask`, before any work.
    """
    from wheelbot_cas.sim.ensembles.runner import check_dask, close_client

    if dask is not None:
        check_dask(dask)
    if "active" in _SCALE_OUT:
        raise RuntimeError("scale_out is already active")
    so = _ScaleOut(dask, store, chunk_size, progress, on_chunk, os.getpid())
    _SCALE_OUT["active"] = so
    try:
        yield so
    finally:
        del _SCALE_OUT["active"]
        if so.client is not None:
            close_client(so.client)


# ---------------------------------------------------------------------------
# scores, local search
def _score(run: Run, o: SearchOutcome) -> np.ndarray:
    """Smaller is worse (≤ 0: a failure). Theorem 2: clearance margin χ_min/χ_b − 1; Theorem 1: 1 − t/T."""
    fail = np.isin(o.status, (2, 3, 4))
    if run.family.law == "avoidance":
        s = o.min_clearance / run.values["chi_b"] - 1.0
    else:  # how much of its horizon the run needed (open runs: 0)
        s = np.where(o.status == 1, 1.0 - o.t_reach / run.horizon, 0.0)
    s = np.where(np.isfinite(s), s, 0.0)
    return np.where(fail, np.minimum(s, 0.0) - 1.0, s)


def _fixed_coordinates(family: Family) -> np.ndarray:
    """Coordinates the local search keeps (discrete choices: n, m, the lateral kind)."""
    fixed = {"n", "m", "collinear", "z0_kind"}
    return np.array([c in fixed for c in family.coordinates])


def local_search(make: Callable, family: Family, U0: np.ndarray, rng, iters: int, pop: int, threads=None):
    """A batched (1+λ) search in the unit cube from each row of ``U0``, minimising the score.

    Each iteration perturbs every current point by ``pop`` Gaussian steps (σ halves when no
    step improves), clipped to [0, 1]; discrete coordinates stay. Returns the best points,
    their scores and the number of runs simulated.
    """
    fixed = _fixed_coordinates(family)
    cur = np.array(U0, float)
    run = make(cur)
    best = _score(run, simulate_runs(run, threads))
    sigma = np.full(cur.shape[0], 0.1)
    used = cur.shape[0]
    for _ in range(iters):
        K = cur.shape[0]
        steps = rng.standard_normal((K, pop, family.dim)) * sigma[:, None, None]
        steps[:, :, fixed] = 0.0
        cand = np.clip(cur[:, None, :] + steps, 0.0, 1.0).reshape(K * pop, family.dim)
        run = make(cand)
        sc = _score(run, simulate_runs(run, threads)).reshape(K, pop)
        used += K * pop
        for k in range(K):
            j = int(stable.stable_order(sc[k])[0])
            if sc[k, j] < best[k]:
                best[k], cur[k] = sc[k, j], cand[k * pop + j]
            else:
                sigma[k] *= 0.5
    return cur, best, used


# ---------------------------------------------------------------------------
def _check_budget(budget, deep: bool) -> int:
    if isinstance(budget, bool) or not isinstance(budget, int | np.integer):
        raise ValueError(f"budget must be an integer number of runs, got {budget!r}")
    budget = int(budget)
    if deep:
        budget = max(budget, DEEP_BUDGET)
    if not MIN_BUDGET <= budget <= MAX_BUDGET:
        raise ValueError(f"budget must be in [{MIN_BUDGET}, {MAX_BUDGET}] runs, got {budget}")
    return budget


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return int(seed)


def _confirm(run: Run, i: int, o: SearchOutcome, name: str):
    """Re-simulate run ``i`` on the ``vm`` backend up to just past its batch exit; the failure it confirms."""
    from wheelbot_cas.sim.result import SimulationError
    from wheelbot_cas.simulation import simulate

    fam = run.family
    st = int(o.status[i])
    t_end = (int(o.steps[i]) + 2) * fam.dt if st in (2, 3) else float(run.horizon[i])
    if st == 4:
        t_end = (int(o.steps[i]) + 1) * fam.dt
    s = run_scenario(run, i, name, t_final=max(t_end, 2 * fam.dt))
    if fam.law == "positioning" and run.starts[i, 3] != 0.0:
        s = None  # z(0) ≠ 0 is not a scenario key: confirmed by the vm integrator directly below
    try:
        if s is None:
            return _confirm_z(run, i, o)
        res = simulate(s, backend="vm")
    except SimulationError as err:
        return s, {"confirmed": st == 3, "vm": f"non-finite state: {err}"}
    m = res.metrics
    tr = res.trajectory
    conf = {"vm_final_distance": checkers.num(m["final_distance"]), "vm_reached": bool(m["reached"])}
    if fam.law == "avoidance":
        conf["vm_min_clearance"] = checkers.num(m["min_clearance"])
        chi_b = s.field.chi_b
        if st == 2:
            conf["confirmed"] = m["min_clearance"] < chi_b
        elif st == 4:
            n_tail = max(int(round(min(STALL_TIME_CAP, 50.0) / fam.dt)), 2)
            moved = float(np.hypot(tr.x[-1] - tr.x[-n_tail], tr.y[-1] - tr.y[-n_tail]))
            conf["vm_moved_last_seconds"] = [checkers.num(n_tail * fam.dt), checkers.num(moved, 3)]
            conf["confirmed"] = (not m["reached"]) and moved <= 2 * STALL_RADIUS[fam.law]
        else:
            conf["confirmed"] = False
    else:
        conf["confirmed"] = st == 4 and not m["reached"]
    return s, conf


@dataclass(frozen=True)
class _ProblemFrom(Problem):
    """A problem started at another closed-loop state (Theorem 1 with z(0) ≠ 0)."""

    state0: np.ndarray = None

    @property
    def x0(self) -> np.ndarray:
        return np.asarray(self.state0, float)


def integrate_from(scenario: Scenario, state0) -> np.ndarray:
    """The samples (nx × (N + 1)) of ``scenario`` on the ``vm`` backend from the closed-loop state ``state0``.

    ``state0`` is (x, y, ψ, z…) (a scenario file has no z(0)); a plant's own states start at 0.
    """
    from wheelbot_cas.sim.integrator import integrate_vm
    from wheelbot_cas.sim.plant_graph import integrate_plant_vm

    p = build_problem(scenario)
    x0 = np.zeros(p.nx)
    x0[: len(state0)] = state0
    q = _ProblemFrom(**{f.name: getattr(p, f.name) for f in dataclasses.fields(p)}, state0=x0)
    return integrate_vm(q) if p.plant is None else integrate_plant_vm(q)


def _confirm_z(run: Run, i: int, o: SearchOutcome):
    """Theorem 1 with z(0) ≠ 0: the vm integrator of the problem from (x, y, ψ, z0)."""
    s = run_scenario(run, i, "z0", t_final=(int(o.steps[i]) + 1) * run.family.dt)
    samples = integrate_from(s, run.starts[i])
    d = float(np.hypot(samples[0, -1], samples[1, -1]))
    z0 = checkers.num(run.starts[i, 3])
    return None, {"confirmed": d > run.family.tol, "vm_final_distance": checkers.num(d), "z0": z0}


def _search(family: Family, make: Callable, budget, seed, progress, deep, threads, label):
    budget = _check_budget(budget, deep)
    seed = _check_seed(seed)
    say = progress or (lambda msg: None)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    n_local_starts, iters, pop = 4, 4, 12
    n_local = n_local_starts * (1 + iters * pop)
    n_sample = max(budget - n_local, budget // 2)
    U = rng.random((n_sample, family.dim))
    run = make(U)
    t1 = time.perf_counter()
    say(f"{label}: {n_sample} sampled runs")
    o = simulate_runs(run, threads)
    t2 = time.perf_counter()
    score = _score(run, o)
    order = stable.stable_order(score)
    say(f"{label}: local search from the {n_local_starts} worst runs")
    Ub, sb, used = local_search(make, family, U[order[:n_local_starts]], rng, iters, pop, threads)
    # the step: the first DT_CHECK_RUNS sampled runs again at dt/2 (same outcomes?)
    k = min(DT_CHECK_RUNS, n_sample)
    half = dataclasses.replace(family, dt=family.dt / 2)
    oh = simulate_runs(make(U[:k], half), threads)
    same = int(np.sum(oh.status == o.status[:k]))
    both = np.isfinite(oh.min_clearance) & np.isfinite(o.min_clearance[:k])
    dclear = float(np.max(np.abs(oh.min_clearance[both] - o.min_clearance[:k][both]))) if both.any() else 0.0
    t3 = time.perf_counter()
    counts = {batch.STATUS[k]: int(np.sum(o.status == k)) for k in sorted(batch.STATUS)}
    ev = {
        "family": family.name,
        "law": family.law,
        "ranges": family.ranges,
        "size": {
            "sampled_runs": n_sample,
            "local_search_runs": used,
            "total_runs": n_sample + used,
            "local_search": f"(1+{pop}) Gaussian steps in the unit cube, {iters} iterations, "
            f"from the {n_local_starts} worst sampled runs",
            "seed": seed,
            "dt": family.dt,
            "tol": family.tol,
            "horizon": f"per run 1.5·d0/u_max + 1.5·ln(1 + d0/tol)/(K1·u_max) + transients, at most {family.t_cap:g} s",
            "rk4_steps": o.steps_total,
        },
        "outcomes": counts,
        "open_fraction": checkers.num(counts["ran all steps"] / n_sample, 4),
    }
    if family.law == "avoidance":
        ratio = o.min_clearance / run.values["chi_b"]
        ev["min_clearance_over_chi_b"] = checkers.num(np.nanmin(ratio))
    ev["dt_check"] = {
        "runs": k,
        "dt_half": half.dt,
        "same_status": same,
        "max_abs_change_min_clearance": checkers.num(dclear, 3),
    }
    ev["local_search_best_score"] = [checkers.num(x) for x in sb]
    # failures: sampled and local-search ones, worst first, confirmed on the vm backend
    fails = np.flatnonzero(np.isin(o.status, (2, 3, 4)))
    ev["failures"] = int(fails.size)
    cands = [(run, int(i)) for i in fails[stable.stable_order(score[fails])]]
    loc = make(Ub)
    lo = simulate_runs(loc, threads)
    for k in stable.stable_order(_score(loc, lo)):
        if lo.status[k] in (2, 3, 4):
            cands.insert(0, (loc, int(k)))
    examples = []
    kinds_seen = set()
    for r, i in cands:  # the worst of each kind (collision, stall, non-finite)
        oo = o if r is run else lo
        kind = batch.STATUS[int(oo.status[i])]
        if kind in kinds_seen:
            continue
        kinds_seen.add(kind)
        s, conf = _confirm(r, i, oo, f"{label}-{kind.replace(' ', '-')}")
        examples.append(_example(r, i, oo, s, conf, kind))
    t4 = time.perf_counter()
    ev["seconds"] = {
        "sampling": checkers.num(t1 - t0, 3),
        "batch": checkers.num(t2 - t1, 3),
        "local_search_and_dt_check": checkers.num(t3 - t2, 3),
        "confirmation": checkers.num(t4 - t3, 3),
    }
    confirmed = [e for e in examples if e["confirmation"].get("confirmed")]
    unconfirmed = [e for e in examples if not e["confirmation"].get("confirmed")]
    if unconfirmed:
        # kept beside confirmed ones too: a claim counting only their kind (part_against) is left open by them
        # (found in review: a confirmed collision dropped an unconfirmed stall, and convergence held numerically)
        ev["unconfirmed_failures"] = unconfirmed
    if confirmed:
        ev["counterexample"] = confirmed[0]
        ev["counterexamples"] = confirmed
        result = checkers.Result("refuted", ev)
    else:
        verdict = "inconclusive" if examples or counts["ran all steps"] > 0.01 * n_sample else "holds-numerically"
        result = checkers.Result(verdict, ev)
    return result


def _example(run: Run, i: int, o: SearchOutcome, s, conf, kind):
    v = run.values
    params = {k: checkers.num(v[k][i], 8) for k in ("K1", "u_max", "omega_max")}
    if run.family.law == "positioning":
        params.update({k: checkers.num(v[k][i], 8) for k in ("Kp", "Ki")})
        params["z0"] = checkers.num(run.starts[i, 3], 8)
    else:
        m = int(v["m"][i])
        params.update({k: checkers.num(v[k][i], 8) for k in ("Ks", "chi_a", "chi_b")})
        params["n"] = int(v["n"][i])
        params["obstacles"] = [
            [checkers.num(v["ox"][i, j], 8), checkers.num(v["oy"][i, j], 8), checkers.num(v["beta"][i, j], 8),
             checkers.num(v["delta"][i, j], 8)] for j in range(m)
        ]  # fmt: skip
        params["obstacle_distance_from_target"] = [
            checkers.num(stable.hypot(v["ox"][i, j], v["oy"][i, j]), 6) for j in range(m)
        ]
    ex = {
        "kind": kind,
        "start": [checkers.num(x, 8) for x in run.starts[i, :3]],
        "params": params,
        "batch": {
            "steps": int(o.steps[i]),
            "t_exit": checkers.num(int(o.steps[i]) * run.family.dt),
            "final_distance": checkers.num(o.final_distance[i]),
        },
        "confirmation": conf,
    }
    if run.family.law == "avoidance":
        ex["batch"]["min_clearance"] = checkers.num(o.min_clearance[i])
        ex["why"] = _why_theorem2(run, i, kind)
    if s is not None:  # the unit-cube point rebuilds it: theorem*_runs(U) then run_scenario
        ex["scenario"] = {"name": s.name, "t_final": s.sim.t_final, "U": [float(u) for u in run.U[i]]}
    return ex


def _why_theorem2(run: Run, i: int, kind: str) -> str:
    """The analytic reason, where there is one: the field's largest push against the attraction."""
    v = run.values
    if kind != "collision":
        return "the field (20) has an equilibrium of (x_s, y_s) = 0 away from the target (a saddle of V)"
    m = int(v["m"][i])
    j = int(stable.stable_argmax(-stable.hypot(v["ox"][i, :m] - run.starts[i, 0], v["oy"][i, :m] - run.starts[i, 1])))
    beta, delta, chi_b = float(v["beta"][i, j]), float(v["delta"][i, j]), float(v["chi_b"][i])
    D = float(stable.hypot(v["ox"][i, j], v["oy"][i, j]))
    # inside χ_b, h = 1 and Δ_s = 0: the repulsion in (23) is (2β/δ)·χ·e^{−χ²/δ}, at most β·√(2/δ)·e^{−1/2}
    push = beta * math.sqrt(2.0 / delta) * float(stable.exp(-0.5))
    return (
        f"inside chi_b the field's term of (23) is (2 beta/delta) chi e^(-chi^2/delta) <= beta sqrt(2/delta) "
        f"e^(-1/2) = {push:.4g} m, while the attraction |(x, y)| near the obstacle is about {D:.4g} m: "
        + (
            "the field cannot reverse (x_s, y_s), so the robot is not turned away"
            if push < D - chi_b
            else "the field reverses (x_s, y_s) only close to the obstacle, too late at this speed and Ks"
        )
    )


#: the searched families by name (the counterexample files rebuild their runs from it)
FAMILIES = {THM1.name: THM1, THM2.name: THM2}
_MAKERS = {"positioning": theorem1_runs, "avoidance": theorem2_runs}
_THEOREMS = {"positioning": "Theorem 1", "avoidance": "Theorem 2"}


def search_family(family: Family, budget: int, seed: int = 0, progress=None, *, label: str, deep=False, threads=None):
    """Search ``family`` (a variant of :data:`THM1` or :data:`THM2`, e.g. on another plant) like the theorems.

    The family is registered in :data:`FAMILIES` (its counterexample files rebuild from its name);
    ``label`` prefixes the counterexamples' names. Parameters and result as :func:`search_theorem1`.
    """
    known = FAMILIES.setdefault(family.name, family)
    if known != family:
        raise ValueError(f"another family is registered as {family.name!r}")
    make = _MAKERS[family.law]
    return _search(family, lambda U, f=family: make(U, f), budget, seed, progress, deep, threads, label)


def search_theorem1(budget: int = DEFAULT_BUDGET, seed: int = 0, progress=None, *, deep=False, threads=None):
    """Search for a counterexample to Theorem 1: law (9) under (11) (family :data:`THM1`).

    Parameters
    ----------
    budget : int
        Closed-loop runs (sample + local search), in [MIN_BUDGET, MAX_BUDGET].
    seed : int
        Seed of the sample and of the local search (same seed → same result).
    progress : callable, optional
        Called with a short message per phase.
    deep : bool
        At least :data:`DEEP_BUDGET` runs.
    threads : int, optional
        OpenMP threads of the batch engine (default: all cores).

    Returns
    -------
    checkers.Result
        ``refuted`` with the counterexample (confirmed on the ``vm`` backend) or
        ``holds-numerically`` / ``inconclusive`` with the family, its size, the outcome
        counts, the open fraction and the seconds per part.
    """
    return _search(THM1, theorem1_runs, budget, seed, progress, deep, threads, "thm1")


def search_theorem2(budget: int = DEFAULT_BUDGET, seed: int = 0, progress=None, *, deep=False, threads=None):
    """Search for a counterexample to Theorem 2: law (22) under (25) (family :data:`THM2`).

    Failures: collision (χ < χ_b), stall away from the target, non-finite state. Parameters
    and result as :func:`search_theorem1`.
    """
    return _search(THM2, theorem2_runs, budget, seed, progress, deep, threads, "thm2")


# ---------------------------------------------------------------------------
def _toml_value(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    r = repr(float(x))
    return r if ("." in r or "e" in r or "inf" in r or "nan" in r) else r + ".0"


def scenario_toml(s: Scenario, description: str) -> str:
    """The scenario file text of ``s`` (the schema of the bundled scenarios)."""
    q = description.replace("\\", "\\\\").replace('"""', '\\"\\"\\"')
    lines = [f'name = "{s.name}"', f'description = """{q}"""', f'law = "{s.law}"', ""]
    lines += ["[robot]", f"u_max = {_toml_value(s.robot.u_max)}", f"omega_max = {_toml_value(s.robot.omega_max)}", ""]
    lines += ["[start]", *(f"{k} = {_toml_value(v)}" for k, v in zip(("x", "y", "psi"), s.start, strict=True)), ""]
    lines += ["[target]", f"x = {_toml_value(s.target[0])}", f"y = {_toml_value(s.target[1])}", ""]
    lines += ["[gains]", *(f"{k} = {_toml_value(v)}" for k, v in s.gains.items()), ""]
    if s.law == "avoidance":
        f = s.field
        lines += ["[field]", f"beta = {_toml_value(f.beta)}", f"delta = {_toml_value(f.delta)}", f"n = {f.n}"]
        lines += [f"chi_a = {_toml_value(f.chi_a)}", f"chi_b = {_toml_value(f.chi_b)}", ""]
        for o in s.obstacles:
            lines += ["[[obstacles]]", f"x = {_toml_value(o.x)}", f"y = {_toml_value(o.y)}"]
            lines += [f"beta = {_toml_value(o.beta)}", f"delta = {_toml_value(o.delta)}", ""]
    lines += ["[sim]", f"t_final = {_toml_value(s.sim.t_final)}", f"dt = {_toml_value(s.sim.dt)}"]
    lines += [f"tol = {_toml_value(s.sim.tol)}", ""]
    if s.plant != PlantSettings():  # the keys off their defaults
        lines += ["[plant]"]
        for f in dataclasses.fields(PlantSettings):
            v = getattr(s.plant, f.name)
            if v != f.default:
                lines += [f"{f.name} = {_toml_value(v)}"]
        lines += [""]
    return "\n".join(lines)


def counterexample_scenarios(result: checkers.Result) -> list[tuple[Scenario, str]]:
    """The confirmed counterexamples of a search result as (scenario, description) pairs.

    Rebuilt from each counterexample's unit-cube point (``scenario.U``) and horizon, so the
    scenario is exactly the run the search simulated (numbers rounded to 10 digits).
    """
    fam = result.evidence["family"]
    family = FAMILIES[fam]
    theorem = _THEOREMS[family.law] + (" on a saturating plant" if family.plant.saturate else "")
    out = []
    for e in result.evidence.get("counterexamples", []):
        sc = e.get("scenario")
        if sc is None:
            continue
        run = _MAKERS[family.law](np.array([sc["U"]]), family)
        s = run_scenario(run, 0, sc["name"], t_final=sc["t_final"])
        why = e.get("why", "")
        desc = (
            f"Counterexample to {theorem} found by "
            f"wheelbot_cas.verify.search (family {fam}, seed {result.evidence['size']['seed']}): {e['kind']} at "
            f"t = {e['batch']['t_exit']:g} s in the batch engine, confirmed on the vm backend. {why}"
        ).strip()
        out.append((s, desc))
    return out


#: failure kinds of the Theorem 2 search that refute convergence / collision-freedom
#: the failure kind of a run whose state became non-finite
NON_FINITE = batch.STATUS[3]
STALL_KINDS = (batch.STATUS[4], NON_FINITE)
COLLISION_KINDS = (batch.STATUS[2],)


def part_against(full: checkers.Result, kinds: tuple[str, ...]) -> checkers.Result:
    """The part of a search result that bears on one claim: its counterexamples of ``kinds`` only.

    The search of Theorem 2 finds collisions and stalls in one family; collision-freedom is
    refuted by a collision, convergence by a stall (a run that collided stopped there, so it
    says nothing about convergence). Without a counterexample of its kinds the claim keeps the
    search's verdict, at most *holds-numerically* (open runs make it *inconclusive*).
    """
    ev = {k: v for k, v in full.evidence.items() if k not in ("counterexample", "counterexamples")}
    mine = [e for e in full.evidence.get("counterexamples", []) if e["kind"] in kinds]
    ev["counts_against_this_claim"] = list(kinds)
    if mine:
        ev["counterexample"], ev["counterexamples"] = mine[0], mine
        return checkers.Result("refuted", ev)
    others = [e for e in full.evidence.get("unconfirmed_failures", []) if e["kind"] in kinds]
    open_fraction = full.evidence.get("open_fraction", 0) or 0
    # a run whose state became non-finite has no trajectory after that step: a claim that does not count it as a
    # failure (collision-freedom) is not shown on it either, as check_runs leaves a run with a NaN clearance open
    # (found in review hunt10: a search whose only failure was a non-finite run gave collision-freedom
    # holds-numerically)
    lost = NON_FINITE not in kinds and (
        (full.evidence.get("outcomes") or {}).get(NON_FINITE, 0) > 0
        or any(e.get("kind") == NON_FINITE for e in full.evidence.get("counterexamples", []))
        or any(e.get("kind") == NON_FINITE for e in full.evidence.get("unconfirmed_failures", []))
    )
    if lost:
        ev["why_inconclusive"] = (
            "a run's state became non-finite (NaN or inf): its trajectory after that step is unknown, so this claim"
            " is not shown on it"
        )
    verdict = (
        "inconclusive"
        if others or lost or full.verdict == "inconclusive" or open_fraction > 0.01
        else "holds-numerically"
    )
    return checkers.Result(verdict, ev)
