"""Footprint of the controllers on Cortex-M targets, measured, written to ``codegen/FOOTPRINT.md``.

Run ``python -m wheelbot_cas.codegen.footprint`` (needs ``arm-none-eabi-gcc`` with newlib,
``qemu-system-arm`` and ``make``). It copies ``codegen/`` to a temporary folder, runs
``make arm`` there and measures, for Cortex-M4F in float and in double (soft-double: the FPU
is single precision) and for Cortex-M0+ (no FPU) in both precisions, at ``-Os`` and ``-O2``:

* flash and RAM of the controller objects (``arm-none-eabi-size``), and of the smallest
  firmware using one controller (``arm/probe.c``) minus the same firmware without it: the
  controller with every libm and run-time routine it pulls in (``--gc-sections``);
* the worst-case stack of each step function from ``-fstack-usage``/``-fcallgraph-info``
  along the call graph through the generated graph code (the wrapper's indirect call of the
  avoidance law resolved to all ``wheelbot_avoidance_graph_k*_direct``), library frames only, and
  the stack high-water mark measured on the emulator (``arm/bench.c``, libm included);
* the instructions executed per call on ``qemu-system-arm -M mps2-an386 -icount shift=6``,
  over the rows of the reference vectors (avoidance: per number k of obstacles within χ_a,
  the ones the wrapper hands to the law).

The file is not byte-compared with a regeneration (the tools are not everywhere); it records
the SHA-256 of the files it measured, and the test suite checks that digest against the
current generated files, so a stale table is detected without the tools.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from wheelbot_cas.codegen.controllers import LIBRARY_SOURCES

#: Programs the measurement needs.
TOOLS = ("make", "arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "qemu-system-arm")
#: (label, make cpu, precision) of the columns.
TARGETS = (
    ("M4F float", "m4f", "float"),
    ("M4F double", "m4f", "double"),
    ("M0+ float", "m0plus", "float"),
    ("M0+ double", "m0plus", "double"),
)
OPTS = ("Os", "O2")
#: Emulator command of the bench (instructions counted by -icount, semihosting for I/O).
QEMU = (
    "qemu-system-arm -M mps2-an386 -display none -monitor none -serial null "
    "-semihosting-config enable=on,target=native -icount shift=6 -kernel"
).split()
DIGEST_MARK = "sources-sha256:"


def digest_files(files: Mapping[str, str]) -> str:
    """SHA-256 over what the footprint depends on: library C and headers, ``arm/``, Makefile, reference vectors."""
    h = hashlib.sha256()
    for rel in sorted(files):
        if (
            rel in LIBRARY_SOURCES
            or rel.endswith(".h")
            or rel.startswith(("arm/", "test/reference_"))
            or rel == "Makefile"
        ):
            h.update(rel.encode() + b"\0" + files[rel].encode() + b"\0")
    return h.hexdigest()


def missing_tools() -> list[str]:
    """The programs of :data:`TOOLS` not on ``PATH``."""
    return [t for t in TOOLS if shutil.which(t) is None]


def _run(cmd, cwd=None) -> str:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def _size(paths) -> tuple[int, int, int]:
    """(text, data, bss) summed over ``paths`` (Berkeley format of arm-none-eabi-size)."""
    out = _run(["arm-none-eabi-size", *map(str, paths)])
    tot = [0, 0, 0]
    for line in out.splitlines()[1:]:
        for i, v in enumerate(line.split()[:3]):
            tot[i] += int(v)
    return tot[0], tot[1], tot[2]


_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "[^"]*\\n(\d+) bytes \((\w[\w,]*)\)')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def static_stack(ci_files) -> dict[str, tuple[int, bool, list[str]]]:
    """Worst-case stack per function from ``.ci`` call graphs: ``{fn: (bytes, bounded, external callees)}``.

    A function's figure is its frame plus the deepest callee; an indirect call from the avoidance
    wrapper is any ``wheelbot_avoidance_graph_k*_direct`` (the entries it calls); callees without a
    node (libm, the compiler's run-time) count 0 and are listed. ``bounded`` is False if a frame on
    the path is dynamic or the graph has a cycle.
    """
    frames, edges = {}, {}
    for ci in ci_files:
        text = Path(ci).read_text()
        for name, size, kind in _NODE.findall(text):
            frames[name] = (int(size), kind == "static" or kind == "dynamic,bounded")
        for a, b in _EDGE.findall(text):
            edges.setdefault(a, []).append(b)
    graphs = sorted(f for f in frames if re.fullmatch(r"wheelbot_avoidance_graph_k\d+_direct", f))

    def callees(fn):
        out = []
        for c in edges.get(fn, []):
            out += graphs if c == "__indirect_call" else [c]
        return out

    memo = {}

    def walk(fn, stack=()):
        if fn in memo:
            return memo[fn]
        if fn in stack:
            return 0, False, []
        size, ok = frames[fn]
        deepest, ext = 0, []
        for c in callees(fn):
            if c not in frames:
                ext.append(c)
                continue
            d, ok_c, ext_c = walk(c, (*stack, fn))
            deepest, ok, ext = max(deepest, d), ok and ok_c, ext + ext_c
        memo[fn] = (size + deepest, ok, sorted(set(ext)))
        return memo[fn]

    return {fn: walk(fn) for fn in frames}


@dataclass
class Variant:
    """Measurements of one (cpu, optimisation, precision) build."""

    objects: dict[str, tuple[int, int, int]] = field(default_factory=dict)  # law -> size of its two objects
    linked: dict[str, tuple[int, int, int]] = field(default_factory=dict)  # law -> probe minus empty probe
    stack_static: dict[str, tuple[int, bool, list[str]]] = field(default_factory=dict)
    stack_measured: dict[str, int] = field(default_factory=dict)
    instructions: dict[str, list[float]] = field(default_factory=dict)  # law or "avoidance k=i" -> per row
    double_runtime: list[str] = field(default_factory=list)  # __aeabi_d* etc. in the linked probes


DOUBLE_RUNTIME = re.compile(r"^__aeabi_(d\w+|f2d|d2f|[ul]?l?2d)$|^__(adddf3|muldf3|divdf3|subdf3|extendsfdf2)$")


def _bench(elf: Path, cwd: Path) -> dict[str, list[float]]:
    out = _run([*QEMU, str(elf)], cwd=cwd)
    m = re.search(r"reps (\d+) calibration instructions (\d+) ticks (\d+)", out)
    if not m or "done" not in out:
        raise RuntimeError(f"{elf}: unexpected bench output:\n{out}")
    reps, per_tick = int(m[1]), int(m[2]) / int(m[3])
    res: dict[str, list[float]] = {}
    stack: dict[str, int] = {}
    seen = set()
    for law, i, k, rc, ticks, base, st in re.findall(
        r"row (\w+) (\d+) k (-?\d+) rc (-?\d+) ticks (\d+) base (\d+) stack (\d+)", out
    ):
        if int(rc) != 0:
            raise RuntimeError(f"{elf}: a reference row returned {rc}")
        n = (int(ticks) - int(base)) * per_tick / reps
        if (law, i) not in seen:  # the reference row itself, not its all-obstacles-near variant
            res.setdefault(law, []).append(n)
            seen.add((law, i))
        if law == "avoidance":
            res.setdefault(f"avoidance k={k}", []).append(n)
        stack[law] = max(stack.get(law, 0), int(st))
    res["_stack"] = stack  # type: ignore[assignment]
    return res


def measure(codegen: Path, jobs: int = 4) -> dict[tuple[str, str, str], Variant]:
    """Build ``codegen/`` (a copy) for the microcontrollers and measure every variant."""
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / "codegen"
        shutil.copytree(codegen, work, ignore=shutil.ignore_patterns("build"))
        _run(["make", "-C", str(work), f"-j{jobs}", "arm"])
        for _label, cpu, prec in TARGETS:
            for opt in OPTS:
                d = work / "build" / "arm" / f"{cpu}-{opt}" / prec
                v = Variant()
                for law in ("positioning", "avoidance"):
                    v.objects[law] = _size([d / f"wheelbot_{law}.o", d / f"wheelbot_{law}_graph.o"])
                base = _size([d / "probe0.elf"])
                for i, law in ((1, "positioning"), (2, "avoidance")):
                    full = _size([d / f"probe{i}.elf"])
                    v.linked[law] = tuple(a - b for a, b in zip(full, base, strict=True))
                    syms = _run(["arm-none-eabi-nm", str(d / f"probe{i}.elf")]).split()
                    v.double_runtime += sorted({s for s in syms if DOUBLE_RUNTIME.match(s)} - set(v.double_runtime))
                st = static_stack(sorted(d.glob("wheelbot_*.ci")))
                for law in ("positioning", "avoidance"):
                    v.stack_static[law] = st[f"wheelbot_{law}_step"]
                bench = _bench(d / "arm" / "bench.elf", work)
                v.stack_measured = bench.pop("_stack")
                v.instructions = bench
                result[cpu, opt, prec] = v
    return result


def _versions() -> str:
    gcc = _run(["arm-none-eabi-gcc", "--version"]).splitlines()[0]
    qemu = _run(["qemu-system-arm", "--version"]).splitlines()[0]
    return f"{gcc}; {qemu}"


def _fmt_n(x: float) -> str:
    return f"{round(x):,}".replace(",", " ")


def render(results: dict[tuple[str, str, str], Variant], digest: str, versions: str) -> str:
    """The Markdown text of ``FOOTPRINT.md``."""
    cols = [label for label, _c, _p in TARGETS]
    head = "| | " + " | ".join(cols) + " |\n|---|" + "---:|" * len(cols) + "\n"
    lines = [
        "# Footprint of the controllers on Cortex-M (MEASURED)",
        "",
        "Written by `python -m wheelbot_cas.codegen.footprint` (needs `arm-none-eabi-gcc`, newlib,",
        "`qemu-system-arm`, `make`); not byte-compared with a regeneration, but the tests check that",
        f"the digest below matches the current generated files. Tools: {versions}.",
        "",
        "Targets: Cortex-M4F `-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard` (its FPU is",
        "single precision: **double runs in software**, `__aeabi_d*` of libgcc) and Cortex-M0+",
        "`-mcpu=cortex-m0plus -mthumb` (no FPU: both precisions in software), newlib's libm.",
        "Instructions per call are counted on `qemu-system-arm -M mps2-an386 -icount shift=6`",
        "(SysTick then counts executed instructions; calibrated by a loop of known length; the",
        "overhead of the measuring loop subtracted) over the 128 rows of `test/reference_*.txt`;",
        "per number of obstacles near (within χ_a: what the law is evaluated with) they include, with",
        "all slots near, every 8th avoidance row re-run with all obstacles at χ_a/2 from the robot.",
        "The M0+ code (ARMv6-M) runs on the same emulated board (ARMv7-M executes it unchanged):",
        "its figures are instructions, not cycles (an M0+ takes 1-2 cycles for most of them,",
        "an M4 about 1; flash wait states come on top).",
        "",
        "* **flash / RAM, objects**: `text + data` / `data + bss` of `wheelbot_<law>.o` and",
        "  `wheelbot_<law>_graph.o`; **linked**: firmware `arm/probe.c` calling that step minus",
        "  the same firmware without it, `--gc-sections`: includes the libm and run-time routines",
        "  it pulls in (RAM: newlib's `errno`/reentrancy data, if any).",
        "* **stack, static**: `-fstack-usage` frames along the `-fcallgraph-info` call graph from",
        "  the step function through the generated graph code (library frames only); **measured**:",
        "  high-water mark of one call on the emulator (stack painted), libm and run-time included,",
        "  maximum over the rows.",
        "",
    ]
    for opt in OPTS:
        lines.append(f"## `-{opt}`")
        lines.append("")
        lines.append(head.rstrip("\n"))
        for law in ("positioning", "avoidance"):
            name = "law (9) positioning" if law == "positioning" else "law (22) avoidance"
            vs = [results[c, opt, p] for _l, c, p in TARGETS]

            def row(what, vals, name=name):
                lines.append(f"| {name}: {what} | " + " | ".join(vals) + " |")

            row("flash, objects [B]", [str(v.objects[law][0] + v.objects[law][1]) for v in vs])
            row("flash, linked with libm [B]", [str(v.linked[law][0] + v.linked[law][1]) for v in vs])
            row(
                "RAM, objects / linked [B]",
                [f"{v.objects[law][1] + v.objects[law][2]} / {v.linked[law][1] + v.linked[law][2]}" for v in vs],
            )
            row(
                "stack, static (library) [B]",
                [f"{v.stack_static[law][0]}" + ("" if v.stack_static[law][1] else " (unbounded)") for v in vs],
            )
            row("stack, measured [B]", [str(v.stack_measured[law]) for v in vs])
            keys = (
                [law]
                if law == "positioning"
                else [law] + sorted(k for k in vs[0].instructions if k.startswith("avoidance k="))
            )
            for k in keys:
                label = (
                    "instructions/call, mean (max) over the rows"
                    if k == law
                    else f"… with {k.split('=')[1]} obstacle(s) near"
                )
                row(
                    label,
                    [f"{_fmt_n(statistics.fmean(v.instructions[k]))} ({_fmt_n(max(v.instructions[k]))})" for v in vs],
                )
            f, d = vs[0].instructions[law], vs[1].instructions[law]
            lines.append(
                f"| {name}: M4F double / M4F float, instructions | | "
                f"{statistics.fmean(d) / statistics.fmean(f):.1f}× | | |"
            )
        lines.append("")
    ext = sorted({e for v in results.values() for law in v.stack_static for e in v.stack_static[law][2]})
    lines.append(
        "External callees of the step functions (not in the static stack figure): "
        + ", ".join(f"`{e}`" for e in ext)
        + "."
    )
    lines.append("")
    clean = [f"`{c}-{o}`" for (c, o, p), v in results.items() if p == "float" and c == "m4f" and not v.double_runtime]
    lines.append(
        "Double-precision run-time routines in the linked M4F float firmware: "
        + ("none" if len(clean) == len(OPTS) else "PRESENT")
        + " (checked with `arm-none-eabi-nm`; "
        "the test suite checks the objects as well)."
    )
    lines.append("")
    lines.append(f"<!-- {DIGEST_MARK} {digest} -->")
    return "\n".join(lines) + "\n"


def recorded_digest(text: str) -> str | None:
    """The digest a ``FOOTPRINT.md`` text records, or None."""
    m = re.search(re.escape(DIGEST_MARK) + r"\s*([0-9a-f]{64})", text)
    return m[1] if m else None


def main(argv: list[str] | None = None) -> int:
    """Command line: measure and write ``FOOTPRINT.md``."""
    ap = argparse.ArgumentParser(prog="python -m wheelbot_cas.codegen.footprint", description=__doc__.splitlines()[0])
    ap.add_argument("--codegen", default="codegen", help="the generated folder (default: codegen)")
    ap.add_argument("--out", default=None, help="output file (default: CODEGEN/FOOTPRINT.md)")
    ap.add_argument("-j", "--jobs", type=int, default=4)
    args = ap.parse_args(argv)
    missing = missing_tools()
    if missing:
        print(
            f"footprint: missing tools {', '.join(missing)} (apt-get install gcc-arm-none-eabi "
            "libnewlib-arm-none-eabi qemu-system-arm make)",
            file=sys.stderr,
        )
        return 3
    codegen = Path(args.codegen)
    files = {
        p.relative_to(codegen).as_posix(): p.read_text()
        for p in codegen.rglob("*")
        if p.is_file() and "build" not in p.relative_to(codegen).parts
    }
    text = render(measure(codegen, args.jobs), digest_files(files), _versions())
    out = Path(args.out) if args.out else codegen / "FOOTPRINT.md"
    from wheelbot_cas.base.atomic import AtomicWriter

    with AtomicWriter() as w:
        w.text(out, text)
    print(f"  wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
