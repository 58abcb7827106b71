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
* writes ``compare-random.json`` (cases, tuning, per-run results, statistics),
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
from wheelbot_cas.reporting.compare import CONTROLLERS, Case, Controller, round_significant, scenario_data, table1

SCHEMA = "wheelbot-cas/compare-random/1"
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


def _scenario(case: Case, law: str, gains: dict | None = None, mpc: dict | None = None):
    ctrl = Controller(law, law, law, mpc or {})
    data = scenario_data(case, ctrl)
    if gains is not None:
        data["gains"] = dict(gains)
    return parse_scenario(data)


def grid_points(law: str) -> list[dict]:
    """The points of :data:`GRID` that satisfy the law's gain constraints (checked by the scenario)."""
    probe = random_cases(1, 0)[0]
    points = []
    for k1 in GRID["K1"]:
        for ks in GRID["Ks"]:
            try:
                _scenario(probe, law, {"K1": k1, "Ks": ks})
            except ScenarioError:
                continue
            points.append({"K1": k1, "Ks": ks})
    return points


def _run_laws(jobs: list[tuple[Case, str, dict]], progress: bool, label: str) -> list[dict]:
    """Each (case, law, gains) once on the batch engine (stall exit on); one row of raw metrics each."""
    from wheelbot_cas.sim.ensembles.basin import stall_settings
    from wheelbot_cas.sim.ensembles.runner import Block, run_ensemble

    scenarios = [_scenario(c, law, g) for c, law, g in jobs]
    blocks = [Block(s, np.array([s.start], dtype=float)) for s in scenarios]
    c_min = min(s.gains["K1"] for s in scenarios) * table1()["robot"]["u_max"]
    run = run_ensemble(blocks, stall=stall_settings(scenarios[0], c=c_min), chunk_size=1, progress=progress, kind=label)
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


def tune(tuning: tuple[Case, ...], progress: bool = True) -> dict[str, dict]:
    """Per law the best grid point on the tuning cases: most reached, then smallest median t_reach."""
    out = {}
    for law in LAWS:
        points = grid_points(law)
        rows = _run_laws([(c, law, p) for p in points for c in tuning], progress, f"tune {law}")
        scored = []
        for j in range(len(points)):
            mine = rows[j * len(tuning) : (j + 1) * len(tuning)]
            t = [r["t_reach"] for r in mine if r["outcome"] == "reached"]
            scored.append((-len(t), float(np.median(t)) if t else math.inf, j))
        n_reached, med, j = min(scored)
        out[law] = {**points[j], "reached": -n_reached, "of": len(tuning), "median_t_reach": _num(med)}
    return out


def _mpc_row(case: Case, name: str) -> dict:
    from wheelbot_cas.simulation import simulate

    ctrl = next(k for k in CONTROLLERS if k.name == name)
    r = simulate(_scenario(case, "mpc", mpc=ctrl.mpc))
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


def run_random(
    n: int = DEFAULT_CASES, seed: int = DEFAULT_SEED, mpc=MPC_VARIANTS, progress=None, bars: bool = True
) -> dict:
    """Run the random suite; returns the ``compare-random.json`` object (see the module docstring)."""
    say = progress or (lambda _m: None)
    cases = random_cases(n, seed)
    tuning, test = split(cases)
    t0 = time.perf_counter()
    tuned = tune(tuning, bars)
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
    rows = _run_laws([j[:3] for j in jobs], bars, "test laws")
    results += [{"case": j[0].name, "controller": j[3], **r} for j, r in zip(jobs, rows, strict=True)]
    say(f"  compare --suite random: {len(jobs)} law runs in {time.perf_counter() - t0:.1f} s")
    bar = _bar(len(mpc) * len(test), "test mpc", bars)
    t0 = time.perf_counter()
    for name in mpc:
        ctrl = next(k for k in CONTROLLERS if k.name == name)
        controllers.append({"name": name, "law": "mpc", "gains": None, "mpc": dict(ctrl.mpc)})
        for c in test:
            t1 = time.perf_counter()
            results.append({"case": c.name, "controller": name, **_mpc_row(c, name)})
            if bar is not None:
                bar.update(1)
            else:
                say(f"  compare --suite random: {c.name} / {name} ({time.perf_counter() - t1:.1f} s)")
    if bar is not None:
        bar.close()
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
    validate_random(obj)
    return obj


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
    keys = ("schema", "settings", "cases", "tuning", "controllers", "results", "statistics")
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


# ---------------------------------------------------------------------------
# files
def _fmt(v):
    return "—" if v is None else (str(v) if isinstance(v, int) else f"{v:.4g}")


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
                f"t_reach(law) − t_reach(MPC) = {_fmt(p['t_reach_diff_mean'])} s on average over the "
                f"{p['both_reached']} cases both reached (95 % CI {_fmt(p['t_reach_diff_low'])} … "
                f"{_fmt(p['t_reach_diff_high'])} s; the law faster in {p['law_faster']})"
                if p["both_reached"]
                else "no case both reached"
            )
            L.append(
                f"- `{p['law']}` vs `{p['mpc']}`: reached {per[p['law']]['success_rate']:.0%} vs "
                f"{per[p['mpc']]['success_rate']:.0%} of {p['cases']}; only the law {p['law_only']}, only the MPC "
                f"{p['mpc_only']} (McNemar exact p = {_fmt(p['mcnemar_p'])}); {diff}."
            )
    failed = [r for r in obj["results"] if r["failed_updates"] and r["outcome"] != "reached"]
    if failed:
        L.append(
            f"- {len(failed)} MPC run(s) that did not reach had failed solves ("
            + ", ".join(f"{r['case']}: {r['failed_updates']}" for r in failed)
            + " failed updates). A failed solve applies the shifted previous plan, and v = 0 when none is left, "
            "so a run whose every update fails does not move; `[mpc] max_solve_time` (wall clock) also counts a "
            "slow solve as failed."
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
            f"| `{k['name']}` | {gains} | {o['reached']}/{c['runs']} | {_fmt(c['success_rate'])} | "
            f"{_fmt(c['wilson_low'])} … {_fmt(c['wilson_high'])} | {o['stalled']} | {o['collision']} | "
            f"{o['timeout']} | {o['non-finite']} | {_fmt(c['t_reach_median'])} | {_fmt(c['path_length_median'])} | "
            f"{_fmt(c['min_clearance_min'])} | {_fmt(c['saturation_u_median'])} | "
            f"{_fmt(c['runs_with_failed_updates'])} |"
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
            f"{_fmt(p['mcnemar_p'])} | {_fmt(p['t_reach_diff_mean'])} | {_fmt(p['t_reach_diff_low'])} … "
            f"{_fmt(p['t_reach_diff_high'])} | {_fmt(p['t_reach_diff_median'])} | {p['law_faster']} |"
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
        L.append(f"| `{law}` | {t['K1']:g} | {t['Ks']:g} | {t['reached']}/{t['of']} | {_fmt(t['median_t_reach'])} |")
    L += ["", "Distributions: [compare-random.png](compare-random.png) (box plots over the test cases).", ""]
    return "\n".join(L)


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


def write_random(out: Path, progress: Callable[[str], None] | None = None, *, cases: int = DEFAULT_CASES,
                 seed: int = DEFAULT_SEED, mpc=MPC_VARIANTS, bars: bool = True) -> list[Path]:  # fmt: skip
    """Run the random suite and write :data:`FILES` under ``out`` in one atomic commit.

    Raises :class:`~wheelbot_cas.config.scenario.ScenarioError` (``--cases``, ``--seed``, ``--out``)
    before any run on bad settings.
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
    obj = run_random(cases, seed, mpc, progress, bars)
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
                     bars: bool = True) -> list[Path]:  # fmt: skip
    """``wheelbot-cas compare``: the named suite (:func:`~wheelbot_cas.reporting.compare.write_compare`)
    or, with ``suite="random"``, this module's (:func:`write_random`).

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
        )
    if suite != "named":
        raise ScenarioError("--suite", f"must be 'named' or 'random', got {suite!r}")
    for option, value in (("--cases", cases), ("--seed", seed), ("--mpc", mpc)):
        if value is not None:
            raise ScenarioError(option, "applies to --suite random only (the named suite has its 8 fixed cases)")
    return write_compare(out, progress)
