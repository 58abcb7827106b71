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

Each number is the best of a few repeats. Timings differ between runs and machines:
``bench.json``/``bench.md`` are checked by schema only, never byte-compared.
"""

from __future__ import annotations

import json
import math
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
TARGET_CONTROLLER_NS = 200.0


def _best(fn, repeats: int) -> tuple[float, float]:
    """(wall, CPU) seconds of the repeat with the least wall time; CPU is the process time
    (all threads), which excludes time the process waited for a core on a shared machine."""
    best = (math.inf, math.inf)
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def _sizes(quick: bool) -> dict:
    if quick:
        return {"scipy_steps": 50, "vm_steps": 500, "c_steps": 2000, "batch_traj": 16, "batch_steps": 1000,
                "ctrl_reps": 200_000, "vm_calls": 300, "vm_map": 2000, "repeats": 2}  # fmt: skip
    return {"scipy_steps": 500, "vm_steps": 4000, "c_steps": 20000, "batch_traj": 256, "batch_steps": 4000,
            "ctrl_reps": 2_000_000, "vm_calls": 3000, "vm_map": 20000, "repeats": 3}  # fmt: skip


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

    progress("bench: casadi generated C of the mapaccum")
    G = _casadi_c_mapaccum(law, z["c_steps"])
    G(x0, p, dt)
    put(sim, "casadi-c", _best(lambda: G(x0, p, dt), reps), z["c_steps"])

    progress("bench: batch C integrator")
    threads = batch.default_threads()
    rng = np.random.default_rng(0)
    M = z["batch_traj"]
    starts = np.column_stack([rng.uniform(9, 11, M), rng.uniform(9, 11, M), rng.uniform(-np.pi, np.pi, M)])
    import dataclasses

    from wheelbot_cas.config.scenario import Sim

    sb = dataclasses.replace(s, sim=Sim(z["batch_steps"] * dt, dt, s.sim.tol))
    batch.simulate_batch(sb, starts[:2], early_exit=False)
    for key, th in (("batch-c-1-thread", 1), ("batch-c-all-threads", threads)):
        t = _best(lambda th=th: batch.simulate_batch(sb, starts, early_exit=False, threads=th), reps)
        put(sim, key, t, M * z["batch_steps"])

    # design choice measured side by side: skipping obstacles beyond chi_a (kept) vs evaluating all
    def one_thread(**kw):
        batch.simulate_batch(sb, starts[:2], early_exit=False, **kw)
        wall, _ = _best(lambda: batch.simulate_batch(sb, starts, early_exit=False, threads=1, **kw), reps)
        return wall / (M * z["batch_steps"]) * 1e9

    simd = batch.simd_available()
    choices = {
        "scalar, all obstacles": one_thread(simd=False, skip_far_obstacles=False),
        "scalar, skip far obstacles": one_thread(simd=False),
        "simd, skip far obstacles": one_thread(simd=True) if simd else None,
    }
    if not simd:
        notes.append("simd: this machine has no AVX2 + libmvec; the batch rows are scalar.")

    progress("bench: controller latency")
    rec = from_scenario(s)
    # states along the Fig. 12 trajectory (the vm backend), so near/far obstacles occur as in use
    from wheelbot_cas.simulation import simulate

    tr = simulate(s, backend="vm").trajectory
    pick = np.linspace(0, tr.t.size - 1, 256).astype(int)
    states = np.column_stack([tr.x[pick], tr.y[pick], tr.psi[pick]])
    for prec in ("double", "float"):
        lib = controller_library(prec)
        r = rec.record(prec, lib.spec.max_obstacles)
        lib.latency_ns("avoidance", states, r, 1000)
        t = _best(lambda lib=lib, r=r: lib.latency_ns("avoidance", states, r, z["ctrl_reps"]), reps)
        put(ctrl, f"c-{prec}", t, z["ctrl_reps"])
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
    targets = {
        "batch_c_all_threads_vs_vm": {"target": TARGET_BATCH_SPEEDUP, "measured": speedup,
                                      "met": bool(speedup >= TARGET_BATCH_SPEEDUP)},
        "controller_c_double_ns": {"target": TARGET_CONTROLLER_NS, "measured": ctrl["c-double"],
                                   "met": bool(ctrl["c-double"] <= TARGET_CONTROLLER_NS)},
    }  # fmt: skip
    return {
        "scenario": SCENARIO,
        "dt": dt,
        "quick": quick,
        "sim_ns_per_step": sim,
        "ratio_vs_vm": ratio,
        "controller_ns_per_call": ctrl,
        "sim_cpu_ns_per_step": {k: cpu_sim[k] for k in sim},
        "controller_cpu_ns_per_call": {k: cpu_ctrl[k] for k in ctrl},
        "batch_choices_ns_per_step": choices,
        "targets": targets,
        "sizes": z,
        "notes": notes,
        "machine": {
            "cores": os.cpu_count(),
            "load_average_1min": load,
            "threads": threads,
            "cpu": _cpu(),
            "compiler": _compiler_line(),
            "flags": " ".join((*STRICT_FLAGS, *OPT_FLAGS, "-fopenmp")),
            "python": platform.python_version(),
            "casadi": ca.__version__,
            "platform": platform.platform(),
        },
    }


def _fmt_ns(v) -> str:
    return "—" if v is None else f"{v:,.0f}"


def _fmt_ratio(v) -> str:
    return "—" if v is None else f"{v:.3g}×"


def markdown(result: dict) -> str:
    """``bench.md`` text of a :func:`measure` result."""
    m, sim, ratio, ctrl, tg = (result[k] for k in ("machine", "sim_ns_per_step", "ratio_vs_vm",
                                                    "controller_ns_per_call", "targets"))  # fmt: skip
    lines = [
        "# Benchmark: integrators and controllers side by side",
        "",
        "Generated by `wheelbot-cas bench`" + (" --quick" if result["quick"] else "") + f" in one run on {m['cpu']}, "
        f"{m['cores']} cores, {m['compiler']}, flags `{m['flags']}`, Python {m['python']}, CasADi {m['casadi']}.",
        "Timings vary between runs and machines; this file and `bench.json` are regenerated, not byte-compared. "
        "ns = wall time (best of the repeats); CPU ns = process time of that repeat, summed over threads "
        "(on a shared machine wall > CPU when the process waited for a core).",
        "",
        f"## Closed loop of {result['scenario']} (law (22), RK4, dt = {result['dt']} s)",
        "",
        "| backend | ns per closed-loop step | throughput vs CasADi VM | CPU ns per step |",
        "|---|---:|---:|---:|",
    ]
    cs, cc = result["sim_cpu_ns_per_step"], result["controller_cpu_ns_per_call"]
    lines += [f"| `{k}` | {_fmt_ns(sim[k])} | {_fmt_ratio(ratio[k])} | {_fmt_ns(cs[k])} |" for k in SIM_KEYS]
    lines += [
        "",
        "`python-scipy`: plain-Python right-hand side (translated from the graph's tape) in "
        "`scipy.integrate.solve_ivp` (RK45, max_step = dt), per solver step. `casadi-c`: CasADi's C of the "
        "same `mapaccum` as `casadi-vm`, one trajectory. `batch-c-*`: `simulate_batch`, "
        f"{result['sizes']['batch_traj']} trajectories × {result['sizes']['batch_steps']} steps, no early exit.",
        "",
        "## Controller call latency (law (22), two obstacles, 256 states along the Fig. 12 trajectory)",
        "",
        "| variant | ns per call | CPU ns per call |",
        "|---|---:|---:|",
    ]
    lines += [f"| `{k}` | {_fmt_ns(ctrl[k])} | {_fmt_ns(cc[k])} |" for k in CONTROLLER_KEYS]
    lines += [
        "",
        "`casadi-vm-call`: one positional call of the law Function from Python per state, the parameters "
        "held as `DM` (converting them from numpy on every call would triple it); `casadi-vm-map`: "
        "the 256 states in one mapped call, per state. `c-*`: the generated step function, per call, from C.",
    ]
    ch = result["batch_choices_ns_per_step"]
    lines += [
        "",
        "## Batch integrator design choices (1 thread, same trajectories)",
        "",
        "| choice | ns per step |",
        "|---|---:|",
    ]
    lines += [f"| {k} | {_fmt_ns(v)} |" for k, v in ch.items()]
    lines += [
        "",
        "Kept: skipping obstacles beyond χa + dt·u_max (exact: they add zero) and, where available, SIMD "
        '(4 trajectories per AVX2 vector, libmvec; round-off-level differences from the VM). `backend="c"` '
        "for one trajectory uses the scalar path, bit-identical to the VM.",
    ]
    b, c = tg["batch_c_all_threads_vs_vm"], tg["controller_c_double_ns"]
    lines += [
        "",
        "## Targets",
        "",
        f"- Batch C over all cores ≥ {b['target']:g}× the CasADi VM: measured {b['measured']:.3g}× — "
        + ("met." if b["met"] else "**missed** (see below)."),
        f"- Controller call ≤ {c['target']:g} ns in double: measured {c['measured']:.0f} ns — "
        + ("met." if c["met"] else "**missed**."),
    ]
    load = m.get("load_average_1min")
    busy = f"the 1-minute load average was {load:.2f} on {m['cores']} cores when the run started" if load else ""
    if not b["met"]:
        per_core = ratio["batch-c-1-thread"]
        lines += [
            "",
            f"Why the batch target is missed: one thread of the batch integrator runs at {per_core:.3g}× the VM; "
            f"all {m['threads']} threads give {ratio['batch-c-all-threads']:.3g}× "
            f"({ratio['batch-c-all-threads'] / max(per_core, 1e-9):.2g}× the 1-thread row; {busy}). "
            f"At this per-thread speed {b['target']:g}× needs ≈ {b['target'] / max(per_core, 1e-9):.2g} "
            "fully available cores. In CPU time (which excludes waiting for a core) one thread costs "
            f"{cs['batch-c-1-thread']:,.0f} ns per step against the VM's {cs['casadi-vm']:,.0f} ns, i.e. "
            f"{cs['casadi-vm'] / cs['batch-c-1-thread']:.3g}× per core; on {m['cores']} free cores that would be "
            f"≈ {m['cores'] * cs['casadi-vm'] / cs['batch-c-1-thread']:.3g}×.",
        ]
    if not c["met"]:
        lines += [
            "",
            f"Controller: {c['measured']:.0f} ns per call in double ({cc['c-double']:.0f} ns CPU), "
            f"{ctrl['c-float']:.0f} ns in float. A call "
            "checks the struct, gates the obstacles by χa and, near an obstacle, evaluates the law with the "
            f"obstacle's Gaussian, its gradient and Hessian; {busy}.",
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
