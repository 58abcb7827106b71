"""Comparison suite: the paper's BLF law (22) vs its predecessors vs the NMPC.

``wheelbot-cas compare [--out DIR]`` simulates every case of :data:`CASES` with every
controller of :data:`CONTROLLERS` and writes, under ``DIR`` (default ``reports/``):

* ``compare.md`` and ``compare.json`` — closed-loop metrics only, rounded to
  :data:`SIGNIFICANT` significant digits; deterministic, byte-compared by the tests;
* ``compare-timings.md`` and ``compare-timings.json`` — CPU time per control update,
  solver iterations and status counts, and the solve-time benchmark; machine dependent,
  checked by schema only (:func:`validate_timings`);
* ``compare-figures/<case>.png`` — overlaid paths and inputs with their bounds (a folder of
  their own: ``figures/`` belongs to the reproduction report).

Every controller runs on the same geometry (start, target, obstacles), input limits,
sample grid and t_final; each case is a scenario dict validated by
:func:`wheelbot_cas.config.scenario.parse_scenario`, so nothing here bypasses the schema.
"""

from __future__ import annotations

import functools
import math
import os
import platform
import time
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter
from wheelbot_cas.config.mpc_settings import TERMINALS
from wheelbot_cas.config.mpc_solvers import NLP_FUNCTIONS, SOLVER_RECORDS
from wheelbot_cas.config.scenario import ScenarioError, parse_scenario, resolve_scenario
from wheelbot_cas.reporting.cells import cell
from wheelbot_cas.sim.result import SimulationResult, total_variation
from wheelbot_cas.simulation import simulate

SCHEMA = "wheelbot-cas/compare/2"
TIMINGS_SCHEMA = "wheelbot-cas/compare-timings/2"
#: Folder (under the output folder) of the comparison figures.
FIGURES = "compare-figures"
#: Significant digits of the numbers in the byte-compared files.
SIGNIFICANT = 4
#: Magnitudes below this are written as 0 (round-off such as a TV ω of 1e-14 on a straight path).
TINY = 1e-9


@functools.cache
def _bundled(name: str) -> dict:
    with open(resolve_scenario(name), "rb") as fh:
        return tomllib.load(fh)


@functools.cache
def table1() -> dict:
    """Table 1 of the paper and our choices for what it leaves open (robot, sim, gains, field per law).

    Read from the bundled scenario files (one source: the files document every choice in their
    descriptions), on first use, not at import.
    """
    fig10 = _bundled("fig10-avoidance")
    return {
        "robot": dict(fig10["robot"]),
        "sim": dict(fig10["sim"]),
        "gains": dict(fig10["gains"]),
        "fields": {
            "avoidance": dict(fig10["field"]),
            "gaussian": dict(_bundled("fig10-gaussian")["field"]),
            "apf": dict(_bundled("fig13-apf")["field"]),
            "mpc": dict(fig10["field"]),
        },
    }


@dataclass(frozen=True)
class Case:
    """Geometry of one comparison case: start (x, y, ψ), target, obstacle centres."""

    name: str
    description: str
    start: tuple[float, float, float]
    target: tuple[float, float] = (0.0, 0.0)
    obstacles: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Controller:
    """A controller of the suite: a law of :mod:`wheelbot_cas.graph.laws`, or the MPC with a table."""

    name: str
    law: str
    description: str
    mpc: dict = field(default_factory=dict)


_DIAG = -3 * math.pi / 4  # heading from (10, 10) straight at the origin
CASES = (
    Case(
        "fig10",
        "Figs. 10 and 13: one obstacle at (4, 4) near the start-target diagonal",
        (10.0, 10.0, 0.0),
        obstacles=((4.0, 4.0),),
    ),
    Case("fig11", "Fig. 11: one obstacle at (8, 8), close to the start", (10.0, 10.0, 0.0), obstacles=((8.0, 8.0),)),
    Case("fig12", "Fig. 12: obstacles at (3, 3) and (8, 8)", (10.0, 10.0, 0.0), obstacles=((3.0, 3.0), (8.0, 8.0))),
    Case(
        "on-line",
        "obstacle exactly on the start-target line at (5, 5), heading aligned with the target",
        (10.0, 10.0, _DIAG),
        obstacles=((5.0, 5.0),),
    ),
    Case(
        "narrow-gap",
        "two obstacles at (4, 6) and (6, 4): a 0.83 m gap between their chi_b circles on the line",
        (10.0, 10.0, _DIAG),
        obstacles=((4.0, 6.0), (6.0, 4.0)),
    ),
    Case(
        "distant",
        "one obstacle at (8, 2), 4.2 m off the line (outside chi_a)",
        (10.0, 10.0, 0.0),
        obstacles=((8.0, 2.0),),
    ),
    Case(
        "facing-away",
        "start heading straight away from the target (psi = pi/4), Fig. 10's obstacle at (4, 4) on the line",
        (10.0, 10.0, math.pi / 4),
        obstacles=((4.0, 4.0),),
    ),
    Case(
        "target-near",
        "target 1.7 m from an obstacle at (1.2, 1.2), inside its chi_a",
        (10.0, 10.0, 0.0),
        obstacles=((1.2, 1.2),),
    ),
)

#: How the MPC controllers of the suite describe their terminal cost (one per ``[mpc] terminal``).
TERMINAL_LABELS = {"quadratic": "quadratic terminal cost", "blf": "BLF (21) terminal cost"}

#: ``[mpc]`` keys the suite sets for the RTI controllers beyond the defaults. ``qp_interface = "direct"``: the
#: default ``"auto"`` runs the conic where no C compiler builds the direct call, and the conic's round-off moved 10
#: of the 16 RTI rows (session 10) — the committed compare would then change with the machine. Named, a machine (or
#: a Dask worker of the random suite) without a compiler is refused before any run (:func:`require_direct_hpipm`).
PINNED_RTI = {"qp_interface": "direct"}

#: The laws of the suite, then the MPC with every solver of the registry and every terminal cost.
CONTROLLERS = (
    Controller("avoidance", "avoidance", "the paper's law (22)-(24) on the BLF (21)"),
    Controller("apf", "apf", "(22)'s structure on the classic APF (6)+(7)"),
    Controller("gaussian", "gaussian", "(22) on the hard-switched Gaussian (18)"),
    *(
        Controller(
            f"mpc-{r.name}-{terminal}",
            "mpc",
            f"NMPC, {r.label}, {TERMINAL_LABELS[terminal]}",
            {"solver": r.name, "terminal": terminal, **(PINNED_RTI if r.kind == "rti" else {})},
        )
        for r in SOLVER_RECORDS.values()
        for terminal in TERMINALS
    ),
)


def scenario_data(case: Case, ctrl: Controller, t_final: float | None = None) -> dict:
    """The scenario dict (TOML layout) of ``ctrl`` on ``case``."""
    data = {
        "name": f"{case.name}--{ctrl.name}",
        "description": f"{case.description}; {ctrl.description}",
        "law": ctrl.law,
        "robot": dict(table1()["robot"]),
        "start": dict(zip(("x", "y", "psi"), case.start, strict=True)),
        "target": dict(zip(("x", "y"), case.target, strict=True)),
        "field": dict(table1()["fields"][ctrl.law]),
        "obstacles": [{"x": x, "y": y} for x, y in case.obstacles],
        "sim": {**table1()["sim"], **({"t_final": t_final} if t_final else {})},
    }
    if ctrl.law == "mpc":
        data["mpc"] = dict(ctrl.mpc)
    else:
        data["gains"] = dict(table1()["gains"])
    return data


# ---------------------------------------------------------------------------
# metrics
def round_significant(x):
    """Round to :data:`SIGNIFICANT` significant digits (None, bool and int unchanged)."""
    if x is None or isinstance(x, bool | int):
        return x
    x = float(x)
    if abs(x) < TINY:
        return 0.0
    if not math.isfinite(x):
        return x
    return float(f"{x:.{SIGNIFICANT}g}")


#: Keys of one entry of ``compare.json``'s ``results`` (documented in the README).
RESULT_KEYS = (
    "case",
    "controller",
    "reached",
    "t_reach",
    "final_distance",
    "path_length",
    "min_clearance",
    "saturation_u",
    "saturation_omega",
    "tv_u",
    "tv_omega",
    "failed_updates",
)
#: Keys of one entry of ``compare-timings.json``'s ``results``.
TIMING_KEYS = (
    "case",
    "controller",
    "updates",
    "time_first",
    "time_median",
    "time_p95",
    "time_p99",
    "time_max",
    "deadline",
    "deadline_misses",
    "feedback_median",
    "iterations_median",
    "iterations_total",
    "status_counts",
)


def result_metrics(case: Case, ctrl: Controller, r: SimulationResult) -> dict:
    """One ``results`` entry (:data:`RESULT_KEYS`): deterministic closed-loop numbers, rounded."""
    m, tr, rob = r.metrics, r.trajectory, r.scenario.robot
    return {
        "case": case.name,
        "controller": ctrl.name,
        "reached": m["reached"],
        "t_reach": round_significant(m["t_reach"]),
        "final_distance": round_significant(m["final_distance"]),
        "path_length": round_significant(m["path_length"]),
        "min_clearance": round_significant(m["min_clearance"]),
        "saturation_u": round_significant(np.max(np.abs(tr.u)) / rob.u_max),
        "saturation_omega": round_significant(np.max(np.abs(tr.omega)) / rob.omega_max),
        "tv_u": round_significant(total_variation(tr.u)),
        "tv_omega": round_significant(total_variation(tr.omega)),
        "failed_updates": m.get("failed_updates"),
    }


def _law_timing(r: SimulationResult, samples: int = 200) -> np.ndarray:
    """Wall-clock seconds of single positional calls of the law Function at states along the path.

    The parameters are converted to ``casadi.DM`` once, as a controller would hold them.
    """
    import casadi as ca

    from wheelbot_cas.sim.problem import build_problem

    problem = build_problem(r.scenario)
    law = problem.law
    names = law.name_in()
    fixed = {n: ca.DM(problem.params[n]) for n in names if n in problem.params}
    idx = np.linspace(0, r.trajectory.t.size - 1, samples).astype(int)
    times = np.empty(samples)
    for j, i in enumerate(idx):
        q = ca.DM([r.trajectory.x[i], r.trajectory.y[i], r.trajectory.psi[i]])
        args = [q if n == "q" else fixed[n] for n in names]
        t0 = time.perf_counter()
        law(*args)
        times[j] = time.perf_counter() - t0
    return times


def tail_latency(times: np.ndarray, deadline: float | None, feedback: np.ndarray | None = None) -> dict:
    """First (cold) time apart, then median, p95, p99, max over the others, and deadline misses [s].

    ``deadline_misses`` counts the updates after the first whose time exceeded ``deadline``
    (``None``: no deadline, no count); ``feedback_median`` is the median of ``feedback``
    (the part of an update after the state was known) over the same updates.
    """
    times = np.asarray(times, float)
    rest = times[1:] if times.size > 1 else times
    fb = None if feedback is None else np.asarray(feedback, float)
    fb = None if fb is None else (fb[1:] if fb.size > 1 else fb)
    return {
        "time_first": float(times[0]),
        "time_median": float(np.median(rest)),
        "time_p95": float(np.percentile(rest, 95)),
        "time_p99": float(np.percentile(rest, 99)),
        "time_max": float(np.max(rest)),
        "deadline": deadline,
        "deadline_misses": None if deadline is None else int(np.count_nonzero(rest > deadline)),
        "feedback_median": None if fb is None else float(np.median(fb)),
    }


def timing_metrics(case: Case, ctrl: Controller, r: SimulationResult) -> dict:
    """One ``compare-timings.json`` entry (:data:`TIMING_KEYS`): per-update wall-clock time [s]."""
    if ctrl.law == "mpc":
        times, m, s = r.log.solve_time, r.metrics, r.scenario.mpc
        iters = {"iterations_median": m["iterations_median"], "iterations_total": m["iterations_total"]}
        counts = m["status_counts"]
        tails = tail_latency(times, s.deadline * s.Ts, r.log.feedback_time)
    else:
        times = _law_timing(r)
        iters, counts = {"iterations_median": None, "iterations_total": None}, None
        tails = tail_latency(times, None)
    return {
        "case": case.name,
        "controller": ctrl.name,
        "updates": int(times.size),
        **tails,
        **iters,
        "status_counts": counts,
    }


# ---------------------------------------------------------------------------
# schema
def _fail(where: str, what: str):
    raise ValueError(f"{where}: {what}")


def _check_entry(entry, keys, where):
    if not isinstance(entry, dict):
        _fail(where, "must be an object")
    if tuple(entry) != keys:
        _fail(where, f"keys must be {list(keys)}, got {list(entry)}")


def _num_or_null(v, where, *, nonneg=True):
    if v is None:
        return
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or (nonneg and v < 0):
        _fail(where, f"must be a finite number{' >= 0' if nonneg else ''} or null, got {v!r}")


def _number(v, where):
    """A finite number >= 0 (:func:`_num_or_null` without null)."""
    _num_or_null(v, where)
    if v is None:
        _fail(where, "must be a number")


def validate_compare(obj: dict) -> None:
    """Check ``compare.json`` against its schema (README, "Comparison outputs"); raises ValueError."""
    if not isinstance(obj, dict) or obj.get("schema") != SCHEMA:
        _fail("compare.json", f"schema must be {SCHEMA!r}")
    _check_entry(obj, ("schema", "sim", "robot", "cases", "controllers", "results", "tuned"), "compare.json")
    names_c = [c["name"] for c in obj["cases"]]
    names_k = [k["name"] for k in obj["controllers"]]
    for c in obj["cases"]:
        _check_entry(c, ("name", "description", "start", "target", "obstacles"), f"cases[{c.get('name')}]")
    for k in obj["controllers"]:
        _check_entry(k, ("name", "law", "description", "mpc", "qp_interface"), f"controllers[{k.get('name')}]")
        rti = k["law"] == "mpc" and isinstance(k["mpc"], dict) and k["mpc"].get("solver") == "rti"
        if k["qp_interface"] not in (("direct", "casadi") if rti else (None,)):
            _fail(
                f"controllers[{k.get('name')}].qp_interface",
                "must be the interface the RTI ran (direct or casadi), null for a law or an NLP solver",
            )
    pairs = [(r.get("case"), r.get("controller")) for r in obj["results"]]
    if sorted(pairs) != sorted((c, k) for c in names_c for k in names_k):
        _fail("compare.json results", "must hold exactly one entry per case x controller")
    for r in obj["results"]:
        where = f"results[{r.get('case')}, {r.get('controller')}]"
        _check_entry(r, RESULT_KEYS, where)
        if not isinstance(r["reached"], bool):
            _fail(where + ".reached", "must be true or false")
        if r["reached"] != (r["t_reach"] is not None):
            _fail(where + ".t_reach", "must be a number exactly when reached is true")
        for key in RESULT_KEYS[3:-1]:
            _num_or_null(r[key], f"{where}.{key}")
        fu = r["failed_updates"]
        if fu is not None and (isinstance(fu, bool) or not isinstance(fu, int) or fu < 0):
            _fail(where + ".failed_updates", "must be an integer >= 0 or null")
    if obj["tuned"] is not None:
        from wheelbot_cas.reporting.compare_tuned import validate_tuned

        validate_tuned(obj["tuned"], names_c)


def validate_timings(obj: dict) -> None:
    """Check ``compare-timings.json`` against its schema; raises ValueError."""
    if not isinstance(obj, dict) or obj.get("schema") != TIMINGS_SCHEMA:
        _fail("compare-timings.json", f"schema must be {TIMINGS_SCHEMA!r}")
    _check_entry(obj, ("schema", "machine", "results", "benchmark"), "compare-timings.json")
    for r in obj["results"]:
        where = f"timings[{r.get('case')}, {r.get('controller')}]"
        _check_entry(r, TIMING_KEYS, where)
        if not isinstance(r["updates"], int) or r["updates"] < 1:
            _fail(where + ".updates", "must be an integer >= 1")
        for key in ("time_first", "time_median", "time_p95", "time_p99", "time_max"):
            _number(r[key], f"{where}.{key}")
        if not r["time_median"] <= r["time_p95"] <= r["time_p99"] <= r["time_max"]:
            _fail(where, "must have time_median <= time_p95 <= time_p99 <= time_max")
        _num_or_null(r["deadline"], where + ".deadline")
        _num_or_null(r["feedback_median"], where + ".feedback_median")
        dm = r["deadline_misses"]
        if (dm is None) != (r["deadline"] is None) or (dm is not None and (not isinstance(dm, int) or dm < 0)):
            _fail(where + ".deadline_misses", "must be an integer >= 0 exactly when deadline is a number")
        _num_or_null(r["iterations_median"], where + ".iterations_median")
        sc = r["status_counts"]
        if sc is not None:
            if not isinstance(sc, dict) or not all(isinstance(v, int) and v >= 0 for v in sc.values()):
                _fail(where + ".status_counts", "must map status strings to counts >= 0, or be null")
            if sum(sc.values()) != r["updates"]:
                _fail(where + ".status_counts", "counts must add up to updates")
    for b in obj["benchmark"]:
        _check_entry(b, BENCH_KEYS, "benchmark")
        split = ("time_solver_median", "time_functions_median", "time_linsol_median")
        cpu = ("cpu_median", "cpu_p95", "cpu_p99", "cpu_max", "iterations_p95")
        for key in ("time_first", "time_median", "time_p95", "time_p99", "time_max", "feedback_median", *split, *cpu):
            _num_or_null(b[key], f"benchmark.{key}")
        if not b["cpu_median"] <= b["cpu_p95"] <= b["cpu_p99"] <= b["cpu_max"]:
            _fail("benchmark", "must have cpu_median <= cpu_p95 <= cpu_p99 <= cpu_max")
        for key in ("iterations_max", "sqp_iterations_max"):
            if b[key] is not None and (not isinstance(b[key], int) or b[key] < 0):
                _fail(f"benchmark.{key}", "must be an integer >= 0 or null")
        for key in ("round_medians", "feedback_round_medians"):
            if not isinstance(b[key], list) or not b[key]:
                _fail(f"benchmark.{key}", f"must be a non-empty list of numbers (one per round), got {b[key]!r}")
            for i, v in enumerate(b[key]):
                _number(v, f"benchmark.{key}[{i}]")
        if len(b["feedback_round_medians"]) != len(b["round_medians"]):
            _fail("benchmark.feedback_round_medians", "must have one entry per round, as round_medians")
        if b["functions"] not in ("c", "vm"):
            _fail("benchmark.functions", f"must be 'c' or 'vm', got {b['functions']!r}")


# ---------------------------------------------------------------------------
# benchmark
#: Benchmark variants, side by side: (name, [mpc] overrides), each solver's of its record.
BENCH_VARIANTS = tuple(
    (f"{r.name} {label}", {"solver": r.name, **overrides})
    for r in SOLVER_RECORDS.values()
    for label, overrides in r.bench_variants
)
#: Targets of issue 5 for the median solve time at N = 40 with two obstacles [s], of the records.
BENCH_TARGETS = {r.name: r.bench_target for r in SOLVER_RECORDS.values()}


#: Keys of one entry of ``compare-timings.json``'s ``benchmark``.
BENCH_KEYS = (
    "variant",
    "solver",
    "N",
    "obstacles",
    "solves",
    "failed",
    "iterations_median",
    "time_first",
    "time_median",
    "time_p95",
    "time_p99",
    "time_max",
    "deadline",
    "deadline_misses",
    "feedback_median",
    "feedback_p99",
    "cpu_median",
    "cpu_p95",
    "cpu_p99",
    "cpu_max",
    "iterations_p95",
    "iterations_max",
    "sqp_iterations_max",
    "functions",
    "time_solver_median",
    "time_functions_median",
    "time_linsol_median",
    "target",
    "load",
    "round_medians",
    "feedback_round_medians",
)


#: Rounds of the benchmark: every variant once per round, the rounds one after another, so that a
#: change of the machine's load (2 cores shared) reaches every variant alike.
BENCH_ROUNDS = 3


def benchmark(variants=BENCH_VARIANTS, N: int = 40, solves: int = 100, rounds: int = BENCH_ROUNDS) -> list[dict]:
    """Solve time of the OCP at N intervals with two obstacles (Fig. 12), variants side by side.

    Each variant runs the closed loop from the start of Fig. 12 for ``solves`` updates
    (the approach phase, where the plan changes most), once in each of ``rounds`` rounds (all
    variants per round, in turn); its entry pools the rounds' updates (the first, cold, update
    of the first round reported apart, the other rounds' cold updates left out), and
    ``round_medians`` / ``feedback_round_medians`` give each round's own medians (over its warm updates): the host's
    speed drifts between rounds by more than the targets' margins (session 15: ×2 within minutes, in CPU time as in
    wall time), which a pooled median alone hides. Besides the
    wall time of the solve call, each entry splits it (medians over the solves, from the solver's
    ``stats()``): ``time_solver_median`` inside the solver, ``time_functions_median`` in the NLP
    functions (:data:`NLP_FUNCTIONS`), ``time_linsol_median`` in fatrop's search direction (its
    linear algebra; ``null`` for IPOPT, whose stats do not report it).
    """
    from wheelbot_cas.mpc.closed_loop import simulate_mpc
    from wheelbot_cas.mpc.controller import MPCController

    class Recording(MPCController):
        def solve(self, *args, **kwargs):
            out = super().solve(*args, **kwargs)
            self.stats.append(self.last_stats)
            return out

        def update(self, q, v_prev):
            self.last_sqp_iterations = 1  # an NLP solve (or the RTI's cold one) counts as one
            c0 = time.process_time()
            out = super().update(q, v_prev)
            self.cpu.append(time.process_time() - c0)
            self.sqp.append(self.last_sqp_iterations)
            return out

    def median(values):
        values = [v for v in values if v is not None]
        return float(np.median(values)) if len(values) else None

    case = CASES[2]
    runs: dict[str, list] = {name: [] for name, _ in variants}
    loads: dict[str, list] = {}
    for _ in range(rounds):
        for name, overrides in variants:
            ctrl = Controller("bench", "mpc", "benchmark", {"N": N, **overrides})
            data = scenario_data(case, ctrl)
            data["sim"]["t_final"] = solves * parse_scenario(data).mpc.Ts
            sc = parse_scenario(data)
            rec = Recording(sc)
            rec.stats, rec.cpu, rec.sqp = [], [], []
            runs[name].append((sc, rec, simulate_mpc(sc, controller=rec)))
            loads[name] = list(os.getloadavg())
    out = []
    for name, _ in variants:
        sc, rec, first = runs[name][0]
        logs = [r.log for _, _, r in runs[name]]
        t = np.concatenate([first.log.solve_time] + [log.solve_time[1:] for log in logs[1:]])
        fb_all = np.concatenate([first.log.feedback_time] + [log.feedback_time[1:] for log in logs[1:]])
        fb = fb_all[1:]
        st = [rec_k.nlp.record.read(x) for _, rec_k, _ in runs[name] for x in rec_k.stats]
        its = np.concatenate([log.iterations for log in logs])
        # process CPU time of every update (the same updates as t): load from other processes does
        # not enter it as it enters the wall time (preemption), so its tail is the algorithm's
        cpu = np.concatenate([runs[name][0][1].cpu] + [r_k.cpu[1:] for _, r_k, _ in runs[name][1:]])[1:]
        warm_its = np.concatenate([log.iterations[1:] for log in logs])
        warm_its = warm_its[warm_its >= 0]
        sqp = np.concatenate([r_k.sqp[1:] for _, r_k, _ in runs[name]])
        out.append(
            {
                "variant": name,
                "solver": sc.mpc.solver,
                "N": N,
                "obstacles": len(case.obstacles),
                "solves": int(t.size),
                "failed": int(sum(r.metrics["failed_updates"] for _, _, r in runs[name])),
                "iterations_median": float(np.median(its[its >= 0])) if np.any(its >= 0) else None,
                **tail_latency(t, sc.mpc.deadline * sc.mpc.Ts, fb_all),
                "feedback_p99": float(np.percentile(fb, 99)) if fb.size else None,
                "cpu_median": float(np.median(cpu)),
                "cpu_p95": float(np.percentile(cpu, 95)),
                "cpu_p99": float(np.percentile(cpu, 99)),
                "cpu_max": float(np.max(cpu)),
                "iterations_p95": float(np.percentile(warm_its, 95)) if warm_its.size else None,
                "iterations_max": int(np.max(warm_its)) if warm_its.size else None,
                "sqp_iterations_max": int(np.max(sqp)) if sqp.size else None,
                "functions": rec.nlp.functions,
                "time_solver_median": median([x.time_solver for x in st]),
                "time_functions_median": median([x.time_functions for x in st]),
                "time_linsol_median": median([x.time_linsol for x in st]),
                "target": BENCH_TARGETS[sc.mpc.solver],
                "load": loads[name],
                "round_medians": [float(np.median(log.solve_time[1:])) for log in logs],
                "feedback_round_medians": [float(np.median(log.feedback_time[1:])) for log in logs],
            }
        )
    return out


# ---------------------------------------------------------------------------
# the suite
def run_suite(cases=CASES, controllers=CONTROLLERS, t_final: float | None = None, progress=None):
    """Simulate every case × controller; returns {(case, controller): SimulationResult}."""
    results = {}
    for case in cases:
        for ctrl in controllers:
            t0 = time.perf_counter()
            results[case.name, ctrl.name] = simulate(parse_scenario(scenario_data(case, ctrl, t_final)))
            if progress:
                progress(f"  compare: {case.name} / {ctrl.name} ({time.perf_counter() - t0:.1f} s)")
    return results


def ran_qp_interface(ctrl: Controller, runs: list[SimulationResult]) -> str | None:
    """The QP interface ``ctrl``'s runs used (the RTI's ``[mpc] qp_interface`` resolved: ``"direct"`` or
    ``"casadi"``; the run metric of :func:`wheelbot_cas.mpc.closed_loop.mpc_metrics`), None for a law or an
    NLP solver. Raises ValueError when the runs disagree (one table, one interface)."""
    used = {r.metrics.get("qp_interface") for r in runs} if ctrl.law == "mpc" else {None}
    if len(used) != 1:
        raise ValueError(f"compare: the runs of {ctrl.name} used different QP interfaces {sorted(map(str, used))}")
    return used.pop()


def require_direct_hpipm(controllers) -> None:
    """Refuse, before any run, a suite that names ``qp_interface = "direct"`` (:data:`PINNED_RTI`) on a machine
    where the direct HPIPM call does not build (no C compiler, or the casadi wheel lacks HPIPM's headers).

    Raises :class:`~wheelbot_cas.config.scenario.ScenarioError` on key ``mpc.qp_interface`` (the CLI exits 2,
    nothing written), naming the controllers and what is missing.
    """
    names = [k.name for k in controllers if k.law == "mpc" and k.mpc.get("qp_interface") == "direct"]
    if not names:
        return
    from wheelbot_cas.build import compiler as cbuild
    from wheelbot_cas.mpc.hpipm_direct import library

    try:
        library()
    except (cbuild.CompilerNotFoundError, cbuild.CompileError) as err:
        said = str(err).split(";")[0]  # a missing compiler's hint (the VM) is not this key's way out
        raise ScenarioError(
            "mpc.qp_interface",
            f'the comparison runs {", ".join(names)} with qp_interface = "direct" (so that its rows do not depend '
            f"on the machine: the conic's round-off moves them), and the direct HPIPM call does not build here: "
            f"{said}; install gcc or clang, or set CC",
            None,
        ) from None


def compare_json(cases, controllers, results, tuned: dict | None = None) -> dict:
    """``compare.json``: the suite's cases, controllers and rounded results, and the section "tuned, on a
    saturating plant" (``tuned``: :func:`wheelbot_cas.reporting.compare_tuned.run_tuned`'s object, or None)."""
    first = parse_scenario(scenario_data(cases[0], controllers[0], None))
    sim = next(iter(results.values())).scenario.sim
    return {
        "schema": SCHEMA,
        "sim": {"t_final": sim.t_final, "dt": sim.dt, "tol": sim.tol},
        "robot": {"u_max": first.robot.u_max, "omega_max": first.robot.omega_max},
        "cases": [
            {
                "name": c.name,
                "description": c.description,
                "start": list(c.start),
                "target": list(c.target),
                "obstacles": [list(o) for o in c.obstacles],
            }
            for c in cases
        ],
        "controllers": [
            {
                "name": k.name,
                "law": k.law,
                "description": k.description,
                "mpc": parse_scenario(scenario_data(cases[0], k)).mpc.to_dict() if k.law == "mpc" else None,
                "qp_interface": ran_qp_interface(k, [results[c.name, k.name] for c in cases]),
            }
            for k in controllers
        ],
        "results": [result_metrics(c, k, results[c.name, k.name]) for c in cases for k in controllers],
        "tuned": tuned,
    }


def _winners(rows: list[dict], key: str, best=min, only_reached=True) -> list[str]:
    pool = [r for r in rows if r[key] is not None and (r["reached"] or not only_reached)]
    if not pool:
        return []
    b = best(r[key] for r in pool)
    return [r["controller"] for r in pool if r[key] == b]


def compare_markdown(obj: dict) -> str:
    """``compare.md``: the tables, the figures and the plain verdicts; no timings."""
    ctrl_names = [k["name"] for k in obj["controllers"]]
    by_case: dict[str, list[dict]] = {}
    for r in obj["results"]:
        by_case.setdefault(r["case"], []).append(r)
    sim, rob = obj["sim"], obj["robot"]
    L = [
        "# Comparison: the paper's BLF law vs its predecessors vs NMPC",
        "",
        "Generated by `wheelbot-cas compare`; do not edit. Every controller runs on the same",
        f"geometry, input limits (u_max = {rob['u_max']:g} m/s, ω_max = {rob['omega_max']:g} rad/s), RK4 plant",
        f"(dt = {sim['dt']:g} s) and horizon t_final = {sim['t_final']:g} s; reached means distance",
        f"≤ {sim['tol']:g} m.",
        "Numbers are rounded to 4 significant digits. Compute cost (CPU time per control update,",
        "solver iterations and status counts) is machine dependent and lives in",
        "[compare-timings.md](compare-timings.md) / `compare-timings.json`, which are not byte-compared.",
        "",
    ]
    head, L = L, ["## Controllers", "", "| controller | law | what |", "|---|---|---|"]
    for k in obj["controllers"]:
        what = k["description"]
        if k["mpc"]:
            s = k["mpc"]
            hard = "soft" if s["slack"] else "hard"
            what += f" (N = {s['N']}, Ts = {s['Ts']:g} s, margin = {s['margin']:g} m, {hard} obstacle constraints)"
        L.append(f"| `{k['name']}` | `{k['law']}` | {what} |")
    L += [
        "",
        "Columns: t_reach [s]; path length [m]; min clearance = min distance to an obstacle centre [m]",
        "(χ_b = 1 m is the obstacle boundary); sat u, sat ω = max |u|/u_max, max |ω|/ω_max (1 = saturated);",
        "TV u, TV ω = total variation Σ|Δu|, Σ|Δω| over the samples (smaller = smoother); failed = failed",
        "MPC solves (a failed solve applies the shifted previous plan).",
        "",
    ]
    wins: dict[str, dict[str, int]] = {k: {} for k in ctrl_names}
    for case in obj["cases"]:
        rows = by_case[case["name"]]
        L += [f"## {case['name']}", "", case["description"] + ".", ""]
        L += [
            "| controller | reached | t_reach | path | min clearance | sat u | sat ω | TV u | TV ω | failed |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            L.append(
                f"| `{r['controller']}` | {cell(r['reached'])} | {cell(r['t_reach'])} | {cell(r['path_length'])} | "
                f"{cell(r['min_clearance'])} | {cell(r['saturation_u'])} | {cell(r['saturation_omega'])} | "
                f"{cell(r['tv_u'])} | {cell(r['tv_omega'])} | {cell(r['failed_updates'])} |"
            )
        verdicts = []
        reached = [r["controller"] for r in rows if r["reached"]]
        missed = [r["controller"] for r in rows if not r["reached"]]
        if missed:
            verdicts.append(f"not reached: {', '.join(f'`{c}`' for c in missed)}")
        for key, label, best in (
            ("t_reach", "fastest", min),
            ("path_length", "shortest path", min),
            ("min_clearance", "largest clearance", max),
            ("tv_omega", "smoothest ω", min),
        ):
            w = _winners(rows, key, best)
            if w:
                verdicts.append(f"{label}: {', '.join(f'`{c}`' for c in w)}")
                for c in w:
                    wins[c][label] = wins[c].get(label, 0) + 1
        if not reached:
            verdicts.append("no controller reached the target")
        L += ["", "Verdict (among the controllers that reached): " + "; ".join(verdicts) + ".", ""]
        L += [f"![{case['name']}](compare-figures/{case['name']}.png)", ""]
    S = ["## Summary: where each controller wins", ""]
    S += ["Cases won per criterion (among the controllers that reached the target; ties count for each):", ""]
    crit = ["fastest", "shortest path", "largest clearance", "smoothest ω"]
    S += ["| controller | reached | " + " | ".join(crit) + " |", "|---|---" + "|---" * len(crit) + "|"]
    n_cases = len(obj["cases"])
    for k in ctrl_names:
        n_reached = sum(1 for r in obj["results"] if r["controller"] == k and r["reached"])
        S.append(f"| `{k}` | {n_reached}/{n_cases} | " + " | ".join(str(wins[k].get(c, 0)) for c in crit) + " |")
    S += ["", *_reading(obj)]
    if obj["tuned"] is not None:
        S += [
            "- **Tuned, on a saturating plant.** The same cases with the laws' gains searched within their "
            "constraint, on a robot whose motors clip u and ω, then with noise and delay: "
            "[the section at the end](#tuned-on-a-saturating-plant).",
        ]
    S += [
        "",
        "The price: the laws evaluate one closed-form Function per update; the MPC solves a",
        "nonlinear program of N stages every Ts. See [compare-timings.md](compare-timings.md)",
        "for the measured CPU time per update on the machine that generated it. The cases, their",
        "tables and figures follow.",
        "",
    ]
    if obj["tuned"] is not None:
        from wheelbot_cas.reporting.compare_tuned import markdown as tuned_markdown

        L += tuned_markdown(obj)
    return "\n".join(head + S + L)


def _reading(obj: dict) -> list[str]:
    """Plain statements derived from the numbers (which controller wins what, and why)."""
    res = obj["results"]
    rob, gains = obj["robot"], table1()["gains"]
    mpc_names = [k["name"] for k in obj["controllers"] if k["law"] == "mpc"]
    law_names = [k["name"] for k in obj["controllers"] if k["law"] != "mpc"]

    def vals(names, key, only_reached=True):
        return [
            r[key]
            for r in res
            if r["controller"] in names and r[key] is not None and (r["reached"] or not only_reached)
        ]

    L = ["Reading the numbers:", ""]
    t_mpc, t_law = vals(mpc_names, "t_reach"), vals(law_names, "t_reach")
    if t_mpc and t_law:
        sat_mpc, sat_law = max(vals(mpc_names, "saturation_u")), max(vals(law_names, "saturation_u"))
        mpc_speed = (
            f"The MPC drives at its bound u_max = {rob['u_max']:g} m/s (max |u|/u_max = {sat_mpc:.4g})"
            if sat_mpc >= 0.999
            else f"The MPC stays below u_max = {rob['u_max']:g} m/s (max |u|/u_max = {sat_mpc:.4g})"
        )
        law_bound = (
            "This is the anti-saturation design (the input stays inside its bound by construction, "
            f"max |u|/u_max = {sat_law:.4g} < 1), not a defect of a run."
            if sat_law < 1
            else f"Yet a law does reach its bound in this suite (max |u|/u_max = {sat_law:.4g})."
        )
        L.append(
            f"- **Time to target.** Where they reach, the MPC takes {min(t_mpc):.4g}–{max(t_mpc):.4g} s and the laws "
            f"{min(t_law):.4g}–{max(t_law):.4g} s. {mpc_speed}; the "
            f"laws' speed tanh(K1·|∇V|)·u_max with K1 = {gains['K1']:g} (Table 1) decays linearly once |∇V| < 1/K1 "
            f"= {1 / gains['K1']:g} m, so their last metres are an exponential tail. {law_bound}"
        )
    missed = sorted({(r["case"], r["controller"]) for r in res if not r["reached"]})
    if missed:
        by_ctrl: dict[str, list[str]] = {}
        for c, k in missed:
            by_ctrl.setdefault(k, []).append(c)
        L.append(
            "- **Not reached.** "
            + "; ".join(f"`{k}`: {', '.join(cs)}" for k, cs in by_ctrl.items())
            + ". A gradient law stops where ∇V = 0 (a saddle in front of an obstacle on the line, or the BLF minimum "
            "shifted off a target inside χ_a); the MPC's constraints and horizon let it go around or through."
        )
    clear_mpc = vals(mpc_names, "min_clearance", only_reached=False)
    if clear_mpc:
        mpc_clear = {}  # case -> largest MPC clearance there
        for r in res:
            if r["controller"] in mpc_names and r["min_clearance"] is not None:
                mpc_clear[r["case"]] = max(mpc_clear.get(r["case"], -math.inf), r["min_clearance"])
        closer = sorted(
            {
                r["case"]
                for r in res
                if r["controller"] in law_names
                and r["min_clearance"] is not None
                and r["min_clearance"] <= mpc_clear.get(r["case"], -math.inf)
            }
        )
        laws_text = (
            "the field laws keep a larger, field-dependent distance."
            if not closer
            else f"a field law comes as close as an MPC in: {', '.join(closer)}."
        )
        L.append(
            "- **Clearance.** The MPC keeps exactly the constraint it is given "
            f"(min clearance ≥ {min(clear_mpc):.4g} m, χ_b + margin at the shooting nodes); " + laws_text
        )
    tv = {k: vals([k], "tv_omega", only_reached=False) for k in law_names + mpc_names}
    tv = {k: float(np.median(v)) for k, v in tv.items() if v}
    if tv:
        chatter = "gaussian" in tv and tv["gaussian"] == max(tv.values())
        L.append(
            "- **Smoothness.** Median TV ω over the cases: "
            + ", ".join(f"`{k}` {v:.4g}" for k, v in tv.items())
            + (" (the hard switch of (18) makes the Gaussian law chatter)." if chatter else ".")
        )
    sat = {k: max(vals([k], "saturation_u", only_reached=False) or [0]) for k in law_names + mpc_names}
    rides = all(sat[k] >= 0.999 for k in mpc_names) and all(sat[k] < 1 for k in law_names)
    L.append(
        "- **Saturation.** Max |u|/u_max: "
        + ", ".join(f"`{k}` {v:.4g}" for k, v in sat.items())
        + ("; the MPC rides its bound, the laws stay below it." if rides else ".")
    )
    over = [r for r in res if r["saturation_omega"] is not None and r["saturation_omega"] > 1]
    if over:
        L.append(
            "- **ω bound.** Only the MPC enforces |ω| ≤ ω_max; exceeded (max |ω|/ω_max > 1) by "
            + ", ".join(f"`{r['controller']}` in {r['case']} ({r['saturation_omega']:.4g})" for r in over)
            + "."
        )
    return L


def timings_json(cases, controllers, results, bench) -> dict:
    import casadi

    return {
        "schema": TIMINGS_SCHEMA,
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(),
            "casadi": casadi.__version__,
        },
        "results": [timing_metrics(c, k, results[c.name, k.name]) for c in cases for k in controllers],
        "benchmark": bench,
    }


def timings_markdown(obj: dict) -> str:
    """``compare-timings.md``: CPU time per update and the benchmark (machine dependent)."""
    mach = obj["machine"]
    L = [
        "# Comparison: compute cost (machine dependent)",
        "",
        f"Measured on {mach['platform']} ({mach['processor']}), Python {mach['python']}, CasADi {mach['casadi']}.",
        "Wall-clock seconds per control update: for the laws one positional call of the law Function",
        "from Python (CasADi VM, call overhead included); for the MPC one NLP solve (warm-started),",
        "from the Python call to its return.",
        "Not byte-compared by the tests (checked by schema only): rerunning gives other numbers.",
        "",
        "## Per case and controller",
        "",
        "The first update (cold: no previous plan) is reported apart; median, p95, p99 and max are over",
        "the others; misses = updates (after the first) whose time exceeded the deadline",
        "(`[mpc] deadline` × Ts); feedback = the part of an update after the state was known (the RTI's",
        "feedback phase; for the NLP solvers the whole solve).",
        "",
        "| case | controller | updates | first [ms] | median [ms] | p95 [ms] | p99 [ms] | max [ms] | "
        "deadline [ms] | misses | feedback median [ms] | iterations (median) | status |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def ms(v):
        return "—" if v is None else f"{v * 1e3:.3g}"

    for r in obj["results"]:
        status = ", ".join(f"{k}: {v}" for k, v in r["status_counts"].items()) if r["status_counts"] else "—"
        L.append(
            f"| {r['case']} | `{r['controller']}` | {r['updates']} | {ms(r['time_first'])} | {ms(r['time_median'])} | "
            f"{ms(r['time_p95'])} | {ms(r['time_p99'])} | {ms(r['time_max'])} | {ms(r['deadline'])} | "
            f"{cell(r['deadline_misses'])} | {ms(r['feedback_median'])} | {cell(r['iterations_median'])} | {status} |"
        )
    L += [
        "",
        "## Benchmark: solve time at N = 40, two obstacles (Fig. 12 start, closed loop)",
        "",
        f"Every variant once per round, {BENCH_ROUNDS} rounds one after another; each row pools its rounds' updates, "
        "and its round medians show how far the machine's speed moved between rounds (a target is met robustly only "
        "where every round meets it).",
        "",
    ]
    L += [
        "| variant | functions | solves | failed | iterations (median) | first [ms] | median [ms] | p95 [ms] | "
        "p99 [ms] | max [ms] | p99 / median | misses | feedback median [ms] | feedback p99 [ms] | "
        "ratio to first | target [ms] | median / target | in solver [ms] | NLP functions [ms] | "
        "linear algebra [ms] | load (1 min) | round medians [ms] | feedback round medians [ms] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    ref = obj["benchmark"][0]["time_median"] if obj["benchmark"] else None
    for b in obj["benchmark"]:
        L.append(
            f"| {b['variant']} | {b['functions']} | {b['solves']} | {b['failed']} | "
            f"{cell(b['iterations_median'])} | {ms(b['time_first'])} | {ms(b['time_median'])} | {ms(b['time_p95'])} | "
            f"{ms(b['time_p99'])} | {ms(b['time_max'])} | {b['time_p99'] / b['time_median']:.2f} | "
            f"{cell(b['deadline_misses'])} | {ms(b['feedback_median'])} | {ms(b['feedback_p99'])} | "
            f"{b['time_median'] / ref:.2f} | {b['target'] * 1e3:g} | {b['time_median'] / b['target']:.2f} | "
            f"{ms(b['time_solver_median'])} | {ms(b['time_functions_median'])} | {ms(b['time_linsol_median'])} | "
            f"{b['load'][0]:.2f} | {' / '.join(ms(v) for v in b['round_medians'])} | "
            f"{' / '.join(ms(v) for v in b['feedback_round_medians'])} |"
        )
    L += [
        "",
        "Tails in process CPU time (`time.process_time()` around each update: a preempted update's wall time "
        "grows, its CPU time does not, so a CPU-time tail is the algorithm's — iterations — and a wall-time "
        "tail without one is the machine's load), and the iteration counts over the warm updates "
        "(IPOPT/fatrop: NLP iterations; RTI: HPIPM's interior-point iterations of the feedback QP; "
        "SQP iterations: the RTI's QPs per update, the feedback's and the preparation's extra ones, "
        "`[mpc] rti_iterations`):",
        "",
        "| variant | CPU median [ms] | CPU p95 [ms] | CPU p99 [ms] | CPU max [ms] | CPU p99 / median | "
        "wall p99 / median | iterations median | p95 | max | SQP iterations max |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for b in obj["benchmark"]:
        L.append(
            f"| {b['variant']} | {ms(b['cpu_median'])} | {ms(b['cpu_p95'])} | {ms(b['cpu_p99'])} | "
            f"{ms(b['cpu_max'])} | {b['cpu_p99'] / b['cpu_median']:.2f} | {b['time_p99'] / b['time_median']:.2f} | "
            f"{cell(b['iterations_median'])} | {cell(b['iterations_p95'])} | {cell(b['iterations_max'])} | "
            f"{cell(b['sqp_iterations_max'])} |"
        )
    L += [
        "",
        "Over the solves after the first (cold, reported apart): wall time of the update from Python (the RTI: "
        "feedback, the expansion of the condensed step and the next preparation); feedback = from the state to the "
        "first input; in solver = wall time of the "
        "solver's evaluation; NLP functions = Σ `t_wall_` of "
        + ", ".join(f"`{f}`" for f in NLP_FUNCTIONS)
        + "; linear algebra = fatrop's `compute_sd_time` (IPOPT's stats do not report it).",
    ]
    defaults: dict[str, dict] = {}
    for b in obj["benchmark"]:
        defaults.setdefault(b["solver"], b)  # each solver's first variant: its default
    if len(defaults) > 1:
        names = list(defaults)
        ratios = [
            f"{a}/{b} {defaults[a]['time_median'] / defaults[b]['time_median']:.2f}"
            for i, a in enumerate(names)
            for b in names[:i]
        ]
        L += [
            "",
            "Default variants side by side (update median): "
            + ", ".join(f"{n} {ms(d['time_median'])} ms" for n, d in defaults.items())
            + "; ratios "
            + ", ".join(ratios)
            + ".",
        ]
    law_med = [r["time_median"] for r in obj["results"] if r["status_counts"] is None]
    mpc_med = [r["time_median"] for r in obj["results"] if r["status_counts"] is not None]
    if law_med and mpc_med:
        L += [
            "",
            f"Median over the suite: law update {np.median(law_med) * 1e6:.3g} µs, MPC update "
            f"{np.median(mpc_med) * 1e3:.3g} ms — ratio {np.median(mpc_med) / np.median(law_med):.0f}×.",
        ]
    return "\n".join(L) + "\n"


def _path_gap(a: SimulationResult, b: SimulationResult) -> float:
    """Largest distance between two paths at the same sample times (over the samples both have) [m]."""
    n = min(a.trajectory.t.size, b.trajectory.t.size)
    ta, tb = a.trajectory, b.trajectory
    return float(np.max(np.hypot(ta.x[:n] - tb.x[:n], ta.y[:n] - tb.y[:n])))


def figure_case(case: Case, controllers, results):
    """Overlay of the paths (with χ_a/χ_b circles) and of u(t), ω(t) with the bounds drawn.

    The field laws and one MPC (the first of ``controllers``) are drawn prominently; the other
    MPC variants thin and dashed, with their largest distance from it in the legend (they
    nearly coincide); where a run stops short of the target (a law at a stall) its end is marked.
    """
    import matplotlib.pyplot as plt

    from wheelbot_cas.reporting.plotting import draw_obstacles, mark_stop, plot_path, plot_signal

    fig, axes = plt.subplot_mosaic([["path", "u"], ["path", "omega"]], figsize=(12, 8), constrained_layout=True)
    first = results[case.name, controllers[0].name]
    draw_obstacles(first.scenario, axes["path"])
    mpcs = [k for k in controllers if k.law == "mpc"]
    lead = results[case.name, mpcs[0].name] if mpcs else None
    for i, k in enumerate(controllers):
        r = results[case.name, k.name]
        label, style = k.name, {"lw": 1.4}
        if mpcs and k.law == "mpc" and k is not mpcs[0]:
            gap = _path_gap(r, lead)
            within = "within 1 mm" if gap < 1e-3 else f"≤ {gap:.2g} m"
            label = f"{k.name} ({within} of {mpcs[0].name})"
            style = {"lw": 0.8, "ls": "--", "alpha": 0.7}
        line = plot_path(r, axes["path"], label=label, start_target=(i == 0), **style)[0]
        for sig in ("u", "omega"):
            plot_signal(r, sig, axes[sig], label=k.name, **{**style, "lw": style["lw"] * 0.7})
        if not r.metrics["reached"]:
            mark_stop(r, axes["path"], color=line.get_color())
    rob = first.scenario.robot
    for sig, b in (("u", rob.u_max), ("omega", rob.omega_max)):
        for y in (b, -b):
            axes[sig].axhline(y, color="grey", ls="--", lw=0.8)
    axes["path"].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2)
    axes["path"].set_title("paths (other MPC variants thin dashed)" if len(mpcs) > 1 else "paths")
    backwards = any(np.min(results[case.name, k.name].trajectory.u) < 0 for k in controllers)
    axes["u"].set_title(r"u(t), $\pm u_{max}$ dashed" + (" (u < 0: drives backwards)" if backwards else ""))
    axes["omega"].set_title(r"$\omega$(t), $\pm\omega_{max}$ dashed")
    title = case.description if case.description.startswith("Fig") else f"{case.name}: {case.description}"
    fig.suptitle(title, fontsize=10)
    return fig


def write_compare(
    out: Path,
    progress: Callable[[str], None] | None = None,
    *,
    cases=CASES,
    controllers=CONTROLLERS,
    t_final: float | None = None,
    bench_variants=BENCH_VARIANTS,
    bench_solves: int = 100,
    section: Callable | None = None,
) -> list[Path]:
    """Run the suite and write the comparison files under ``out`` (see the module docstring).

    ``section``: ``(cases, controllers, t_final, progress) -> dict``, the section "tuned, on a saturating
    plant" (``compare.json``'s ``tuned``; :mod:`wheelbot_cas.reporting.compare_tuned`); ``wheelbot-cas
    compare`` passes :func:`wheelbot_cas.reporting.compare_random.run_tuned`. None: no section.

    Raises :class:`~wheelbot_cas.config.scenario.ScenarioError` before any run (the CLI exits 2, nothing
    written) on key ``--out`` when ``out`` is an existing file, and on key ``mpc.qp_interface`` when the RTI's
    direct HPIPM call does not build here (:func:`require_direct_hpipm`).
    """
    import matplotlib.pyplot as plt

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ScenarioError("--out", f"must be a folder, but {out} is a file", None)
    require_direct_hpipm(controllers)
    results = run_suite(cases, controllers, t_final, progress)
    tuned = None if section is None else section(cases, controllers, t_final, progress)
    obj = compare_json(cases, controllers, results, tuned)
    validate_compare(obj)
    if progress:
        progress("  compare: benchmark")
    bench = benchmark(bench_variants, solves=bench_solves)
    tim = timings_json(cases, controllers, results, bench)
    validate_timings(tim)
    with AtomicWriter() as w:
        w.json(out / "compare.json", obj)
        w.text(out / "compare.md", compare_markdown(obj))
        w.json(out / "compare-timings.json", tim)
        w.text(out / "compare-timings.md", timings_markdown(tim))
        for case in cases:
            fig = figure_case(case, controllers, results)
            try:
                w.call(out / FIGURES / f"{case.name}.png", lambda p, f=fig: f.savefig(p, dpi=100, format="png"))
            finally:
                plt.close(fig)
        written = [out / n for n in ("compare.json", "compare.md", "compare-timings.json", "compare-timings.md")]
        written += [out / FIGURES / f"{c.name}.png" for c in cases]
    return written
