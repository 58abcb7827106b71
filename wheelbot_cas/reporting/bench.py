"""Side-by-side benchmark of the integrators and controllers, in one run.

Fig. 12 two-obstacle closed loop (law (22) on the BLF (21), RK4, dt = 0.01 s):

* ``python-scipy`` — a plain-Python right-hand side (translated from the graph's tape,
  :mod:`wheelbot_cas.tape.python_code`) integrated by ``scipy.integrate.solve_ivp``
  (RK45 with ``max_step = dt``: what a user would write by hand; it is not RK4, and
  its ns per step counts solver steps of ≤ dt);
* ``casadi-vm`` — the RK4 step's ``mapaccum`` in the CasADi virtual machine (the
  ``vm`` backend);
* ``casadi-c`` — CasADi's generated C of that same ``mapaccum``, one trajectory;
* ``batch-c-1-thread`` / ``batch-c-all-threads`` — :func:`wheelbot_cas.sim.batch.simulate_batch`
  over many trajectories (no early exit, so every trajectory runs every step).

Controller latency: one call of law (22) with two obstacles, at 256 states along the
Fig. 12 trajectory — generated C in double and float (a C loop of calls,
:mod:`wheelbot_cas.codegen.harness`), the CasADi VM called from Python, and the VM's
``map`` (per evaluation).

Each number is the best of a few repeats; CasADi's C and the batch integrator on 1 and on all threads run in
interleaved rounds, and the headline ratios (``per_core_vs_casadi_c``, ``scaling.wall_ratio``) are the medians
of the per-round ratios (a round's runs are seconds apart: one state of a shared host, whose speed drifts over
tens of seconds). The C controller calls run in interleaved rounds too, with a fixed reference workload
(:data:`REFERENCE_C`) in the same rounds: their figure is the median of the rounds (the 100 ns target's
measure), the reference's time says how fast the host was in the run, and the call is also stated in units
of the reference (:func:`controller_rounds`). Timings differ between runs and machines:
``bench.json``/``bench.md`` are checked by schema only, never byte-compared.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from wheelbot_cas.base.atomic import AtomicWriter

SCENARIO = "fig12-two-obstacles"
SIM_KEYS = ("python-scipy", "casadi-vm", "casadi-c", "batch-c-1-thread", "batch-c-all-threads")
CONTROLLER_KEYS = ("c-double", "c-float", "casadi-vm-call", "casadi-vm-map")
#: Targets of the issue (for the report, never for tests).
TARGET_BATCH_SPEEDUP = 50.0
TARGET_CONTROLLER_NS = 100.0
TARGET_PER_CORE_VS_CASADI_C = 15.0
TARGET_SCALING = 1.8
#: CPU features the report lists (those the batch engine can use, and their relatives)
VECTOR_FEATURES = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl", "avx512bw")
#: callgrind instruction counts per trajectory step of the pre-change engine (commit 8d00682, same
#: harness and sizes as :func:`callgrind_ir_per_step`): the "before" of the lean step
BEFORE_IR_PER_STEP = {"scalar": 4137, "simd avx2": 1143}
#: the same count of the lean SIMD step at commit 1011430 (before the lanes took per-run parameters,
#: a comparison's 1.0/0.0 became a bit mask and the vectors were interleaved, 4 per call)
BEFORE_PER_RUN_IR_PER_STEP = {"simd avx2, lean step": 761}
#: a process that kept at least this fraction of its threads' cores busy had the machine to itself
#: for the scaling measurement (the rest is its own overhead, not other processes)
BUSY_FRACTION_ALONE = 0.95
#: the engine's CPU rise with every thread counts as the machine's when it is within this many
#: percentage points of the machine probe's (:func:`machine_probe`)
PROBE_MARGIN_POINTS = 5.0

#: C of the machine probe: per thread, ``n`` iterations of ``chains`` independent multiply-add chains
#: (1: one dependent chain, latency-bound; 24: throughput-bound on the FP units), in registers (no
#: memory traffic, no libm, no shared data, equal work per thread: nothing for OpenMP to wait on).
PROBE_C = """\
#define _POSIX_C_SOURCE 200112L
#include <time.h>
/* Returns the threads' CPU seconds inside the loop, summed (the implicit barrier's wait excluded). */
double wb_probe(long n, int chains, int threads, double m, double c, double *check);
double wb_probe(long n, int chains, int threads, double m, double c, double *check) /* m, c: unknown to the compiler */
{
    double s = 0, cpu = 0;
    (void)threads;
#ifdef _OPENMP
#pragma omp parallel num_threads(threads) reduction(+ : s, cpu)
#endif
    {
        double a[24];
        long i;
        int j;
        struct timespec t0, t1;
        for (j = 0; j < 24; ++j) a[j] = j + 1.0;
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
        if (chains == 1)
            for (i = 0; i < n; ++i) a[0] = a[0] * m + c;
        else
            for (i = 0; i < n; ++i)
                for (j = 0; j < 24; ++j) a[j] = a[j] * m + c;
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
        for (j = 0; j < 24; ++j) s += a[j];
        cpu += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    }
    *check = s;
    return cpu;
}
"""


#: C of the controller's reference workload: a fixed scalar loop of the kind of work a controller call does
#: (atan2, tanh, sin, cos, exp and a division per iteration, each iteration depending on the last), built
#: with the controller library's flags. It never changes, so its time per iteration measures the host's
#: speed in the run: the controller call is also stated in these units (:func:`controller_rounds`).
REFERENCE_C = """\
#include <math.h>
double wb_reference(long n, double x0);
double wb_reference(long n, double x0)
{
    double x = x0, s = 0;
    long i;
    for (i = 0; i < n; ++i) {
        double a = atan2(x, 1.25), t = tanh(2.0 * a - 0.5), c = cos(x), d = sin(x);
        s += c * d + exp(-t * t);
        x = 0.5 + 0.4 * t + 1e-3 * (c - d) / (1.5 + x);
    }
    return x + s;
}
"""
#: What the reference is, in bench.md
REFERENCE_TEXT = (
    "`bench.REFERENCE_C`, a scalar C loop: per iteration atan2, tanh, sin, cos, exp and a division, each "
    "iteration depending on the last"
)


def reference_workload() -> Callable[[int], float]:
    """The compiled :data:`REFERENCE_C`: ``fn(n)`` runs ``n`` iterations (and returns a value that depends on
    every iteration, so that the loop is not optimised away). Built with
    :data:`wheelbot_cas.codegen.harness.BUILD_FLAGS`, as the controller.

    Raises
    ------
    CompilerNotFoundError, CompileError
        As :func:`wheelbot_cas.build.compiler.build_shared`.
    """
    import ctypes

    from wheelbot_cas.build import compiler as cbuild
    from wheelbot_cas.codegen.harness import BUILD_FLAGS

    build = cbuild.build_shared("wb_reference", {"wb_reference.c": REFERENCE_C}, BUILD_FLAGS, variant="reference")
    fn = cbuild.load(build).wb_reference
    fn.argtypes = [ctypes.c_long, ctypes.c_double]
    fn.restype = ctypes.c_double
    return lambda n: fn(n, 0.3)


def controller_rounds(
    calls: dict[str, tuple[Callable[[], object], int]], reference: tuple[Callable[[], object], int], rounds: int
) -> dict:
    """Controller calls and the reference workload in the same interleaved rounds (:func:`_rounds`).

    Parameters
    ----------
    calls : dict
        ``{variant: (run, number of calls one run makes)}``.
    reference : tuple
        ``(run, iterations one run makes)`` of :func:`reference_workload`.
    rounds : int
        Number of rounds; each runs every variant and the reference once, seconds apart.

    Returns
    -------
    dict
        ``rounds``; ``reference``: ``{iterations, ns_per_iter, cpu_ns_per_iter}`` (medians over the rounds) and
        ``ns_per_iter_rounds``, ``cpu_ns_per_iter_rounds``; per variant: ``ns_per_call`` (median of the rounds'
        wall time per call: the target's measure), ``cpu_ns_per_call``, their per-round lists ``ns_rounds`` and
        ``cpu_ns_rounds``, ``best_ns``, and ``in_reference_units`` (median of the per-round ratios of CPU time
        per call to the reference's CPU time per iteration; ``in_reference_units_rounds``). A host that runs
        slower in one run shows as a higher reference time, while the call in reference units stays about the
        same (measured: 1.46–1.50 for the double call over runs whose reference differed by 12 %).
    """
    fns = {k: fn for k, (fn, _n) in calls.items()}
    fns["reference"] = reference[0]
    raw = _rounds(fns, rounds)
    counts = {k: n for k, (_fn, n) in calls.items()} | {"reference": reference[1]}
    wall = {k: [w / counts[k] * 1e9 for w, _c in v] for k, v in raw.items()}
    cpu = {k: [c / counts[k] * 1e9 for _w, c in v] for k, v in raw.items()}
    out: dict = {
        "rounds": rounds,
        "reference": {
            "iterations": reference[1],
            "ns_per_iter": float(np.median(wall["reference"])),
            "cpu_ns_per_iter": float(np.median(cpu["reference"])),
            "ns_per_iter_rounds": wall["reference"],
            "cpu_ns_per_iter_rounds": cpu["reference"],
        },
    }
    for k in calls:
        units = [c / r for c, r in zip(cpu[k], cpu["reference"], strict=True)]
        out[k] = {
            "calls": counts[k],
            "ns_per_call": float(np.median(wall[k])),
            "cpu_ns_per_call": float(np.median(cpu[k])),
            "best_ns": min(wall[k]),
            "ns_rounds": wall[k],
            "cpu_ns_rounds": cpu[k],
            "in_reference_units": float(np.median(units)),
            "in_reference_units_rounds": units,
        }
    return out


def _best(fn, repeats: int) -> tuple[float, float]:
    """(wall, CPU) seconds of the repeat with the least wall time; CPU is the process time
    (all threads), which excludes time the process waited for a core on a shared machine."""
    return min(_rounds({"fn": fn}, repeats)["fn"])


def _rounds(fns: dict[str, Callable[[], object]], rounds: int) -> dict[str, list[tuple[float, float]]]:
    """(wall, CPU) seconds of every function in each of ``rounds`` rounds, the functions one after another
    within a round (the order reversed every other round), so a round's runs see one state of the machine."""
    out: dict[str, list[tuple[float, float]]] = {k: [] for k in fns}
    names = list(fns)
    for r in range(rounds):
        for k in names if r % 2 == 0 else reversed(names):
            t0, c0 = time.perf_counter(), time.process_time()
            fns[k]()
            out[k].append((time.perf_counter() - t0, time.process_time() - c0))
    return out


def _sizes(quick: bool) -> dict:
    if quick:
        return {"scipy_steps": 50, "vm_steps": 500, "c_steps": 2000, "batch_traj": 16, "batch_steps": 1000,
                "ctrl_reps": 200_000, "vm_calls": 300, "vm_map": 2000, "repeats": 2, "rounds": 3}  # fmt: skip
    return {"scipy_steps": 500, "vm_steps": 4000, "c_steps": 20000, "batch_traj": 256, "batch_steps": 4000,
            "ctrl_reps": 2_000_000, "vm_calls": 3000, "vm_map": 20000, "repeats": 3, "rounds": 9}  # fmt: skip


def _compiler_line() -> str:
    from wheelbot_cas.build.compiler import compiler, compiler_identity

    cc = compiler()
    out = compiler_identity(cc)
    return out.splitlines()[0] if out else " ".join(cc)


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _cpu_flags() -> frozenset[str]:
    from wheelbot_cas.tape.vector_c import cpu_flags

    return cpu_flags()


def _casadi_c_mapaccum(law, n: int):
    """CasADi-generated C of the ``n``-step mapaccum, compiled and loaded with ``casadi.external``."""
    from wheelbot_cas.build import compiler as cbuild
    from wheelbot_cas.sim.integrator import chunk as rk4_chunk

    chunk = rk4_chunk(law, n)
    name = "wb_bench_mapaccum"
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(chunk)
        cg.generate(tmp + "/")
        src = Path(tmp, f"{name}.c").read_text()
    build = cbuild.build_shared(name, {f"{name}.c": src}, strict=False)
    return ca.external(chunk.name(), str(build.path))


def callgrind_ir_per_step(lib_path: str, problem, starts: np.ndarray, nx: int, steps: int) -> float | None:
    """Instructions (valgrind's callgrind, ``Ir``) inside ``wb_batch_run`` per trajectory step, one thread.

    A small C program loads the library and runs ``starts`` for ``steps`` steps without early exit;
    load-independent, unlike timings. None without valgrind, or where it cannot run the code
    (valgrind has no AVX-512).
    """
    import re
    import shutil
    import subprocess

    from wheelbot_cas.build.compiler import compiler

    if shutil.which("valgrind") is None:
        return None
    s = problem.scenario
    M = starts.shape[0]
    X = np.zeros((nx, M))
    X[:3] = starts.T
    obs = np.array([[o.x, o.y] for o in s.obstacles], dtype=float).ravel()

    def arr(name, a):
        return f"static double {name}[] = {{{', '.join(repr(float(v)) for v in np.ravel(a))}}};"

    src = "\n".join([
        "#include <dlfcn.h>", "#include <math.h>", "#include <stdio.h>",
        "typedef int (*run_fn)(int, int, double, const double *, int, double *, double, double, double, int,",
        "    const double *, double, int, int, double *, int, int *, int *, double *, double *, double *, double *,",
        "    double *, double *, int);",
        arr("P", problem.param_vector()), arr("X", X), arr("OBS", obs if obs.size else [0.0]),
        f"static int st[{M}], sp[{M}]; static double a[{M}], b[{M}], c[{M}], d[{M}], e[{M}], f[{M}];",
        "int main(void)", "{",
        f"    void *h = dlopen({json.dumps(lib_path)}, RTLD_NOW);",
        "    run_fn run;",
        '    if (!h) { fprintf(stderr, "%s\\n", dlerror()); return 1; }',
        '    run = (run_fn)dlsym(h, "wb_batch_run");',
        f"    run({M}, {steps}, {s.sim.dt!r}, P, 0, X, {s.sim.tol!r}, {s.target[0]!r}, {s.target[1]!r}, "
        f"{obs.size // 2}, OBS, -INFINITY, 0, 1, 0, 0, st, sp, a, b, c, d, e, f, 1);",
        '    printf("%g\\n", X[0]);', "    return 0;", "}",
    ])  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "harness.c").write_text(src)
        exe, out = str(Path(tmp, "harness")), str(Path(tmp, "cg.out"))
        subprocess.run([*compiler(), "-O2", "-o", exe, str(Path(tmp, "harness.c")), "-ldl", "-lm"], check=True)
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--toggle-collect=wb_batch_run", exe]
        if subprocess.run(cmd, capture_output=True, check=False).returncode != 0:
            return None
        m = re.search(r"^(?:summary|totals):\s*(\d+)", Path(out).read_text(), re.M)
    return int(m.group(1)) / (M * steps) if m else None


def machine_probe(threads: int, quick: bool = False, repeats: int = 3) -> dict | None:
    """CPU time per iteration of :data:`PROBE_C` on 1 thread and on ``threads`` threads at once
    (each thread's CPU time inside its loop, so a wait at OpenMP's barrier does not count; best of
    ``repeats``).

    The probe has no memory traffic, no shared data and equal work per thread, so a rise of its
    CPU time per iteration with every thread running is the machine's (a lower clock with every core
    busy, physical cores shared between virtual CPUs or with other guests), not OpenMP's or the
    engine's. ``throughput``: 24 independent chains (the FP units' throughput, what two hardware
    threads on one core share); ``latency``: one dependent chain (the clock). Each entry:
    ``cpu_ns_per_iter_1_thread``, ``cpu_ns_per_iter_all_threads`` (per thread), ``rise`` (their
    ratio). None without a C compiler with OpenMP.
    """
    import ctypes

    from wheelbot_cas.build import compiler as cbuild

    try:
        build = cbuild.build_shared(
            "wb_probe", {"wb_probe.c": PROBE_C}, ("-fopenmp",), link_flags=("-fopenmp",), variant="machine probe"
        )
    except (cbuild.CompileError, cbuild.CompilerNotFoundError):
        return None
    fn = cbuild.load(build).wb_probe
    fn.argtypes = [ctypes.c_long, ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_void_p]
    fn.restype = ctypes.c_double
    check = ctypes.c_double()
    out = {}
    for name, chains, n in (("throughput", 24, 2_000_000), ("latency", 1, 20_000_000)):
        n = n // 10 if quick else n
        per = {}
        for th in (1, threads):
            fn(n // 10, chains, th, 0.999999999, 1e-9, ctypes.byref(check))
            cpu = min(fn(n, chains, th, 0.999999999, 1e-9, ctypes.byref(check)) for _ in range(repeats))
            per[th] = cpu / (n * th) * 1e9
        out[name] = {
            "cpu_ns_per_iter_1_thread": per[1],
            "cpu_ns_per_iter_all_threads": per[threads],
            "rise": per[threads] / per[1],
        }
    return out


def measure(quick: bool = False, progress: Callable[[str], None] = lambda _m: None) -> dict:
    """Run every measurement; returns the ``bench.json`` object."""
    from wheelbot_cas.build.compiler import OPT_FLAGS, STRICT_FLAGS
    from wheelbot_cas.codegen.harness import controller_library
    from wheelbot_cas.codegen.params import from_scenario
    from wheelbot_cas.config.scenario import load_scenario
    from wheelbot_cas.sim import batch
    from wheelbot_cas.sim.integrator import chunk, closed_loop
    from wheelbot_cas.sim.problem import build_problem

    z = _sizes(quick)
    reps = z["repeats"]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    s = load_scenario(SCENARIO)
    problem = build_problem(s)
    law, p, x0, dt = problem.law, problem.param_vector(), problem.x0, s.sim.dt
    sim: dict[str, float | None] = {}
    ctrl: dict[str, float] = {}
    cpu_sim: dict[str, float | None] = {}
    cpu_ctrl: dict[str, float] = {}
    notes: list[str] = []

    def put(table, key, wall_cpu, n):
        cpu = cpu_sim if table is sim else cpu_ctrl
        table[key], cpu[key] = wall_cpu[0] / n * 1e9, wall_cpu[1] / n * 1e9

    progress("bench: python rhs + scipy solve_ivp")
    try:
        from scipy.integrate import solve_ivp

        from wheelbot_cas.tape.python_code import python_function

        rhs = python_function(closed_loop(law))
        plist = list(p)

        def run_scipy():
            return solve_ivp(lambda t, x: rhs(x, plist)[0], (0, z["scipy_steps"] * dt), x0, max_step=dt, first_step=dt)

        sol = run_scipy()
        put(sim, "python-scipy", _best(run_scipy, reps), sol.t.size - 1)
    except ImportError:
        sim["python-scipy"] = cpu_sim["python-scipy"] = None
        notes.append("python-scipy: scipy is not installed (pip install scipy), not measured.")

    progress("bench: casadi vm mapaccum")
    F = chunk(law, z["vm_steps"])
    F(x0, p, dt)
    put(sim, "casadi-vm", _best(lambda: F(x0, p, dt), reps), z["vm_steps"])

    progress("bench: casadi generated C of the mapaccum and the batch C integrator, in interleaved rounds")
    G = _casadi_c_mapaccum(law, z["c_steps"])
    G(x0, p, dt)
    threads = batch.default_threads()
    rng = np.random.default_rng(0)
    M = z["batch_traj"]
    starts = np.column_stack([rng.uniform(9, 11, M), rng.uniform(9, 11, M), rng.uniform(-np.pi, np.pi, M)])
    import dataclasses

    from wheelbot_cas.config.scenario import Sim

    sb = dataclasses.replace(s, sim=Sim(z["batch_steps"] * dt, dt, s.sim.tol))
    batch.simulate_batch(sb, starts[:2], early_exit=False)
    headline = {
        "casadi-c": (lambda: G(x0, p, dt), z["c_steps"]),
        "batch-c-1-thread": (
            lambda: batch.simulate_batch(sb, starts, early_exit=False, threads=1),
            M * z["batch_steps"],
        ),
        "batch-c-all-threads": (
            lambda: batch.simulate_batch(sb, starts, early_exit=False, threads=threads),
            M * z["batch_steps"],
        ),
    }
    rounds = _rounds({k: fn for k, (fn, _n) in headline.items()}, z["rounds"])
    for key, (_fn, n) in headline.items():
        put(sim, key, min(rounds[key]), n)
    # the ratios of each round (its three runs seconds apart, so in one state of a shared host), then their median
    per_step = {k: [wall / n for wall, _cpu in rounds[k]] for k, (_fn, n) in headline.items()}
    one, every = per_step["batch-c-1-thread"], per_step["batch-c-all-threads"]
    per_core_rounds = [c / b for c, b in zip(per_step["casadi-c"], one, strict=True)]
    scaling_rounds = [b / a for b, a in zip(one, every, strict=True)]
    progress("bench: machine probe (register-only loop, 1 thread and all)")
    probe = machine_probe(threads, quick, reps)  # right after the batch runs: the same machine state
    tg = batch.simd_target()

    # design choices measured side by side, one thread: the library of each is swapped in
    def one_thread(**kw):
        lib = batch.batch_library(law, spec=problem.spec, n=s.field.n, **kw)
        orig = batch.batch_library
        batch.batch_library = lambda *_a, **_k: lib
        try:
            simd = kw.get("simd") or False
            run = {"simd": simd is not False}
            batch.simulate_batch(sb, starts[:2], early_exit=False, **run)
            wall, cpu = _best(lambda: batch.simulate_batch(sb, starts, early_exit=False, threads=1, **run), reps)
        finally:
            batch.batch_library = orig
        return wall / (M * z["batch_steps"]) * 1e9, cpu / (M * z["batch_steps"]) * 1e9

    from wheelbot_cas.tape.vector_c import TARGETS, available_isas

    variants = {"scalar, all obstacles": {"simd": False, "skip": False}, "scalar, skip far obstacles": {"simd": False}}
    for isa in reversed(available_isas()):
        t_d = TARGETS[isa, "double"]
        variants[f"simd {isa} ({t_d.lanes} doubles), plain tape"] = {"simd": t_d, "lean": False}
        variants[f"simd {isa} ({t_d.lanes} doubles), lean step"] = {"simd": t_d}
        t_s = TARGETS[isa, "single"]
        variants[f"simd {isa} ({t_s.lanes} floats, opt-in single), lean step"] = {"simd": t_s}
    choices, choices_cpu = {}, {}
    for name, kw in variants.items():
        choices[name], choices_cpu[name] = one_thread(**kw)
    if tg is None:
        notes.append("simd: this machine has no AVX2 + libmvec; the batch rows are scalar.")

    progress("bench: callgrind instruction counts of the batch step")
    ir: dict[str, float | None] = {}
    # fixed starts (those BEFORE_IR_PER_STEP was counted on), whatever the sizes
    g = np.random.default_rng(0)
    cg_starts = np.column_stack([g.uniform(9, 11, 16), g.uniform(9, 11, 16), g.uniform(-3, 3, 16)])
    cg_steps = 300
    cg = {"scalar, skip far obstacles": {"simd": False}}
    if "avx2" in available_isas():
        cg["simd avx2, plain tape"] = {"simd": TARGETS["avx2", "double"], "lean": False}
        cg["simd avx2, lean step"] = {"simd": TARGETS["avx2", "double"]}
        cg["simd avx2 single, lean step"] = {"simd": TARGETS["avx2", "single"]}
    for name, kw in cg.items():
        lib = batch.batch_library(law, spec=problem.spec, n=s.field.n, **kw)
        ir[name] = callgrind_ir_per_step(str(lib.build.path), problem, cg_starts, lib.nx, cg_steps)

    progress("bench: controller latency")
    rec = from_scenario(s)
    # states along the Fig. 12 trajectory (the vm backend), so near/far obstacles occur as in use
    from wheelbot_cas.simulation import simulate

    tr = simulate(s, backend="vm").trajectory
    pick = np.linspace(0, tr.t.size - 1, 256).astype(int)
    states = np.column_stack([tr.x[pick], tr.y[pick], tr.psi[pick]])
    calls = {}
    for prec in ("double", "float"):
        lib = controller_library(prec)
        r = rec.record(prec, lib.spec.max_obstacles)
        lib.latency_ns("avoidance", states, r, 1000)
        n = z["ctrl_reps"]
        calls[f"c-{prec}"] = (lambda lib=lib, r=r, n=n: lib.latency_ns("avoidance", states, r, n), n)
    ref = reference_workload()
    ref(1000)
    # the C calls and the reference in the same interleaved rounds: the median is the target's measure,
    # the reference's time says how fast the host was in this run
    ctrl_rounds = controller_rounds(calls, (lambda: ref(z["ctrl_reps"]), z["ctrl_reps"]), z["rounds"])
    for k in calls:
        ctrl[k], cpu_ctrl[k] = ctrl_rounds[k]["ns_per_call"], ctrl_rounds[k]["cpu_ns_per_call"]
    # parameters converted to DM once, as a controller loop would hold them; the state
    # (a numpy array) is converted on every call
    args = [ca.DM(problem.params[n]) for n in problem.param_names]
    q = states[0]
    law(q, *args)
    put(ctrl, "casadi-vm-call", _best(lambda: [law(q, *args) for _ in range(z["vm_calls"])], reps), z["vm_calls"])
    Fm = law.map(z["vm_map"])
    qs = np.tile(states.T, (1, z["vm_map"] // states.shape[0] + 1))[:, : z["vm_map"]]
    Fm(qs, *args)
    put(ctrl, "casadi-vm-map", _best(lambda: Fm(qs, *args), reps), z["vm_map"])

    vm = sim["casadi-vm"]
    ratio = {k: (None if v is None else vm / v) for k, v in sim.items()}
    speedup = ratio["batch-c-all-threads"]
    per_core = float(np.median(per_core_rounds))
    scaling = float(np.median(scaling_rounds))
    # the wall-time scaling the parallel work allows with every core to itself: 1-thread CPU time
    # against the all-thread CPU time spread over the threads
    cpu_scaling = threads * cpu_sim["batch-c-1-thread"] / cpu_sim["batch-c-all-threads"]
    load_end = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    targets = {
        "per_core_vs_casadi_c": {"target": TARGET_PER_CORE_VS_CASADI_C, "measured": per_core,
                                 "met": bool(per_core >= TARGET_PER_CORE_VS_CASADI_C)},
        "scaling": {"target": TARGET_SCALING, "measured": scaling, "met": bool(scaling >= TARGET_SCALING)},
        "controller_c_double_ns": {"target": TARGET_CONTROLLER_NS, "measured": ctrl["c-double"],
                                   "met": bool(ctrl["c-double"] <= TARGET_CONTROLLER_NS)},
        "batch_c_all_threads_vs_vm": {"target": TARGET_BATCH_SPEEDUP, "measured": speedup,
                                      "met": bool(speedup >= TARGET_BATCH_SPEEDUP)},
    }  # fmt: skip
    flags = _cpu_flags()
    return {
        "scenario": SCENARIO,
        "dt": dt,
        "quick": quick,
        "sim_ns_per_step": sim,
        "ratio_vs_vm": ratio,
        "controller_ns_per_call": ctrl,
        "sim_cpu_ns_per_step": {k: cpu_sim[k] for k in sim},
        "controller_cpu_ns_per_call": {k: cpu_ctrl[k] for k in ctrl},
        "controller_rounds": ctrl_rounds,
        "per_core_vs_casadi_c": per_core,
        "per_core_vs_casadi_c_rounds": per_core_rounds,
        "per_core_vs_casadi_c_cpu": cpu_sim["casadi-c"] / cpu_sim["batch-c-1-thread"],
        "scaling": {
            "threads": threads,
            "wall_ratio": scaling,
            "wall_ratio_rounds": scaling_rounds,
            "cpu_bound_ratio": cpu_scaling,
            "cpu_ns_per_step_1_thread": cpu_sim["batch-c-1-thread"],
            "cpu_ns_per_step_all_threads": cpu_sim["batch-c-all-threads"],
            "cores_busy_all_threads": cpu_sim["batch-c-all-threads"] / sim["batch-c-all-threads"],
            "load_average_1min_start": load,
            "load_average_1min_end": load_end,
            "machine_probe": probe,
        },
        "simd": {
            "isa": tg.isa if tg else None,
            "lanes": tg.lanes if tg else 1,
            "precision": "double",
            "available": list(available_isas()),
        },
        "batch_choices_ns_per_step": choices,
        "batch_choices_cpu_ns_per_step": choices_cpu,
        "callgrind_ir_per_step": ir,
        "callgrind_ir_per_step_before": BEFORE_IR_PER_STEP,
        "callgrind_ir_per_step_before_per_run": BEFORE_PER_RUN_IR_PER_STEP,
        "targets": targets,
        "sizes": z,
        "notes": notes,
        "machine": {
            "cores": os.cpu_count(),
            "load_average_1min": load,
            "threads": threads,
            "cpu": _cpu(),
            "vector_features": [f for f in VECTOR_FEATURES if f in flags],
            "compiler": _compiler_line(),
            "flags": " ".join((*STRICT_FLAGS, *OPT_FLAGS, "-fopenmp")),
            "python": platform.python_version(),
            "casadi": ca.__version__,
            "platform": platform.platform(),
        },
    }


def _spread(rounds: list[float] | None, fmt: str = ".3g") -> str:
    """`` (median of N interleaved rounds, a–b)`` for a headline ratio; empty for an older bench.json."""
    if not rounds:
        return ""
    return f" (median of {len(rounds)} interleaved rounds, {min(rounds):{fmt}}–{max(rounds):{fmt}})"


def _fmt_ns(v) -> str:
    return "—" if v is None else f"{v:,.0f}"


def _fmt_ratio(v) -> str:
    return "—" if v is None else f"{v:.3g}×"


def scaling_sentence(result: dict) -> str:
    """What limited the thread scaling of a :func:`measure` result, from its CPU and wall times.

    A process that kept at least :data:`BUSY_FRACTION_ALONE` of its threads' cores busy had them to
    itself: the shortfall is the run's own extra CPU time (OpenMP, the wait for the last block, a
    lower clock with every core busy); :func:`probe_sentence` then says how much of its CPU rise
    the machine itself shows. Otherwise other processes held cores for part of the run, and
    the wall ratio measures the machine's load, not the engine.
    """
    sc = result["scaling"]
    n, busy = sc["threads"], sc["cores_busy_all_threads"]
    c1, call = sc["cpu_ns_per_step_1_thread"], sc["cpu_ns_per_step_all_threads"]
    bound = sc.get("cpu_bound_ratio", n * c1 / call)
    load = sc["load_average_1min_start"]
    load_text = "unknown" if load is None else f"{load:.2f}"
    cpu = (
        f"CPU {c1:,.0f} ns per step on 1 thread, {call:,.0f} ns summed over {n} "
        f"({100 * (call / c1 - 1):+.0f} %): with every core to itself the work allows {bound:.3f}×"
    )
    if busy >= BUSY_FRACTION_ALONE * n:
        return (
            f"{cpu}. The process kept {busy:.2f} of its {n} threads' cores busy (1-minute load {load_text} at "
            "the start, this process included): it had the cores, so the shortfall from "
            f"{n}× is extra CPU time of its own threads, not other processes." + probe_sentence(result)
        )
    return (
        f"{cpu}. The process kept only {busy:.2f} of {n} cores busy (1-minute load {load_text} at the start): "
        "other processes held the rest, so the wall-time ratio measures the machine's load, not the engine."
    )


def probe_sentence(result: dict) -> str:
    """Whose the CPU rise with every thread is, from the machine probe of a :func:`measure` result
    (empty when the result has none): the machine's when the engine's rise is within
    :data:`PROBE_MARGIN_POINTS` of the probe's larger one, else the engine's own beyond it."""
    sc = result["scaling"]
    pr = sc.get("machine_probe")
    if not pr:
        return ""
    rise = 100 * (sc["cpu_ns_per_step_all_threads"] / sc["cpu_ns_per_step_1_thread"] - 1)
    tp, lt = (100 * (pr[k]["rise"] - 1) for k in ("throughput", "latency"))
    text = (
        f" A register-only loop (no memory, no shared data, equal work per thread) on the same machine right "
        f"after: CPU per iteration {tp:+.0f} % with every thread busy (24 independent chains), {lt:+.0f} % "
        "(one dependent chain)"
    )
    if rise <= max(tp, lt) + PROBE_MARGIN_POINTS:
        return text + f": the engine's {rise:+.0f} % is the machine's (its clock or shared cores), not its own."
    return text + f": the engine's {rise:+.0f} % is more, its own overhead beyond the machine's."


def reference_sentence(result: dict) -> str:
    """How fast the host was in the run of a :func:`measure` result, from its controller rounds: the reference
    workload's time per iteration and the C calls in its units (CPU time per call / CPU time per iteration)."""
    cr = result["controller_rounds"]
    ref = cr["reference"]
    calls = [k for k in CONTROLLER_KEYS if k in cr]
    units = ", ".join(
        f"`{k}` {cr[k]['in_reference_units']:.3f} (rounds {min(cr[k]['in_reference_units_rounds']):.3f}–"
        f"{max(cr[k]['in_reference_units_rounds']):.3f})"
        for k in calls
    )
    return (
        f"The C calls ran in {cr['rounds']} interleaved rounds with a fixed reference workload ({REFERENCE_TEXT}): "
        f"{ref['ns_per_iter']:.1f} ns per iteration in this run (CPU {ref['cpu_ns_per_iter']:.1f}, rounds "
        f"{min(ref['cpu_ns_per_iter_rounds']):.1f}–{max(ref['cpu_ns_per_iter_rounds']):.1f}). ns per call: the "
        "median of the rounds' wall time (the target's measure), which moves with the host's speed; in reference "
        "units: CPU time per call over CPU time per reference iteration of the same round (median of the rounds): "
        f"{units}. Between two runs, a longer reference time means a slower host; the same code on a slower host "
        "gives about the same reference units (both are scalar libm-bound loops), so a change in reference units "
        "is the code's, or a slowdown that hits the call differently from the reference."
    )


def markdown(result: dict) -> str:
    """``bench.md`` text of a :func:`measure` result."""
    m, sim, ratio, ctrl, tg = (result[k] for k in ("machine", "sim_ns_per_step", "ratio_vs_vm",
                                                    "controller_ns_per_call", "targets"))  # fmt: skip
    sc, sd = result["scaling"], result["simd"]
    cs, cc = result["sim_cpu_ns_per_step"], result["controller_cpu_ns_per_call"]
    feats = ", ".join(m.get("vector_features", [])) or "none listed"
    width = f"{sd['isa']} ({sd['lanes']} double lanes)" if sd["isa"] else "scalar (no SIMD)"

    def ld(v):
        return "unknown" if v is None else f"{v:.2f}"

    lines = [
        "# Benchmark: integrators and controllers side by side",
        "",
        "Generated by `wheelbot-cas bench`" + (" --quick" if result["quick"] else "") + f" in one run on {m['cpu']} "
        f"(vector features: {feats}), {m['cores']} cores, {m['compiler']}, flags `{m['flags']}`, "
        f"Python {m['python']}, CasADi {m['casadi']}.",
        f"Machine load (1-minute average): {ld(sc['load_average_1min_start'])} at the start, "
        f"{ld(sc['load_average_1min_end'])} at the end, on {m['cores']} cores.",
        "Timings vary between runs and machines; this file and `bench.json` are regenerated, not byte-compared. "
        "ns = wall time (best of the repeats or rounds; the C controller calls: the median of their rounds); "
        "CPU ns = process time of that repeat, summed over threads "
        "(on a shared machine wall > CPU when the process waited for a core).",
        "",
        "## Headline",
        "",
        f"- **Per core vs CasADi's generated C** (`per_core_vs_casadi_c`, batch 1 thread vs `casadi-c`, same run): "
        f"**{result['per_core_vs_casadi_c']:.3g}×** wall{_spread(result.get('per_core_vs_casadi_c_rounds'))} "
        f"({result['per_core_vs_casadi_c_cpu']:.3g}× in CPU time); "
        f"SIMD width used: {width}.",
        f"- **Scaling** (`scaling`, {sc['threads']} threads vs 1): **{sc['wall_ratio']:.3f}×** wall"
        f"{_spread(sc.get('wall_ratio_rounds'), '.3f')}; " + scaling_sentence(result),
        "",
        f"## Closed loop of {result['scenario']} (law (22), RK4, dt = {result['dt']} s)",
        "",
        "| backend | ns per closed-loop step | vs CasADi C | vs CasADi VM | CPU ns per step |",
        "|---|---:|---:|---:|---:|",
    ]
    cref = sim["casadi-c"]
    lines += [
        f"| `{k}` | {_fmt_ns(sim[k])} | {_fmt_ratio(None if sim[k] is None else cref / sim[k])} | "
        f"{_fmt_ratio(ratio[k])} | {_fmt_ns(cs[k])} |"
        for k in SIM_KEYS
    ]
    lines += [
        "",
        "`python-scipy`: plain-Python right-hand side (translated from the graph's tape) in "
        "`scipy.integrate.solve_ivp` (RK45, max_step = dt), per solver step. `casadi-c`: CasADi's C of the "
        "same `mapaccum` as `casadi-vm`, one trajectory. `batch-c-*`: `simulate_batch` (double, the default "
        f"SIMD width), {result['sizes']['batch_traj']} trajectories × {result['sizes']['batch_steps']} steps, "
        "no early exit. The VM's speed differs much between CPUs; CasADi's C is the steadier reference.",
        "",
        "## Controller call latency (law (22), two obstacles, 256 states along the Fig. 12 trajectory)",
        "",
        "| variant | ns per call | CPU ns per call |",
        "|---|---:|---:|",
    ]
    cr = result.get("controller_rounds")
    if cr:
        lines[-2:] = [
            "| variant | ns per call | CPU ns per call | in reference units (CPU) |",
            "|---|---:|---:|---:|",
        ]
        lines += [
            f"| `{k}` | {_fmt_ns(ctrl[k])}{_spread(cr[k]['ns_rounds'], '.0f') if k in cr else ''} | "
            f"{_fmt_ns(cc[k])} | " + (f"{cr[k]['in_reference_units']:.3f}" if k in cr else "—") + " |"
            for k in CONTROLLER_KEYS
        ]
    else:
        lines += [f"| `{k}` | {_fmt_ns(ctrl[k])} | {_fmt_ns(cc[k])} |" for k in CONTROLLER_KEYS]
    lines += [
        "",
        "`casadi-vm-call`: one positional call of the law Function from Python per state, the parameters "
        "held as `DM` (converting them from numpy on every call would triple it); `casadi-vm-map`: "
        "the 256 states in one mapped call, per state. `c-*`: the generated step function, per call, from C.",
    ]
    if cr:
        lines += ["", reference_sentence(result)]
    ch, chc = result["batch_choices_ns_per_step"], result["batch_choices_cpu_ns_per_step"]
    lines += [
        "",
        "## Batch integrator design choices (1 thread, same trajectories)",
        "",
        "| choice | ns per step | CPU ns per step |",
        "|---|---:|---:|",
    ]
    lines += [f"| {k} | {_fmt_ns(v)} | {_fmt_ns(chc.get(k))} |" for k, v in ch.items()]
    lines += [
        "",
        "Kept: skipping obstacles beyond χa + dt·u_max (exact: they add zero); SIMD at the widest width the "
        "CPU runs, chosen at run time (AVX-512: 8 doubles, AVX2: 4; libmvec); the lean step (the wrapped "
        "heading error without its sin/cos/atan2, parameter-only instructions once per parameter set, "
        "reciprocals of invariant divisors, tanh from expm1): round-off-level differences from the VM. "
        "Each call of the lanes computes several vectors side by side (4 with AVX2, 2 with AVX-512: their "
        "statements interleaved, independent chains that hide the latency of libmvec's calls and divisions; a "
        "block of 16 trajectories shares one obstacle selection, exact as above); a comparison's 1.0/0.0 is a "
        "bit mask, not an int-to-double conversion (which AVX2 lacks). "
        "`plain tape`: the step's tape as it is, same driver. Single precision is opt-in "
        '(`precision="single"`). `backend="c"` for one trajectory uses the scalar path, bit-identical to the VM.',
    ]
    ir, before = result["callgrind_ir_per_step"], result["callgrind_ir_per_step_before"]
    lines += [
        "",
        "## Instructions per trajectory step (valgrind callgrind, inside `wb_batch_run`, 1 thread)",
        "",
        "| variant | instructions per step |",
        "|---|---:|",
    ]
    lines += [f"| before (commit 8d00682): {k} | {v:,.0f} |" for k, v in before.items()]
    per_run = result.get("callgrind_ir_per_step_before_per_run", {})
    lines += [f"| before (commit 1011430): {k} | {v:,.0f} |" for k, v in per_run.items()]
    lines += [f"| now: {k} | {_fmt_ns(v)} |" for k, v in ir.items()]
    lines += [
        "",
        "16 fixed trajectories (starts in [9, 11]², the before's) × 300 steps; load-independent. Valgrind cannot run "
        "AVX-512 code, so the counts are of the AVX2 and scalar builds. Instruction counts are not time: "
        "the lean step trades divisions (tens of cycles) for multiplications and selects, libmvec's "
        "functions differ in cost per instruction, and a block of 16 trajectories that shares one obstacle "
        "selection evaluates an obstacle for all 16 when one is near it (more instructions, less time: the "
        "interleaved vectors run side by side).",
    ]
    lines += ["", "## Targets", ""]
    names = {
        "per_core_vs_casadi_c": ("Batch 1 thread vs CasADi's C, per core ≥ {t:g}×", "{v:.3g}×"),
        "scaling": ("Scaling all threads vs 1 ≥ {t:g}× (when the machine is idle)", "{v:.3f}×"),
        "controller_c_double_ns": ("Controller call ≤ {t:g} ns in double", "{v:.0f} ns"),
        "batch_c_all_threads_vs_vm": ("Batch C over all cores ≥ {t:g}× the CasADi VM (secondary)", "{v:.3g}×"),
    }
    for key, (text, val) in names.items():
        t = tg[key]
        how = ""
        if key == "controller_c_double_ns" and cr:
            how = (
                f" (median of {cr['rounds']} rounds; {cr['c-double']['in_reference_units']:.3f} iterations of the "
                f"reference, {cr['reference']['cpu_ns_per_iter']:.1f} CPU ns each in this run)"
            )
        lines.append(
            f"- {text.format(t=t['target'])}: measured {val.format(v=t['measured'])}{how} — "
            + ("met." if t["met"] else "**missed**.")
        )
    if not tg["scaling"]["met"]:
        lines += ["", "Scaling: " + scaling_sentence(result)]
    if not tg["controller_c_double_ns"]["met"]:
        lines += [
            "",
            f"Controller: {ctrl['c-double']:.0f} ns per call in double ({cc['c-double']:.0f} ns CPU"
            + (f"; {cr['c-double']['in_reference_units']:.3f} reference iterations" if cr else "")
            + "), "
            f"{ctrl['c-float']:.0f} ns in float (the generated controllers of `codegen/`, not the batch engine). "
            "A call is bound by the latency of its libm calls in sequence: atan2 (ψ_s), sincos ψ and two tanh "
            "on every call, and per obstacle within χ_a two sincos, an exp and about fourteen divisions; the "
            "generated C keeps CasADi's arithmetic (double equal to the graph within 1e-12), so these stay.",
        ]
    for n in result["notes"]:
        lines += ["", n]
    return "\n".join(lines) + "\n"


def write_bench(
    out: Path, progress: Callable[[str], None] = lambda _m: None, quick: bool = False, stem: str = "bench"
) -> list[Path]:
    """Measure and write ``<stem>.json`` and ``<stem>.md`` under ``out`` (atomically).

    Parameters
    ----------
    out : path-like
        The folder.
    progress : callable
        Called with one line of text per measurement.
    quick : bool
        The short sizes (seconds, not minutes; ratios are noisier, targets are not judged on them).
    stem : str
        File stem: ``bench`` for the committed full benchmark.

    Returns
    -------
    list of Path
        The two files written.
    """
    out = Path(out)
    result = measure(quick=quick, progress=progress)
    with AtomicWriter() as w:
        w.text(out / f"{stem}.json", json.dumps(result, indent=2) + "\n")
        w.text(out / f"{stem}.md", markdown(result))
    return [out / f"{stem}.json", out / f"{stem}.md"]


def write_bench_quick(out: Path, progress: Callable[[str], None] = lambda _m: None) -> list[Path]:
    """The ``wheelbot-cas all`` step: :func:`write_bench` with the short sizes, as ``bench-quick.*``.

    The committed ``bench.md`` / ``bench.json`` are the full benchmark (``wheelbot-cas bench``);
    a quick run must not replace them with a weaker measurement, so it is written beside them.

    Parameters
    ----------
    out : path-like
        The folder.
    progress : callable
        Called with one line of text per measurement.
    """
    return write_bench(out, progress=progress, quick=True, stem="bench-quick")
