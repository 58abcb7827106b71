"""Statistical comparison on a seeded random suite: the field laws (tuned and the paper's gains) vs the NMPC.

``wheelbot-cas compare --suite random [--cases N] [--seed S]`` draws N cases (target, start,
heading, 1–5 obstacles near the start–target line) from ``numpy.random.default_rng(S)``, splits
them into a tuning third and a test rest, and

* tunes (K1, Ks) of every field law on the tuning cases only: each point of :data:`GRID` that
  satisfies the law's gain constraints runs every tuning case on the batch engine
  (:func:`wheelbot_cas.sim.ensembles.runner.run_ensemble`, stall exit on); the best point has the
  most cases reached, then the smallest median t_reach;
* runs, on the test cases, each law with its tuned gains and with the paper's (Table 1) on the
  batch engine, and each MPC variant of :data:`MPC_VARIANTS` in closed loop (one run per case);
* runs the section "tuned, on a saturating plant" (:func:`run_saturating`, issue 16): the laws tuned
  again on the tuning cases on a plant that clips u and ω, then the tuned laws, the paper's and the MPC
  on the test cases on that plant, then with noise and delay over seeds;
* writes ``compare-random.json`` (cases, tuning, per-run results, statistics, ``saturating``),
  ``compare-random.md`` and ``compare-random.png`` (box plots of t_reach, path length,
  clearance, saturation per controller) under the output folder.

Statistics (:func:`statistics`, from the rounded per-run rows, so anyone can recompute them from
the JSON): success rate with a 95 % Wilson interval per controller; per law × MPC pair the cases
both reached, the discordant pairs with McNemar's exact two-sided p-value, and the paired
differences of t_reach (law − MPC) with the mean's 95 % percentile-bootstrap interval (seeded).
The files hold no timings: the same seed and N give the same bytes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.config.scenario import ScenarioError, parse_scenario
from wheelbot_cas.reporting.cells import cell, min_median_max, percent, tuning_table
from wheelbot_cas.reporting.compare import (
    CONTROLLERS,
    Case,
    Controller,
    require_direct_hpipm,
    round_significant,
    scenario_data,
    table1,
)

SCHEMA = "wheelbot-cas/compare-random/2"
#: Default number of cases (a third tunes, the rest tests): a few minutes on 2 cores.
DEFAULT_CASES = 24
#: Most cases ``--cases`` takes (every case costs one closed-loop MPC run per variant: seconds each).
MAX_CASES = 2000
DEFAULT_SEED = 1
#: The field laws compared (each with its field of Table 1).
LAWS = ("avoidance", "apf", "gaussian")
#: The MPC controllers of the suite by default (names of :data:`wheelbot_cas.reporting.compare.CONTROLLERS`;
#: ``--mpc`` picks others): the real-time iteration, one QP per update, so a case costs seconds
#: whatever the geometry. The iterating solvers are not bounded so: on a random case where its solves
#: struggle, IPOPT spent minutes in line searches (measured on 2 shared cores).
MPC_VARIANTS = ("mpc-rti-blf",)
#: Every MPC controller ``--mpc`` accepts.
MPC_NAMES = tuple(k.name for k in CONTROLLERS if k.law == "mpc")
#: The tuning grid of the laws' gains (points violating a law's gain constraint are skipped).
GRID = {"K1": (0.05, 0.1, 0.2, 0.5, 1.0, 2.0), "Ks": (0.5, 1.0, 2.0)}
#: Bootstrap resamples of the paired-difference intervals.
BOOTSTRAP = 4000
#: Outcome per batch-engine status (0 ran all steps, 1 reached, 2 collision, 3 non-finite, 4 stalled).
OUTCOMES = {0: "timeout", 1: "reached", 2: "collision", 3: "non-finite", 4: "stalled"}
#: Keys of one ``results`` entry.
RESULT_KEYS = (
    "case",
    "controller",
    "outcome",
    "t_reach",
    "path_length",
    "min_clearance",
    "saturation_u",
    "saturation_omega",
    "failed_updates",
)
FILES = ("compare-random.json", "compare-random.md", "compare-random.png")


# ---------------------------------------------------------------------------
# the suite
def random_cases(n: int, seed: int) -> tuple[Case, ...]:
    """``n`` seeded random cases: target in [−3, 3]², start 8–14 m away at any heading, 1–5 obstacles.

    Obstacle centres lie near the start–target segment (a fraction 0.2–0.85 along it, a normal
    lateral offset of σ = 1.5 m), at least χ_a + 0.3 m from the start and the target (neither
    inside an obstacle's influence) and 2χ_b + 0.3 m from each other; a draw that violates this
    is drawn again. Coordinates are rounded to mm.
    """
    rng = np.random.default_rng(seed)
    fields = table1()["fields"]
    chi_a = max(f["chi_a"] for f in fields.values())
    chi_b = max(f["chi_b"] for f in fields.values())
    cases = []
    while len(cases) < n:
        target = np.round(rng.uniform(-3.0, 3.0, 2), 3)
        r, th, psi = rng.uniform(8.0, 14.0), rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi)
        start = np.round(target + r * np.array([math.cos(th), math.sin(th)]), 3)
        m = int(rng.integers(1, 6))
        along, normal = target - start, np.array([-math.sin(th), math.cos(th)])
        obs = np.round(
            start + rng.uniform(0.2, 0.85, (m, 1)) * along + rng.normal(0.0, 1.5, (m, 1)) * normal, 3
        )  # fmt: skip
        far = all(np.hypot(*(o - p)) > chi_a + 0.3 for o in obs for p in (start, target))
        apart = all(np.hypot(*(obs[i] - obs[j])) > 2 * chi_b + 0.3 for i in range(m) for j in range(i))
        if far and apart:
            k = len(cases)
            cases.append(
                Case(
                    f"r{k:03d}",
                    f"random case {k} (seed {seed})",
                    (float(start[0]), float(start[1]), round(psi, 3)),
                    (float(target[0]), float(target[1])),
                    tuple((float(x), float(y)) for x, y in obs),
                )
            )
    return tuple(cases)


def split(cases: tuple[Case, ...]) -> tuple[tuple[Case, ...], tuple[Case, ...]]:
    """(tuning, test): every third case tunes (at least one), the others test."""
    tuning = tuple(c for i, c in enumerate(cases) if i % 3 == 0)
    return tuning, tuple(c for i, c in enumerate(cases) if i % 3 != 0)


def _scenario(case: Case, law: str, gains: dict | None = None, mpc: dict | None = None, plant: dict | None = None,
              t_final: float | None = None):  # fmt: skip
    """The scenario of ``law`` on ``case`` (Table 1), with ``gains``, ``[mpc]`` settings, a ``[plant]`` table
    or another ``t_final``."""
    ctrl = Controller(law, law, law, mpc or {})
    data = scenario_data(case, ctrl, t_final)
    if gains is not None:
        data["gains"] = dict(gains)
    if plant:
        data["plant"] = dict(plant)
    return parse_scenario(data)


def grid_points(law: str, grid: dict = GRID) -> list[dict]:
    """The points of ``grid`` (K1 × Ks; default :data:`GRID`) that satisfy the law's gain constraints.

    The constraints are the law's record's ((25) for the field laws (22), (11) for the positioning
    law (9)), checked by :func:`~wheelbot_cas.config.scenario.parse_scenario`: a point it refuses is
    left out.
    """
    probe = random_cases(1, 0)[0]
    points = []
    for k1 in grid["K1"]:
        for ks in grid["Ks"]:
            try:
                _scenario(probe, law, {"K1": k1, "Ks": ks})
            except ScenarioError:
                continue
            points.append({"K1": k1, "Ks": ks})
    return points


def _run_laws(
    jobs: list[tuple[Case, str, dict]],
    progress: bool,
    label: str,
    plant: dict | None = None,
    *,
    client=None,
    store: Path | None = None,
    t_final: float | None = None,
) -> list[dict]:
    """Each (case, law, gains) once on the batch engine (stall exit on); one row of raw metrics each.

    ``plant``: a ``[plant]`` table for every run; ``client``: a Dask client (the runs as chunks on its
    workers); ``store``: the chunk store's folder (:func:`~wheelbot_cas.sim.ensembles.runner.run_ensemble`).
    """
    from wheelbot_cas.sim.ensembles.basin import stall_settings
    from wheelbot_cas.sim.ensembles.runner import Block, run_ensemble

    scenarios = [_scenario(c, law, g, plant=plant, t_final=t_final) for c, law, g in jobs]
    blocks = [Block(s, np.array([s.start], dtype=float)) for s in scenarios]
    c_min = min(s.gains["K1"] for s in scenarios) * table1()["robot"]["u_max"]
    run = run_ensemble(
        blocks, stall=stall_settings(scenarios[0], c=c_min), chunk_size=1, progress=progress, kind=label,
        client=client, store=store,
    )  # fmt: skip
    r, rob = run.results, table1()["robot"]
    return [
        {
            "outcome": OUTCOMES[int(r["status"][i])],
            "t_reach": None if math.isnan(r["t_reach"][i]) else float(r["t_reach"][i]),
            "path_length": float(r["path_length"][i]),
            "min_clearance": float(r["min_clearance"][i]),
            "saturation_u": float(r["max_abs_u"][i]) / rob["u_max"],
            "saturation_omega": float(r["max_abs_omega"][i]) / rob["omega_max"],
            "failed_updates": None,
        }
        for i in range(len(jobs))
    ]


def tune(
    tuning: tuple[Case, ...],
    progress: bool = True,
    *,
    grid: dict = GRID,
    plant: dict | None = None,
    laws=LAWS,
    client=None,
    store: Path | None = None,
    t_final: float | None = None,
) -> dict[str, dict]:
    """Per law the best point of ``grid`` on the ``tuning`` cases: most reached, then smallest median t_reach.

    Every point of ``grid`` within the law's gain constraint (:func:`grid_points`) runs every tuning
    case once on the batch engine (stall exit on), on the ideal plant or on ``plant`` (a ``[plant]``
    table); ties go to the earlier grid point. Returns per law ``K1``, ``Ks``, ``reached``, ``of``
    and ``median_t_reach`` (rounded; None if no case reached).
    """
    out = {}
    for law in laws:
        points = grid_points(law, grid)
        jobs = [(c, law, p) for p in points for c in tuning]
        rows = _run_laws(jobs, progress, f"tune {law}", plant, client=client, store=store, t_final=t_final)
        scored = []
        for j in range(len(points)):
            mine = rows[j * len(tuning) : (j + 1) * len(tuning)]
            t = [r["t_reach"] for r in mine if r["outcome"] == "reached"]
            scored.append((-len(t), float(np.median(t)) if t else math.inf, j))
        n_reached, med, j = min(scored)
        out[law] = {**points[j], "reached": -n_reached, "of": len(tuning), "median_t_reach": _num(med)}
    return out


def _mpc_row(case: Case, name: str, plant: dict | None = None) -> dict:
    """One closed-loop MPC run of controller ``name`` on ``case``: its row of raw metrics (picklable: Dask).

    ``plant``: a ``[plant]`` table (:data:`PLANT_ROW_KEYS` are then added: the applied peaks and the time
    at saturation, :func:`plant_row`); default the ideal plant."""
    from wheelbot_cas.simulation import simulate

    ctrl = next(k for k in CONTROLLERS if k.name == name)
    r = simulate(_scenario(case, "mpc", mpc=ctrl.mpc, plant=plant))
    m, tr, rob = r.metrics, r.trajectory, r.scenario.robot
    outcome = "reached" if m["reached"] else "timeout"
    if not m["reached"] and m["min_clearance"] is not None and m["min_clearance"] < r.scenario.field.chi_b:
        outcome = "collision"
    return {
        "outcome": outcome,
        "t_reach": m["t_reach"],
        "path_length": m["path_length"],
        "min_clearance": m["min_clearance"],
        "saturation_u": float(np.max(np.abs(tr.u))) / rob.u_max,
        "saturation_omega": float(np.max(np.abs(tr.omega))) / rob.omega_max,
        "failed_updates": int(m["failed_updates"]),
        **({} if plant is None else plant_row(m, table1()["robot"])),
    }


def _bar(total: int, label: str, enabled: bool):
    """A tqdm bar on stderr (the project's progress library), or None."""
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # the 'progress' extra is not installed: the CLI's lines only
        return None
    import sys

    return tqdm(total=total, desc=label, unit="run", file=sys.stderr, smoothing=0.1)


class _MPCStore:
    """Finished MPC rows of the random suite, one JSON file each (``store/mpc-<hash of the scenario>.json``)."""

    def __init__(self, folder: Path | None):
        self.dir = None if folder is None else Path(folder)

    def _path(self, job: tuple) -> Path:
        import hashlib

        case, name, plant = (*job, None)[:3]
        ctrl = next(k for k in CONTROLLERS if k.name == name)
        key = hashlib.sha256(repr(_scenario(case, "mpc", mpc=ctrl.mpc, plant=plant)).encode()).hexdigest()[:20]
        return self.dir / f"mpc-{key}.json"

    def load(self, job: tuple) -> dict | None:
        """The stored row of ``job`` = (case, MPC name[, plant]), or None."""
        if self.dir is None:
            return None
        import json

        try:
            row = json.loads(self._path(job).read_text())
        except (OSError, ValueError):
            return None  # absent, torn or foreign: run it again
        keys = RESULT_KEYS[2:] + (PLANT_ROW_KEYS if len(job) > 2 and job[2] else ())
        return row if isinstance(row, dict) and tuple(row) == keys else None

    def save(self, job: tuple, row: dict) -> None:
        if self.dir is None:
            return
        import json
        import os
        import tempfile

        self.dir.mkdir(parents=True, exist_ok=True)
        dest = self._path(job)
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=self.dir)
        try:
            with os.fdopen(fd, "w") as fh:
                json.dump(row, fh)
            os.replace(tmp, dest)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


def _run_mpc(jobs: list[tuple], bars: bool, say, client=None, store: Path | None = None,
             label: str = "test mpc") -> list[dict]:  # fmt: skip
    """Each (case, MPC controller[, plant]) once in closed loop (:func:`_mpc_row`): here, or on the Dask
    ``client``'s workers (one task each); finished rows are stored in ``store`` and reused by a rerun."""
    st = _MPCStore(store)
    rows: dict[int, dict] = {}
    for i, job in enumerate(jobs):
        row = st.load(job)
        if row is not None:
            rows[i] = row
    bar = _bar(len(jobs), label, bars)
    if bar is not None:
        bar.update(len(rows))

    def finished(i: int, row: dict, seconds: float | None = None) -> None:
        rows[i] = row
        st.save(jobs[i], row)
        if bar is not None:
            bar.update(1)
        else:
            took = "" if seconds is None else f" ({seconds:.1f} s)"
            say(f"  compare --suite random: {jobs[i][0].name} / {jobs[i][1]}{took}")

    todo = [i for i in range(len(jobs)) if i not in rows]
    try:
        if client is None:
            for i in todo:
                t1 = time.perf_counter()
                finished(i, _mpc_row(*jobs[i]), time.perf_counter() - t1)
        elif todo:
            from wheelbot_cas.sim.ensembles.runner import gather

            gather({client.submit(_mpc_row, *jobs[i], pure=False): i for i in todo}, finished)
    finally:
        if bar is not None:
            bar.close()
    return [rows[i] for i in range(len(jobs))]


def run_random(
    n: int = DEFAULT_CASES,
    seed: int = DEFAULT_SEED,
    mpc=MPC_VARIANTS,
    progress=None,
    bars: bool = True,
    *,
    client=None,
    store: Path | None = None,
) -> dict:
    """Run the random suite; returns the ``compare-random.json`` object (see the module docstring).

    ``client``: a Dask client: the law runs (as chunks of the batch engine) and the MPC runs (one task
    each) go to its workers, with the same results as here. ``store``: a folder for the finished runs
    (:func:`~wheelbot_cas.sim.ensembles.runner.run_ensemble`'s chunk store for the laws, a JSON file per
    MPC run): a rerun of the same suite reuses them, so a killed run loses only the runs in flight.
    """
    say = progress or (lambda _m: None)
    cases = random_cases(n, seed)
    tuning, test = split(cases)
    t0 = time.perf_counter()
    tuned = tune(tuning, bars, client=client, store=store)
    say(f"  compare --suite random: tuned on {len(tuning)} cases in {time.perf_counter() - t0:.1f} s")
    paper = {k: table1()["gains"][k] for k in ("K1", "Ks")}
    controllers, results = [], []
    jobs = []
    for law in LAWS:
        for which, gains in (("tuned", {k: tuned[law][k] for k in ("K1", "Ks")}), ("paper", paper)):
            name = f"{law}-{which}"
            controllers.append({"name": name, "law": law, "gains": gains, "mpc": None})
            jobs += [(c, law, gains, name) for c in test]
    t0 = time.perf_counter()
    rows = _run_laws([j[:3] for j in jobs], bars, "test laws", client=client, store=store)
    results += [{"case": j[0].name, "controller": j[3], **r} for j, r in zip(jobs, rows, strict=True)]
    say(f"  compare --suite random: {len(jobs)} law runs in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    mpc_jobs = []
    for name in mpc:
        ctrl = next(k for k in CONTROLLERS if k.name == name)
        controllers.append({"name": name, "law": "mpc", "gains": None, "mpc": dict(ctrl.mpc)})
        mpc_jobs += [(c, name) for c in test]
    rows = _run_mpc(mpc_jobs, bars, say, client=client, store=store)
    results += [{"case": c.name, "controller": name, **r} for (c, name), r in zip(mpc_jobs, rows, strict=True)]
    say(f"  compare --suite random: {len(mpc) * len(test)} MPC runs in {time.perf_counter() - t0:.1f} s")
    keep = ("case", "controller", "outcome", "failed_updates")
    results = [{k: v if k in keep else _num(v) for k, v in r.items()} for r in results]
    sim = table1()["sim"]
    obj = {
        "schema": SCHEMA,
        "settings": {
            "seed": seed,
            "cases": n,
            "tuning": len(tuning),
            "test": len(test),
            "t_final": sim["t_final"],
            "dt": sim["dt"],
            "tol": sim["tol"],
            "grid": {k: list(v) for k, v in GRID.items()},
            "bootstrap": BOOTSTRAP,
        },
        "cases": [
            {
                "name": c.name,
                "split": "tuning" if c in tuning else "test",
                "start": list(c.start),
                "target": list(c.target),
                "obstacles": [list(o) for o in c.obstacles],
            }
            for c in cases
        ],
        "tuning": tuned,
        "controllers": controllers,
        "results": results,
    }
    obj["statistics"] = statistics(obj)
    obj["saturating"] = run_saturating(tuning, test, mpc, seed, bars, progress, client=client, store=store)
    validate_random(obj)
    return obj


# ---------------------------------------------------------------------------
# compare-random.md's section "tuned, on a saturating plant" (issue 16, item 3 on the random suite)
#: Keys a run on a non-ideal plant adds to its row (after :data:`RESULT_KEYS`, whose ``saturation_u`` and
#: ``saturation_omega`` are then the *commanded* peaks max |u|/u_max, max |ω|/ω_max): the applied peaks (after
#: the plant's clipping) and, per input, the fraction of the samples and the time [s] with the commanded
#: |input| above its limit (:func:`wheelbot_cas.sim.result.plant_metrics`).
PLANT_ROW_KEYS = (
    "saturation_u_applied",
    "saturation_omega_applied",
    "u_at_bound",
    "omega_at_bound",
    "u_at_bound_time",
    "omega_at_bound_time",
)
#: Keys of one ``saturating.results`` entry (one run per test case x controller on the saturating plant).
SATURATING_RESULT_KEYS = RESULT_KEYS + PLANT_ROW_KEYS
#: Keys of one ``saturating.noisy_results`` entry (one run per test case x controller x noise seed).
NOISY_RESULT_KEYS = ("case", "controller", "seed") + RESULT_KEYS[2:] + PLANT_ROW_KEYS
#: Keys of one ``saturating.spread`` entry: per test case x controller, over the noise seeds (min / median / max).
SPREAD_KEYS = (
    "case",
    "controller",
    "seeds",
    "reached",
    "t_reach",
    "min_clearance",
    "saturation_omega",
    "omega_at_bound",
    "u_at_bound",
    "failed_updates",
)
#: Keys of ``compare-random.json``'s ``saturating`` object.
SATURATING_KEYS = (
    "plant",
    "noisy_plant",
    "seeds",
    "grid",
    "criterion",
    "mpc",
    "tuning",
    "controllers",
    "results",
    "statistics",
    "noisy_results",
    "spread",
)


def plant_row(m: dict, rob: dict) -> dict:
    """The :data:`PLANT_ROW_KEYS` of a run from its metrics (``simulate``'s, or one batch run's as scalars)
    and the robot's limits ``rob`` (Table 1)."""
    return {
        "saturation_u_applied": float(m["max_abs_u_applied"]) / rob["u_max"],
        "saturation_omega_applied": float(m["max_abs_omega_applied"]) / rob["omega_max"],
        "u_at_bound": float(m["u_saturated_fraction"]),
        "omega_at_bound": float(m["omega_saturated_fraction"]),
        "u_at_bound_time": float(m["u_saturated_time"]),
        "omega_at_bound_time": float(m["omega_saturated_time"]),
    }


def _run_plant_laws(jobs: list[tuple[Case, str, dict]], plant: dict, seeds=None) -> list[list[dict]]:
    """Each (case, law, gains) on the plant ``plant`` in the batch engine with the exits of :func:`_run_laws`
    (reached, collision at χ_b, stall with the smallest K1 of ``jobs``); per job its rows (one per noise seed of
    ``seeds``, or one), with :data:`PLANT_ROW_KEYS`.

    Not through ``run_ensemble``: its chunks keep the ideal plant's metrics only (no applied inputs, no time at
    saturation). The scalar driver, bit-identical to ``simulate(..., backend="vm")``; one thread.
    """
    from wheelbot_cas.sim.batch import simulate_batch
    from wheelbot_cas.sim.ensembles.basin import stall_settings

    rob = table1()["robot"]
    scenarios = [_scenario(c, law, g, plant=plant) for c, law, g in jobs]
    stall = stall_settings(scenarios[0], c=min(s.gains["K1"] for s in scenarios) * rob["u_max"])
    n = 1 if seeds is None else len(seeds)
    out = []
    for sc in scenarios:
        starts = np.repeat(np.array([sc.start], dtype=float), n, axis=0)
        radius = np.full(n, sc.field.chi_b) if sc.obstacles else None
        res = simulate_batch(sc, starts, collision_radius=radius, stall=stall, threads=1, simd=False,
                             noise_seeds=None if seeds is None else np.asarray(seeds, dtype=np.int64))  # fmt: skip
        rows = []
        for i in range(n):
            m = {k: v[i] for k, v in res.metrics.items()}
            rows.append(
                {
                    "outcome": OUTCOMES[int(res.status[i])],
                    "t_reach": None if math.isnan(m["t_reach"]) else float(m["t_reach"]),
                    "path_length": float(m["path_length"]),
                    "min_clearance": None if math.isnan(m["min_clearance"]) else float(m["min_clearance"]),
                    "saturation_u": float(m["max_abs_u"]) / rob["u_max"],
                    "saturation_omega": float(m["max_abs_omega"]) / rob["omega_max"],
                    "failed_updates": None,
                    **plant_row(m, rob),
                }
            )
        out.append(rows)
    return out


def _rounded(row: dict) -> dict:
    keep = ("case", "controller", "seed", "outcome", "failed_updates")
    return {k: v if k in keep else _num(v) for k, v in row.items()}


def noisy_spread(noisy_results: list[dict], cases: list[str], names: list[str]) -> list[dict]:
    """``saturating.spread``: per case x controller the spread over the seeds of the (rounded) ``noisy_results``:
    seeds, seeds reached, min / median / max of t_reach (the seeds that reached), clearance, commanded |ω|
    peak and the fractions at saturation; failed MPC updates summed (None for a law)."""
    by: dict[tuple[str, str], list[dict]] = {}
    for r in noisy_results:
        by.setdefault((r["case"], r["controller"]), []).append(r)

    def mmm(rs, key):
        v = [r[key] for r in rs if r[key] is not None]
        return {"min": min(v), "median": _num(_median(v)), "max": max(v)} if v else None

    out = []
    for c in cases:
        for k in names:
            rs = by.get((c, k), [])
            out.append(
                {
                    "case": c,
                    "controller": k,
                    "seeds": len(rs),
                    "reached": sum(r["outcome"] == "reached" for r in rs),
                    "t_reach": mmm(rs, "t_reach"),
                    "min_clearance": mmm(rs, "min_clearance"),
                    "saturation_omega": mmm(rs, "saturation_omega"),
                    "omega_at_bound": mmm(rs, "omega_at_bound"),
                    "u_at_bound": mmm(rs, "u_at_bound"),
                    "failed_updates": None
                    if any(r["failed_updates"] is None for r in rs)
                    else sum(r["failed_updates"] for r in rs),
                }
            )
    return out


def run_saturating(tuning: tuple[Case, ...], test: tuple[Case, ...], mpc, seed: int, bars: bool = True,
                   progress=None, *, client=None, store: Path | None = None) -> dict:  # fmt: skip
    """The random suite's section "tuned, on a saturating plant": ``compare-random.json``'s ``saturating``.

    The named suite's section (:mod:`wheelbot_cas.reporting.compare_tuned`, whose settings it uses) on the
    random suite's split:

    1. :func:`tune` on the *tuning* cases on the saturating plant
       (:data:`~wheelbot_cas.reporting.compare_tuned.SATURATING`) over
       :data:`~wheelbot_cas.reporting.compare_tuned.GRID` (K1 up to ω_max/u_max = 5, the largest (25)
       admits; the ideal-plant tuning's :data:`GRID` stops at 2);
    2. on the *test* cases, on the saturating plant: each law with those gains and with the paper's (batch
       engine, the exits of the ideal-plant table) and the MPC
       :data:`~wheelbot_cas.reporting.compare_tuned.MPC` as it is (or, when ``mpc`` lacks it, ``mpc[0]``);
       the statistics of :func:`statistics` (Wilson intervals, McNemar, bootstrap);
    3. the tuned laws and the MPC on the noisy plant (:data:`~wheelbot_cas.reporting.compare_tuned.NOISY`),
       once per seed of :data:`~wheelbot_cas.reporting.compare_tuned.SEEDS`: every run (``noisy_results``)
       and the spread over the seeds per case (:func:`noisy_spread`).

    The MPC runs go through the suite's MPC runner (``client``, ``store``: Dask and the resume store).
    """
    from wheelbot_cas.reporting.compare_tuned import CRITERION, MPC, NOISY, SATURATING, SEEDS
    from wheelbot_cas.reporting.compare_tuned import GRID as TGRID

    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    tuned = tune(tuning, bars, grid=TGRID, plant=SATURATING, client=client, store=store)
    for law, t in tuned.items():
        t["points"] = len(grid_points(law, TGRID))
    say(f"  compare --suite random: tuned on a saturating plant in {time.perf_counter() - t0:.1f} s")
    paper = {k: table1()["gains"][k] for k in ("K1", "Ks")}
    mpc_name = MPC if MPC in mpc else mpc[0]
    ctrl = next(k for k in CONTROLLERS if k.name == mpc_name)
    controllers, jobs, noisy_jobs = [], [], []
    for law in LAWS:
        for which, gains in (("tuned", {k: tuned[law][k] for k in ("K1", "Ks")}), ("paper", paper)):
            name = f"{law}-{which}"
            controllers.append({"name": name, "law": law, "gains": gains, "mpc": None})
            jobs += [(c, law, gains, name) for c in test]
            if which == "tuned":
                noisy_jobs += [(c, law, gains, name) for c in test]
    controllers.append({"name": mpc_name, "law": "mpc", "gains": None, "mpc": dict(ctrl.mpc)})
    t0 = time.perf_counter()
    rows = _run_plant_laws([j[:3] for j in jobs], SATURATING)
    results = [{"case": j[0].name, "controller": j[3], **r[0]} for j, r in zip(jobs, rows, strict=True)]
    mpc_rows = _run_mpc([(c, mpc_name, dict(SATURATING)) for c in test], bars, say, client=client, store=store,
                        label="saturating mpc")  # fmt: skip
    results += [{"case": c.name, "controller": mpc_name, **r} for c, r in zip(test, mpc_rows, strict=True)]
    say(f"  compare --suite random: {len(results)} runs on the saturating plant in {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    noisy: dict[tuple[str, str, int], dict] = {}
    rows = _run_plant_laws([j[:3] for j in noisy_jobs], NOISY, seeds=SEEDS)
    for j, rs in zip(noisy_jobs, rows, strict=True):
        for s, r in zip(SEEDS, rs, strict=True):
            noisy[j[0].name, j[3], s] = r
    mjobs = [(c, mpc_name, {**NOISY, "seed": s}) for c in test for s in SEEDS]
    for (c, _, p), r in zip(mjobs, _run_mpc(mjobs, bars, say, client=client, store=store, label="noisy mpc"),
                            strict=True):  # fmt: skip
        noisy[c.name, mpc_name, p["seed"]] = r
    names = [k["name"] for k in controllers if not k["name"].endswith("-paper")]
    noisy_results = [
        _rounded({"case": c.name, "controller": k, "seed": s, **noisy[c.name, k, s]})
        for c in test
        for k in names
        for s in SEEDS
    ]
    say(f"  compare --suite random: {len(noisy_results)} runs with noise and delay in {time.perf_counter() - t0:.1f} s")
    results = [_rounded(r) for r in results]
    sec = {
        "plant": dict(SATURATING),
        "noisy_plant": dict(NOISY),
        "seeds": list(SEEDS),
        "grid": {k: list(v) for k, v in TGRID.items()},
        "criterion": CRITERION,
        "mpc": mpc_name,
        "tuning": tuned,
        "controllers": controllers,
        "results": results,
        "statistics": statistics({"settings": {"seed": seed}, "controllers": controllers, "results": results}),
        "noisy_results": noisy_results,
        "spread": noisy_spread(noisy_results, [c.name for c in test], names),
    }
    return sec


def validate_saturating(sec: dict, test: list[str], seed: int, where: str = "compare-random.json saturating") -> None:
    """Check ``saturating``: keys, one run per test case x controller (x seed), statistics and spread recomputable."""
    if not isinstance(sec, dict) or tuple(sec) != SATURATING_KEYS:
        raise ValueError(f"{where}: keys must be {list(SATURATING_KEYS)}")
    names = [k["name"] for k in sec["controllers"]]
    noisy = [k for k in names if not k.endswith("-paper")]
    if sorted((r["case"], r["controller"]) for r in sec["results"]) != sorted((c, k) for c in test for k in names):
        raise ValueError(f"{where}.results: must hold exactly one entry per test case x controller")
    want = sorted((c, k, s) for c in test for k in noisy for s in sec["seeds"])
    if sorted((r["case"], r["controller"], r["seed"]) for r in sec["noisy_results"]) != want:
        raise ValueError(f"{where}.noisy_results: must hold one entry per test case x controller (tuned, MPC) x seed")
    for part, keys in (("results", SATURATING_RESULT_KEYS), ("noisy_results", NOISY_RESULT_KEYS)):
        for r in sec[part]:
            if tuple(r) != keys:
                raise ValueError(f"{where}.{part}[{r.get('case')}, {r.get('controller')}]: keys must be {keys}")
            if r["outcome"] not in OUTCOMES.values() or (r["outcome"] == "reached") != (r["t_reach"] is not None):
                raise ValueError(f"{where}.{part}[{r['case']}, {r['controller']}]: t_reach exactly when reached")
    if sec["statistics"] != statistics({"settings": {"seed": seed}, "controllers": sec["controllers"],
                                        "results": sec["results"]}):  # fmt: skip
        raise ValueError(f"{where}.statistics: not those of its results")
    if sec["spread"] != noisy_spread(sec["noisy_results"], test, noisy):
        raise ValueError(f"{where}.spread: not that of its noisy_results")


# ---------------------------------------------------------------------------
# compare.md's section "tuned, on a saturating plant"
def tuned_row(case: str, name: str, m: dict, rob: dict) -> dict:
    """One row of ``tuned.results`` (:data:`~wheelbot_cas.reporting.compare_tuned.RESULT_KEYS`) from a run's
    metrics (``simulate``'s, or one batch run's as scalars)."""
    t = m["t_reach"]
    reached = bool(m["reached"])
    return {
        "case": case,
        "controller": name,
        "reached": reached,
        "t_reach": _num(float(t)) if reached else None,
        "path_length": _num(float(m["path_length"])),
        "min_clearance": None if m["min_clearance"] is None else _num(float(m["min_clearance"])),
        "omega_commanded": _num(float(m["max_abs_omega"]) / rob["omega_max"]),
        "omega_applied": _num(float(m["max_abs_omega_applied"]) / rob["omega_max"]),
        "omega_at_bound": _num(float(m["omega_saturated_fraction"])),
        "omega_at_bound_time": _num(float(m["omega_saturated_time"])),
        "saturation_u_applied": _num(float(m["max_abs_u_applied"]) / rob["u_max"]),
        "u_at_bound": _num(float(m["u_saturated_fraction"])),
        "u_at_bound_time": _num(float(m["u_saturated_time"])),
        "failed_updates": None if m.get("failed_updates") is None else int(m["failed_updates"]),
    }


def _batch_metrics(scenario) -> dict:
    """One law run of ``scenario`` from its start in the batch engine (all steps), metrics as scalars."""
    from wheelbot_cas.sim.batch import simulate_batch

    res = simulate_batch(scenario, np.array([scenario.start], dtype=float), early_exit=False, threads=1)
    out = {k: v[0] for k, v in res.metrics.items() if isinstance(v, np.ndarray)}
    out["min_clearance"] = None if math.isnan(out["min_clearance"]) else out["min_clearance"]
    return out


def _spread_row(case: str, name: str, spread, rob: dict) -> dict:
    m = spread.metrics

    def mmm(values, scale=1.0):
        v = np.asarray(values, dtype=float)
        v = v[~np.isnan(v)] / scale
        if not v.size:
            return None
        return {"min": _num(float(np.min(v))), "median": _num(float(np.median(v))), "max": _num(float(np.max(v)))}

    return {
        "case": case,
        "controller": name,
        "seeds": int(spread.seeds.size),
        "reached": int(np.count_nonzero(m["reached"])),
        "t_reach": mmm(m["t_reach"]),
        "min_clearance": mmm(m["min_clearance"]),
        "omega_commanded": mmm(m["max_abs_omega"], rob["omega_max"]),
        "failed_updates": int(np.sum(m["failed_updates"])) if "failed_updates" in m else None,
    }


#: The per-seed metrics of an MPC run in :func:`mpc_seed_spread` (besides ``reached`` and ``failed_updates``).
MPC_SPREAD_KEYS = ("t_reach", "min_clearance", "final_distance", "max_abs_omega", "max_abs_omega_applied")


def mpc_seed_spread(scenario, seeds):
    """:func:`wheelbot_cas.sim.robustness.seed_spread` for the MPC, which the batch engine does not run:
    ``simulate`` once per noise seed (``plant.seed = seeds[i]``), the metrics as arrays over the seeds.

    Returns a :class:`~wheelbot_cas.sim.robustness.SeedSpread` (metrics :data:`MPC_SPREAD_KEYS`,
    ``reached``, ``failed_updates``). Raises ValueError for a plant without noise or no seeds.
    """
    import dataclasses

    from wheelbot_cas.sim.robustness import SeedSpread
    from wheelbot_cas.simulation import simulate

    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    if seeds.size == 0:
        raise ValueError("seeds must hold at least one seed")
    if not scenario.plant.noisy:
        raise ValueError(f"{scenario.name}: a seed spread needs a [plant] with noise (some sigma > 0)")
    rows = []
    for seed in seeds:
        plant = dataclasses.replace(scenario.plant, seed=int(seed))
        rows.append(simulate(dataclasses.replace(scenario, plant=plant)).metrics)
    metrics = {"reached": np.array([bool(m["reached"]) for m in rows])}
    for k in MPC_SPREAD_KEYS:
        metrics[k] = np.array([np.nan if m[k] is None else float(m[k]) for m in rows])
    metrics["failed_updates"] = np.array([int(m["failed_updates"]) for m in rows])
    return SeedSpread(seeds, metrics)


def run_tuned(cases, controllers, t_final: float | None = None, progress=None) -> dict | None:
    """compare.md's section "tuned, on a saturating plant" (issue 16): ``compare.json``'s ``tuned`` object.

    What it runs and why is in :mod:`wheelbot_cas.reporting.compare_tuned` (which renders and checks the
    object; keys :data:`~wheelbot_cas.reporting.compare_tuned.KEYS`): :func:`tune` over
    :data:`~wheelbot_cas.reporting.compare_tuned.GRID` on ``cases`` on the saturating plant, then each law
    with its tuned and its paper gains and the MPC on that plant (laws: batch engine, all steps; MPC:
    ``simulate``), then the tuned laws and the MPC on the noisy plant once per seed
    (:func:`wheelbot_cas.sim.robustness.seed_spread`). The field laws are those of ``controllers``; the MPC
    is :data:`~wheelbot_cas.reporting.compare_tuned.MPC` (or, when ``controllers`` lacks it, their first
    MPC; none: laws only). Returns None without a field law. ``t_final`` overrides ``sim.t_final``.
    """
    from wheelbot_cas.reporting.compare_tuned import CRITERION, MPC, NOISY, SATURATING, SEEDS
    from wheelbot_cas.reporting.compare_tuned import GRID as TGRID
    from wheelbot_cas.sim.robustness import seed_spread
    from wheelbot_cas.simulation import simulate

    say = progress or (lambda _m: None)
    laws = [k for k in controllers if k.law != "mpc"]
    if not laws:
        return None
    mpcs = [k for k in controllers if k.law == "mpc"]
    mpc = next((k for k in mpcs if k.name == MPC), mpcs[0] if mpcs else None)
    rob, paper = table1()["robot"], {k: table1()["gains"][k] for k in ("K1", "Ks")}
    t0 = time.perf_counter()
    tuning = tune(tuple(cases), False, grid=TGRID, plant=SATURATING, laws=[k.law for k in laws], t_final=t_final)
    n_grid = len(TGRID["K1"]) * len(TGRID["Ks"])
    for law, t in tuning.items():
        t["points"] = len(grid_points(law, TGRID))
        t["skipped"] = n_grid - t["points"]
    say(f"  compare: tuned on a saturating plant ({time.perf_counter() - t0:.1f} s)")
    ctrls, jobs = [], []  # jobs: (controller name, law, gains or None, mpc Controller or None)
    for k in laws:
        tuned = {g: tuning[k.law][g] for g in ("K1", "Ks")}
        for which, gains in (("tuned", tuned), ("paper", paper)):
            ctrls.append({"name": f"{k.name}-{which}", "law": k.law, "gains": gains})
            jobs.append((f"{k.name}-{which}", k.law, gains, None))
    if mpc is not None:
        ctrls.append({"name": mpc.name, "law": "mpc", "gains": None})
        jobs.append((mpc.name, "mpc", None, mpc))

    def scenario(case: Case, law, gains, ctrl: Controller | None, plant: dict):
        return _scenario(case, law, gains, mpc=ctrl.mpc if ctrl else None, plant=plant, t_final=t_final)

    t0 = time.perf_counter()
    results = []
    for case in cases:
        for name, law, gains, ctrl in jobs:
            sc = scenario(case, law, gains, ctrl, SATURATING)
            m = simulate(sc).metrics if law == "mpc" else _batch_metrics(sc)
            results.append(tuned_row(case.name, name, m, rob))
    say(f"  compare: saturating plant ({time.perf_counter() - t0:.1f} s)")
    t0 = time.perf_counter()
    spread = []
    for case in cases:
        for name, law, gains, ctrl in jobs:
            if name.endswith("-paper"):
                continue  # noise and delay: the tuned laws and the MPC
            sc = scenario(case, law, gains, ctrl, NOISY)
            s = mpc_seed_spread(sc, SEEDS) if law == "mpc" else seed_spread(sc, SEEDS, threads=1)
            spread.append(_spread_row(case.name, name, s, rob))
    say(f"  compare: noise and delay, {len(SEEDS)} seeds ({time.perf_counter() - t0:.1f} s)")
    return {
        "grid": {k: list(v) for k, v in TGRID.items()},
        "criterion": CRITERION,
        "plant": dict(SATURATING),
        "noisy_plant": dict(NOISY),
        "seeds": list(SEEDS),
        "mpc": None if mpc is None else mpc.name,
        "tuning": tuning,
        "controllers": ctrls,
        "results": results,
        "spread": spread,
    }


# ---------------------------------------------------------------------------
# statistics
def _num(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else round_significant(x)


def wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (95 % for the default z)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def mcnemar_exact(b: int, c: int) -> float:
    """Two-sided exact McNemar p-value of b vs c discordant pairs (binomial, p = 1/2)."""
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(b, c) + 1)) / 2**n
    return min(1.0, 2 * tail)


def bootstrap_mean_ci(d: np.ndarray, seed: int, resamples: int = BOOTSTRAP) -> tuple[float, float]:
    """95 % percentile-bootstrap interval of the mean of ``d`` (seeded: the same bytes every run)."""
    if d.size == 0:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, d.size, (resamples, d.size))
    means = sorted(math.fsum(row) / d.size for row in d[idx])  # exact sums: no dependence on vector math
    lo, hi = means[int(0.025 * resamples)], means[int(math.ceil(0.975 * resamples)) - 1]
    return (float(lo), float(hi))


def _median(values):
    return float(np.median(values)) if values else None


def statistics(obj: dict) -> dict:
    """The statistics of ``obj``'s rounded ``results`` (recomputable from the JSON alone)."""
    seed = obj["settings"]["seed"]
    rows: dict[str, dict[str, dict]] = {}
    for r in obj["results"]:
        rows.setdefault(r["controller"], {})[r["case"]] = r
    per = {}
    for k, by_case in rows.items():
        rs = list(by_case.values())
        reached = [r for r in rs if r["outcome"] == "reached"]
        lo, hi = wilson(len(reached), len(rs))
        per[k] = {
            "runs": len(rs),
            "outcomes": {o: sum(r["outcome"] == o for r in rs) for o in OUTCOMES.values()},
            "success_rate": _num(len(reached) / len(rs)),
            "wilson_low": _num(lo),
            "wilson_high": _num(hi),
            "t_reach_median": _num(_median([r["t_reach"] for r in reached])),
            "path_length_median": _num(_median([r["path_length"] for r in reached])),
            "min_clearance_min": _num(
                min((r["min_clearance"] for r in rs if r["min_clearance"] is not None), default=None)
            ),  # fmt: skip
            "saturation_u_median": _num(_median([r["saturation_u"] for r in rs])),
            "runs_with_failed_updates": None
            if rs[0]["failed_updates"] is None
            else sum(r["failed_updates"] > 0 for r in rs),
        }
    laws = [k["name"] for k in obj["controllers"] if k["law"] != "mpc"]
    mpcs = [k["name"] for k in obj["controllers"] if k["law"] == "mpc"]
    paired = []
    for i, law in enumerate(laws):
        for j, mpc in enumerate(mpcs):
            a, b = rows.get(law, {}), rows.get(mpc, {})
            common = [c for c in a if c in b]
            ra = {c for c in common if a[c]["outcome"] == "reached"}
            rb = {c for c in common if b[c]["outcome"] == "reached"}
            both = [c for c in common if c in ra and c in rb]
            d = np.array([a[c]["t_reach"] - b[c]["t_reach"] for c in both], dtype=float)
            lo, hi = bootstrap_mean_ci(d, seed * 1000 + i * len(mpcs) + j)
            paired.append(
                {
                    "law": law,
                    "mpc": mpc,
                    "cases": len(common),
                    "both_reached": len(both),
                    "law_only": len(ra - rb),
                    "mpc_only": len(rb - ra),
                    "mcnemar_p": _num(mcnemar_exact(len(ra - rb), len(rb - ra))),
                    "t_reach_diff_mean": _num(math.fsum(d) / d.size) if d.size else None,
                    "t_reach_diff_low": _num(lo) if d.size else None,
                    "t_reach_diff_high": _num(hi) if d.size else None,
                    "t_reach_diff_median": _num(_median(list(d))),
                    "law_faster": int(np.count_nonzero(d < 0)),
                }
            )
    return {"controllers": per, "paired": paired}


def validate_random(obj: dict) -> None:
    """Check ``compare-random.json``: keys, one row per test case × controller, statistics recomputable."""
    where = "compare-random.json"
    if not isinstance(obj, dict) or obj.get("schema") != SCHEMA:
        raise ValueError(f"{where}: schema must be {SCHEMA!r}")
    keys = ("schema", "settings", "cases", "tuning", "controllers", "results", "statistics", "saturating")
    if tuple(obj) != keys:
        raise ValueError(f"{where}: keys must be {list(keys)}, got {list(obj)}")
    test = [c["name"] for c in obj["cases"] if c["split"] == "test"]
    names = [k["name"] for k in obj["controllers"]]
    pairs = sorted((r["case"], r["controller"]) for r in obj["results"])
    if pairs != sorted((c, k) for c in test for k in names):
        raise ValueError(f"{where}: results must hold exactly one entry per test case x controller")
    for r in obj["results"]:
        if tuple(r) != RESULT_KEYS:
            raise ValueError(f"{where}: results[{r.get('case')}, {r.get('controller')}] keys must be {RESULT_KEYS}")
        if r["outcome"] not in OUTCOMES.values() or (r["outcome"] == "reached") != (r["t_reach"] is not None):
            raise ValueError(f"{where}: results[{r['case']}, {r['controller']}]: t_reach exactly when reached")
    if obj["statistics"] != statistics(obj):
        raise ValueError(f"{where}: statistics are not those of its results")
    validate_saturating(obj["saturating"], test, obj["settings"]["seed"])


# ---------------------------------------------------------------------------
# files
def random_markdown(obj: dict) -> str:
    """``compare-random.md``: summary and statistics first, then the tuning and the settings."""
    st, s = obj["statistics"], obj["settings"]
    per = st["controllers"]
    L = [
        "# Comparison on a random suite: field laws (tuned and the paper's gains) vs NMPC",
        "",
        f"Generated by `wheelbot-cas compare --suite random --cases {s['cases']} --seed {s['seed']}`; do not edit.",
        f"{s['cases']} seeded random cases (target, start 8–14 m away at any heading, 1–5 obstacles near the",
        f"line): {s['tuning']} tune the laws' gains, {s['test']} test. Every run: t_final = {s['t_final']:g} s,",
        f"dt = {s['dt']:g} s, reached = distance ≤ {s['tol']:g} m. Laws on the batch engine (stall exit on),",
        "the MPC in closed loop. Numbers rounded to 4 significant digits.",
        "",
        "## Summary",
        "",
    ]
    laws = [k["name"] for k in obj["controllers"] if k["law"] != "mpc"]
    best_law = max(laws, key=lambda k: per[k]["success_rate"])
    for p in st["paired"]:
        if p["law"] == best_law:
            diff = (
                f"t_reach(law) − t_reach(MPC) = {cell(p['t_reach_diff_mean'])} s on average over the "
                f"{p['both_reached']} cases both reached (95 % CI {cell(p['t_reach_diff_low'])} … "
                f"{cell(p['t_reach_diff_high'])} s; the law faster in {p['law_faster']})"
                if p["both_reached"]
                else "no case both reached"
            )
            L.append(
                f"- `{p['law']}` vs `{p['mpc']}`: reached {per[p['law']]['success_rate']:.0%} vs "
                f"{per[p['mpc']]['success_rate']:.0%} of {p['cases']}; only the law {p['law_only']}, only the MPC "
                f"{p['mpc_only']} (McNemar exact p = {cell(p['mcnemar_p'])}); {diff}."
            )
    failed = [r for r in obj["results"] if r["failed_updates"] and r["outcome"] != "reached"]
    if failed:
        L.append(
            f"- {len(failed)} MPC run(s) that did not reach had failed solves ("
            + ", ".join(f"{r['case']}: {r['failed_updates']}" for r in failed)
            + " failed updates). A failed solve applies the shifted previous plan, and v = 0 when none is left, "
            "so a run whose every update fails does not move (an iteration limit decides: `[mpc] max_solve_time`, a "
            "wall-clock limit, is off unless set)."
        )
    sec = obj["saturating"]
    sper = sec["statistics"]["controllers"]
    tuned = [k["name"] for k in sec["controllers"] if k["name"].endswith("-tuned")]
    if tuned and sec["mpc"]:
        mpc_rate = sper[sec["mpc"]]["success_rate"]
        parts = []
        for name in tuned:
            p = next(p for p in sec["statistics"]["paired"] if p["law"] == name and p["mpc"] == sec["mpc"])
            g = next(k["gains"] for k in sec["controllers"] if k["name"] == name)
            parts.append(f"`{name}` (K1 = {g['K1']:g}, Ks = {g['Ks']:g}) reached {sper[name]['success_rate']:.0%}, "
                         f"law − MPC {_diff(p)}")  # fmt: skip
        L.append(
            f"- On a saturating plant with the gains tuned there ([section](#tuned-on-a-saturating-plant)), "
            f"`{sec['mpc']}` reached {mpc_rate:.0%}: " + "; ".join(parts) + "."
        )
    L += [
        "",
        f"(`{best_law}`: the law with the highest success rate; all pairs below.)",
        "",
        "## Success per controller (test cases)",
        "",
        "| controller | gains | reached | rate | 95 % Wilson | stalled | collision | timeout | non-finite | "
        "t_reach median [s] | path median [m] | min clearance [m] | sat u median | runs with failed solves |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k in obj["controllers"]:
        c = per[k["name"]]
        o = c["outcomes"]
        gains = ", ".join(f"{g} = {v:g}" for g, v in k["gains"].items()) if k["gains"] else "—"
        L.append(
            f"| `{k['name']}` | {gains} | {o['reached']}/{c['runs']} | {cell(c['success_rate'])} | "
            f"{cell(c['wilson_low'])} … {cell(c['wilson_high'])} | {o['stalled']} | {o['collision']} | "
            f"{o['timeout']} | {o['non-finite']} | {cell(c['t_reach_median'])} | {cell(c['path_length_median'])} | "
            f"{cell(c['min_clearance_min'])} | {cell(c['saturation_u_median'])} | "
            f"{cell(c['runs_with_failed_updates'])} |"
        )
    L += [
        "",
        "## Paired comparison per case (law − MPC)",
        "",
        "Success: the cases only one of the two reached, with McNemar's exact two-sided p-value. t_reach:",
        "over the cases both reached, the mean difference with its 95 % percentile-bootstrap interval "
        f"({s['bootstrap']} resamples, seeded), the median, and the cases where the law was faster.",
        "",
        "| law | MPC | cases | both reached | law only | MPC only | McNemar p | mean Δt [s] | 95 % CI [s] | "
        "median Δt [s] | law faster |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in st["paired"]:
        L.append(
            f"| `{p['law']}` | `{p['mpc']}` | {p['cases']} | {p['both_reached']} | {p['law_only']} | {p['mpc_only']} | "
            f"{cell(p['mcnemar_p'])} | {cell(p['t_reach_diff_mean'])} | {cell(p['t_reach_diff_low'])} … "
            f"{cell(p['t_reach_diff_high'])} | {cell(p['t_reach_diff_median'])} | {p['law_faster']} |"
        )
    grid = ", ".join(f"{k} ∈ {{{', '.join(f'{v:g}' for v in vs)}}}" for k, vs in s["grid"].items())
    L += [
        "",
        "## Tuning (tuning cases only)",
        "",
        f"Grid {grid} (points that violate a law's gain constraint skipped); best = most reached, then the",
        "smallest median t_reach.",
        "",
        "| law | K1 | Ks | reached | median t_reach [s] |",
        "|---|---|---|---|---|",
    ]
    for law, t in obj["tuning"].items():
        L.append(f"| `{law}` | {t['K1']:g} | {t['Ks']:g} | {t['reached']}/{t['of']} | {cell(t['median_t_reach'])} |")
    L += ["", "Distributions: [compare-random.png](compare-random.png) (box plots over the test cases).", ""]
    L += saturating_markdown(obj)
    return "\n".join(L)


def _quartiles(values: list[float]) -> str:
    """min / 25 % / median / 75 % / max of ``values`` (numpy's linear percentiles), or ``—``."""
    if not values:
        return "—"
    q = np.percentile(np.asarray(values, dtype=float), [0, 25, 50, 75, 100])
    return " / ".join(cell(_num(float(v))) for v in q)


def _pairs(stats: dict) -> dict[tuple[str, str], dict]:
    return {(p["law"], p["mpc"]): p for p in stats["paired"]}


def _diff(p: dict | None) -> str:
    if p is None or not p["both_reached"]:
        return "no case both reached"
    return (f"mean Δt = {cell(p['t_reach_diff_mean'])} s over {p['both_reached']} cases (95 % CI "
            f"{cell(p['t_reach_diff_low'])} … {cell(p['t_reach_diff_high'])} s)")  # fmt: skip


def saturating_verdicts(obj: dict) -> list[str]:
    """The random-suite section's plain statements: what changed from the paper-gains table, and why.

    Every clause is conditioned on the numbers of ``obj`` (``compare-random.json``): the ideal-plant table
    (``results``, ``statistics``: the paper's gains and the ideal-plant tuning) against ``saturating``.
    """
    from wheelbot_cas.reporting.compare_tuned import (
        WHY_NOISE_CLEARANCE_MPC,
        WHY_NOISE_HELPS_A_LAW,
        gain_why,
        plant_words,
    )

    sec, test = obj["saturating"], [c["name"] for c in obj["cases"] if c["split"] == "test"]
    ideal = {(r["case"], r["controller"]): r for r in obj["results"]}
    sat = {(r["case"], r["controller"]): r for r in sec["results"]}
    per0, per = obj["statistics"]["controllers"], sec["statistics"]["controllers"]
    pair0, pair = _pairs(obj["statistics"]), _pairs(sec["statistics"])
    gains0 = {k["name"]: k["gains"] for k in obj["controllers"]}
    mpc, n = sec["mpc"], len(test)
    L = []
    for k in sec["controllers"]:
        if not k["name"].endswith("-tuned"):
            continue
        name, law, g = k["name"], k["law"], k["gains"]
        paper = f"{law}-paper"
        p_g, i_g = gains0.get(paper), gains0.get(name)
        reached = [c for c in test if sat[c, name]["outcome"] == "reached"]
        base = [c for c in test if (c, paper) in ideal and ideal[c, paper]["outcome"] == "reached"]
        c = per[name]
        s = f"- **`{law}` tuned on the saturating plant: K1 = {g['K1']:g}, Ks = {g['Ks']:g}**"
        if i_g:
            s += f" (tuned on the ideal plant: K1 = {i_g['K1']:g}, Ks = {i_g['Ks']:g}"
            s += f"; Table 1: K1 = {p_g['K1']:g}, Ks = {p_g['Ks']:g})" if p_g else ")"
        s += (f": reached {len(reached)}/{n} test cases on the saturating plant (rate {cell(c['success_rate'])}, "
              f"95 % Wilson {cell(c['wilson_low'])} … {cell(c['wilson_high'])})")  # fmt: skip
        if paper in per0:
            gained = [x for x in reached if x not in base]
            lost = [x for x in base if x not in reached]
            s += f"; the paper's gains on the ideal plant {len(base)}/{n}"
            s += (f" (now also {', '.join(gained)}" if gained else "") + (
                (";" if gained else " (") + f" no longer {', '.join(lost)}" if lost else ""
            ) + (")" if gained or lost else "")  # fmt: skip
        s += "."
        if mpc and (name, mpc) in pair:
            p = pair[name, mpc]
            s += f" Against `{mpc}` on the saturating plant (law − MPC): {_diff(p)}"
            s += f", the law faster in {p['law_faster']}; only the law reached {p['law_only']}, only the MPC "
            s += f"{p['mpc_only']} (McNemar p = {cell(p['mcnemar_p'])})"
            if (paper, mpc) in pair0:
                s += f"; with the paper's gains on the ideal plant {_diff(pair0[paper, mpc])}"
            if (name, mpc) in pair0:
                s += f"; with the ideal-plant tuning on the ideal plant {_diff(pair0[name, mpc])}"
            s += "."
        if p_g:
            s += gain_why(g["K1"], p_g["K1"])
        top_k1 = max(obj["settings"]["grid"]["K1"])
        if i_g and g["K1"] > top_k1 >= i_g["K1"]:
            s += (f" The ideal-plant tuning could not pick K1 = {g['K1']:g}: its grid stops at K1 = {top_k1:g}"
                  f"{' (and it picked that)' if i_g['K1'] == top_k1 else ''}.")  # fmt: skip
        rows = [sat[x, name] for x in test]
        top = max(rows, key=lambda r: r["saturation_omega"])
        if top["saturation_omega"] > 1:
            at = max(rows, key=lambda r: r["omega_at_bound"])
            clipped = sum(r["saturation_omega"] > 1 for r in rows)
            applied = max(r["saturation_omega_applied"] for r in rows)
            s += (f" Its commanded |ω| exceeds ω_max in {clipped}/{n} cases, up to "
                  f"{cell(top['saturation_omega'])}·ω_max ({top['case']}): (25) bounds K1·u_max, not ω, so the plant "
                  f"clips it (applied ≤ {cell(applied)}·ω_max; at the bound on up to {percent(at['omega_at_bound'])} "
                  f"of the samples, {cell(at['omega_at_bound_time'])} s, {at['case']}).")  # fmt: skip
        if max(r["u_at_bound"] for r in rows) == 0:
            s += " Its commanded |u| never exceeds u_max (u = u_max·tanh(·))."
        if paper in per:
            keys = ("outcome", "t_reach", "path_length")
            same = [
                x for x in test if (x, paper) in ideal and all(sat[x, paper][f] == ideal[x, paper][f] for f in keys)
            ]
            s += (f" The paper's gains on the saturating plant: reached {per[paper]['outcomes']['reached']}/{n}, "
                  f"outcome, t_reach and path as on the ideal plant in {len(same)}/{n} cases")  # fmt: skip
            clip = [x for x in test if sat[x, paper]["saturation_omega"] > 1]
            if len(same) == n:
                s += " (so the gains, not the plant, make the difference)."
            elif clip:
                s += f" (its commanded |ω| exceeds ω_max in {len(clip)}/{n} cases: the clipping changes the path)."
            else:
                s += "."
        L.append(s)
    if mpc and mpc in per0:
        same = [x for x in test if all(sat[x, mpc][f] == ideal[x, mpc][f]
                                       for f in ("outcome", "t_reach", "path_length", "min_clearance"))]  # fmt: skip
        s = (f"- **`{mpc}`** on the saturating plant: reached {per[mpc]['outcomes']['reached']}/{n} (ideal plant "
             f"{per0[mpc]['outcomes']['reached']}/{n}); outcome, t_reach, path and clearance as on the ideal plant in "
             f"{len(same)}/{n} cases")  # fmt: skip
        over = [x for x in test if sat[x, mpc]["saturation_omega"] > 1 or sat[x, mpc]["saturation_u"] > 1]
        if not over and len(same) == n:
            s += " (its input constraints keep the commanded u and ω within the limits: the clipping does nothing)."
        elif not over:
            fails = ", ".join(f"{x} {ideal[x, mpc]['failed_updates']}/{sat[x, mpc]['failed_updates']}"
                              for x in test if x not in same)  # fmt: skip
            s += (" (nothing was clipped: its commanded u and ω stay within the limits; failed updates in the other "
                  f"cases, ideal/saturating plant: {fails} — `[mpc] max_solve_time` is wall-clock)."
                  )  # fmt: skip
        else:
            s += f"; its commanded inputs exceed a limit in {', '.join(over)}."
        L.append(s)
    names = [k["name"] for k in sec["controllers"] if not k["name"].endswith("-paper")]
    spread_ = {(r["case"], r["controller"]): r for r in sec["spread"]}
    parts = []
    for name in names:
        rows = [spread_[x, name] for x in test]
        runs, ok = sum(r["seeds"] for r in rows), sum(r["reached"] for r in rows)
        newly = [f"{x} ({spread_[x, name]['reached']}/{spread_[x, name]['seeds']})" for x in test
                 if spread_[x, name]["reached"] and sat[x, name]["outcome"] != "reached"]  # fmt: skip
        lost = [f"{x} ({spread_[x, name]['reached']}/{spread_[x, name]['seeds']})" for x in test
                if sat[x, name]["outcome"] == "reached"
                and spread_[x, name]["reached"] < spread_[x, name]["seeds"]]  # fmt: skip
        txt = f"`{name}` reached in {ok}/{runs} runs"
        if newly:
            txt += f", also where it does not reach without noise: {', '.join(newly)}"
        if lost:
            txt += f"; missed seeds where it reached without noise: {', '.join(lost)}"
        cl = [r["min_clearance"]["min"] for r in rows if r["min_clearance"] is not None]
        free = [sat[x, name]["min_clearance"] for x in test if sat[x, name]["min_clearance"] is not None]
        if cl and free:
            txt += f"; smallest clearance {cell(min(cl))} m (without noise {cell(min(free))} m)"
        fails = sum(r["failed_updates"] or 0 for r in rows)
        if fails:
            txt += f"; {fails} failed MPC updates over all its runs"
        parts.append(txt)
    why = []
    if any(spread_[x, k]["reached"] and sat[x, k]["outcome"] != "reached" for x in test for k in names if k != mpc):
        why.append(WHY_NOISE_HELPS_A_LAW)
    if mpc in names:
        cl = [spread_[x, mpc]["min_clearance"]["min"] for x in test if spread_[x, mpc]["min_clearance"] is not None]
        free = [sat[x, mpc]["min_clearance"] for x in test if sat[x, mpc]["min_clearance"] is not None]
        if cl and free and min(cl) < min(free):
            why.append(WHY_NOISE_CLEARANCE_MPC)
    L.append(f"- **Noise and delay** ({plant_words(sec['noisy_plant'], obj['settings']['dt'])}; "
             f"{len(sec['seeds'])} seeds per case): " + "; ".join(parts) + "."
             + (" Why: " + "; ".join(why) + "." if why else ""))  # fmt: skip
    return L


def saturating_markdown(obj: dict) -> list[str]:
    """The lines of compare-random.md's section "Tuned, on a saturating plant" (:func:`run_saturating`)."""
    from wheelbot_cas.reporting.compare_tuned import plant_words

    sec, s = obj["saturating"], obj["settings"]
    per = sec["statistics"]["controllers"]
    grid = ", ".join(f"{k} ∈ {{{', '.join(f'{v:g}' for v in vs)}}}" for k, vs in sec["grid"].items())
    L = [
        "## Tuned, on a saturating plant",
        "",
        "The tables above run every controller on the paper's ideal plant. Here each at its best on a robot",
        "whose motors clip (`[plant] saturate = true`: u, ω clipped to u_max, ω_max before the unicycle; a law",
        "still computes its own values). Gains: per field law the grid",
        f"{grid} within its gain constraint (25) K1·u_max ≤ ω_max,",
        f"each point run on the {s['tuning']} tuning cases on the saturating plant; best = {sec['criterion']}",
        "(`tune`, as above; K1 now up to ω_max/u_max = 5, the largest (25) admits). Then the",
        f"{s['test']} test cases on the saturating plant: each law with these gains and with the paper's (batch",
        f"engine, the exits above) and `{sec['mpc']}` as it is. Wilson, McNemar and bootstrap as above.",
        "",
        *tuning_table(sec["tuning"]),
    ]
    L += ["", "What changed from the paper-gains table, and why:", "", *saturating_verdicts(obj), ""]
    L += [
        "### Success and t_reach on the saturating plant (test cases)",
        "",
        "| controller | gains | reached | rate | 95 % Wilson | stalled | collision | timeout | "
        "t_reach min / 25 % / median / 75 % / max [s] | min clearance [m] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k in sec["controllers"]:
        c, o = per[k["name"]], per[k["name"]]["outcomes"]
        gains = ", ".join(f"{g} = {v:g}" for g, v in k["gains"].items()) if k["gains"] else "—"
        t = [r["t_reach"] for r in sec["results"] if r["controller"] == k["name"] and r["outcome"] == "reached"]
        L.append(
            f"| `{k['name']}` | {gains} | {o['reached']}/{c['runs']} | {cell(c['success_rate'])} | "
            f"{cell(c['wilson_low'])} … {cell(c['wilson_high'])} | {o['stalled']} | {o['collision']} | "
            f"{o['timeout']} | "
            f"{_quartiles(t)} | {cell(c['min_clearance_min'])} |"
        )
    L += [
        "",
        "Saturation per controller over the test cases: the commanded peak max |input|/limit (what the controller",
        "asks for) and the applied one (after the clipping), and the fraction of the samples and the time with the",
        "commanded |input| above its limit (median / max over the cases).",
        "",
        "| controller | cmd u max | applied u max | u at bound | u time at bound [s] | cmd ω median / max | "
        "applied ω max | ω at bound | ω time at bound [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]

    def med_max(rows, key, fmt=cell):
        v = [r[key] for r in rows]
        return f"{fmt(_num(_median(v)))} / {fmt(max(v))}"

    for k in sec["controllers"]:
        rows = [r for r in sec["results"] if r["controller"] == k["name"]]
        L.append(
            f"| `{k['name']}` | {cell(max(r['saturation_u'] for r in rows))} | "
            f"{cell(max(r['saturation_u_applied'] for r in rows))} | {med_max(rows, 'u_at_bound', percent)} | "
            f"{med_max(rows, 'u_at_bound_time')} | {med_max(rows, 'saturation_omega')} | "
            f"{cell(max(r['saturation_omega_applied'] for r in rows))} | {med_max(rows, 'omega_at_bound', percent)} | "
            f"{med_max(rows, 'omega_at_bound_time')} |"
        )
    L += [
        "",
        "Paired per case (law − MPC, both on the saturating plant):",
        "",
        "| law | MPC | cases | both reached | law only | MPC only | McNemar p | mean Δt [s] | 95 % CI [s] | "
        "median Δt [s] | law faster |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in sec["statistics"]["paired"]:
        L.append(
            f"| `{p['law']}` | `{p['mpc']}` | {p['cases']} | {p['both_reached']} | {p['law_only']} | {p['mpc_only']} | "
            f"{cell(p['mcnemar_p'])} | {cell(p['t_reach_diff_mean'])} | {cell(p['t_reach_diff_low'])} … "
            f"{cell(p['t_reach_diff_high'])} | {cell(p['t_reach_diff_median'])} | {p['law_faster']} |"
        )
    n_seeds = len(sec["seeds"])
    L += [
        "",
        f"### With noise and delay ({plant_words(sec['noisy_plant'], s['dt'])})",
        "",
        f"The tuned gains and the MPC on the saturating plant plus an input delay and measurement noise, once per seed "
        f"({', '.join(str(x) for x in sec['seeds'])}) on every test case (every run in `saturating.noisy_results`).",
        "Per controller over all its runs, then per case min / median / max over the "
        f"{n_seeds} seeds (t_reach over the seeds that reached). The runs of one case share its geometry, so the "
        "rates are not of independent trials: no interval is given.",
        "",
        "| controller | runs | reached | stalled | collision | timeout | t_reach min / 25 % / median / 75 % / max [s] |"
        " min clearance [m] | cmd ω max | ω at bound max | failed updates |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in [k["name"] for k in sec["controllers"] if not k["name"].endswith("-paper")]:
        rows = [r for r in sec["noisy_results"] if r["controller"] == name]
        o = {x: sum(r["outcome"] == x for r in rows) for x in OUTCOMES.values()}
        cl = [r["min_clearance"] for r in rows if r["min_clearance"] is not None]
        fails = None if rows[0]["failed_updates"] is None else sum(r["failed_updates"] for r in rows)
        L.append(
            f"| `{name}` | {len(rows)} | {o['reached']} | {o['stalled']} | {o['collision']} | {o['timeout']} | "
            f"{_quartiles([r['t_reach'] for r in rows if r['outcome'] == 'reached'])} | "
            f"{cell(min(cl, default=None))} | {cell(max(r['saturation_omega'] for r in rows))} | "
            f"{percent(max(r['omega_at_bound'] for r in rows))} | {cell(fails)} |"
        )
    L += [
        "",
        "| case | controller | reached | t_reach [s] | min clearance [m] | cmd ω | ω at bound | u at bound | failed |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in sec["spread"]:
        frac = (
            "—"
            if r["omega_at_bound"] is None
            else " / ".join(percent(r["omega_at_bound"][x]) for x in ("min", "median", "max"))
        )
        ufrac = (
            "—"
            if r["u_at_bound"] is None
            else " / ".join(percent(r["u_at_bound"][x]) for x in ("min", "median", "max"))
        )
        L.append(
            f"| {r['case']} | `{r['controller']}` | {r['reached']}/{r['seeds']} | {min_median_max(r['t_reach'])} | "
            f"{min_median_max(r['min_clearance'])} | {min_median_max(r['saturation_omega'])} | {frac} | {ufrac} | "
            f"{cell(r['failed_updates'])} |"
        )
    L.append("")
    return L


def figure_random(obj: dict):
    """Success rates with their Wilson intervals, then box plots per controller over the test cases:
    t_reach and path length (reached runs), min clearance and saturation of u (all runs)."""
    import matplotlib.pyplot as plt

    names = [k["name"] for k in obj["controllers"]]
    panels = (
        ("t_reach", "t_reach [s] (reached runs)", True),
        ("path_length", "path length [m] (reached runs)", True),
        ("min_clearance", "min clearance [m] (all runs)", False),
        ("saturation_u", "max |u| / u_max (all runs)", False),
    )
    fig, axes = plt.subplots(len(panels) + 1, 1, figsize=(10, 13), constrained_layout=True, sharex=True)
    per = obj["statistics"]["controllers"]
    rate = np.array([per[k]["success_rate"] for k in names])
    low, high = (np.array([per[k][w] for k in names]) for w in ("wilson_low", "wilson_high"))
    x = np.arange(1, len(names) + 1)
    axes[0].bar(x, rate, color="tab:blue", alpha=0.6)
    axes[0].errorbar(x, rate, yerr=[rate - low, high - rate], fmt="none", ecolor="black", capsize=4)
    axes[0].set_ylim(0, 1.05)
    axes[0].set_ylabel("success rate\n(95 % Wilson interval)", fontsize=8)
    axes[0].grid(True, alpha=0.3)
    for ax, (key, label, reached_only) in zip(axes[1:], panels, strict=True):
        data = [
            [
                r[key]
                for r in obj["results"]
                if r["controller"] == k and r[key] is not None and (r["outcome"] == "reached" or not reached_only)
            ]
            for k in names
        ]
        ax.boxplot([d if d else [math.nan] for d in data], showfliers=True)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xticks(range(1, len(names) + 1), names, rotation=30, ha="right", fontsize=8)
    s = obj["settings"]
    fig.suptitle(f"random suite: {s['test']} test cases (seed {s['seed']})", fontsize=10)
    return fig


#: The chunk store of the random suite, under the output folder (kept after success: a rerun reuses it).
STORE = ".compare-random.chunks"


def write_random(out: Path, progress: Callable[[str], None] | None = None, *, cases: int = DEFAULT_CASES,
                 seed: int = DEFAULT_SEED, mpc=MPC_VARIANTS, bars: bool = True, dask: str | None = None,
                 store: bool = True) -> list[Path]:  # fmt: skip
    """Run the random suite and write :data:`FILES` under ``out`` in one atomic commit.

    ``dask``: ``local[:N]`` or a scheduler address (:func:`~wheelbot_cas.sim.ensembles.runner.dask_client`):
    the runs go to its workers, with the same results. ``store``: keep finished runs in ``out/``:data:`STORE`
    as they finish, and reuse them (a rerun after a kill loses only the runs in flight; delete the folder
    to start over).

    Raises :class:`~wheelbot_cas.config.scenario.ScenarioError` (``--cases``, ``--seed``, ``--mpc``, ``--out``,
    ``--dask``, ``mpc.qp_interface``) before any run and before anything is written, on bad settings, an
    unreachable scheduler, or an RTI whose direct HPIPM call does not build here
    (:func:`~wheelbot_cas.reporting.compare.require_direct_hpipm`).
    """
    import matplotlib.pyplot as plt

    if isinstance(cases, bool) or not isinstance(cases, int) or not 3 <= cases <= MAX_CASES:
        raise ScenarioError("--cases", f"must be an integer in 3 … {MAX_CASES} (a third tunes), got {cases!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise ScenarioError("--seed", f"must be an integer in 0 … 2**63 - 1, got {seed!r}")
    mpc = tuple(mpc)
    unknown = [m for m in mpc if m not in MPC_NAMES]
    if not mpc or unknown or len(set(mpc)) != len(mpc):
        raise ScenarioError("--mpc", f"must name distinct MPC controllers of {', '.join(MPC_NAMES)}; got {list(mpc)}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ScenarioError("--out", f"must be a folder, but {out} is a file", None)
    require_direct_hpipm([k for k in CONTROLLERS if k.name in mpc])  # the RTI's pinned direct call builds here
    client = None
    if dask is not None:
        from wheelbot_cas.sim.ensembles.runner import close_client, dask_client

        client = dask_client(dask)
    try:
        obj = run_random(cases, seed, mpc, progress, bars, client=client, store=out / STORE if store else None)
    finally:
        if client is not None:
            close_client(client)
    fig = figure_random(obj)
    try:
        with AtomicWriter() as w:
            w.json(out / FILES[0], obj)
            w.text(out / FILES[1], random_markdown(obj))
            w.call(out / FILES[2], lambda p: fig.savefig(p, dpi=90, format="png"))
    finally:
        plt.close(fig)
    return [out / f for f in FILES]


def write_comparison(out: Path, progress: Callable[[str], None] | None = None, *, suite: str = "named",
                     cases: int | None = None, seed: int | None = None, mpc: tuple[str, ...] | None = None,
                     bars: bool = True, dask: str | None = None) -> list[Path]:  # fmt: skip
    """``wheelbot-cas compare``: the named suite (:func:`~wheelbot_cas.reporting.compare.write_compare`, with
    the section "tuned, on a saturating plant" of :func:`run_tuned`) or, with ``suite="random"``, this
    module's (:func:`write_random`).

    Raises :class:`~wheelbot_cas.config.scenario.ScenarioError` on ``--cases``/``--seed`` given
    with the named suite (they would be ignored), before any work.
    """
    from wheelbot_cas.reporting.compare import write_compare

    if suite == "random":
        return write_random(
            out,
            progress,
            cases=DEFAULT_CASES if cases is None else cases,
            seed=DEFAULT_SEED if seed is None else seed,
            mpc=MPC_VARIANTS if mpc is None else mpc,
            bars=bars,
            dask=dask,
        )
    if suite != "named":
        raise ScenarioError("--suite", f"must be 'named' or 'random', got {suite!r}")
    for option, value in (("--cases", cases), ("--seed", seed), ("--mpc", mpc), ("--dask", dask)):
        if value is not None:
            why = "runs in this process" if option == "--dask" else "has its 8 fixed cases"
            raise ScenarioError(option, f"applies to --suite random only (the named suite {why})")
    return write_compare(out, progress, section=run_tuned)
