"""The controllers on microcontroller targets: cross-build for Cortex-M4F and Cortex-M0+, single
precision proven on the M4F objects, the reference-vector test on QEMU's mps2-an386, and the
measured footprint file up to date.

Tests needing arm-none-eabi-gcc/newlib or qemu-system-arm skip when those are absent (.ci/run
installs them, so CI runs them)."""

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from wheelbot_cas.codegen import footprint
from wheelbot_cas.codegen.controllers import LIBRARY_SOURCES
from wheelbot_cas.codegen.project import codegen_files

#: cross-builds and emulator runs of every variant
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
CODEGEN = ROOT / "codegen"
HAVE_ARM = all(shutil.which(t) for t in ("make", "arm-none-eabi-gcc", "arm-none-eabi-nm", "arm-none-eabi-objdump"))
HAVE_QEMU = shutil.which("qemu-system-arm") is not None
needs_arm = pytest.mark.skipif(
    not HAVE_ARM,
    reason="arm-none-eabi-gcc/nm/objdump or make not installed "
    "(apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi; .ci/run does)",
)
needs_qemu = pytest.mark.skipif(
    not (HAVE_ARM and HAVE_QEMU),
    reason="qemu-system-arm or the ARM toolchain not installed (apt-get install qemu-system-arm)",
)


def test_ci_runs_the_microcontroller_tests():
    """.ci/run installs the tools and sets WHEELBOT_CAS_REQUIRE_ARM=1: there, a skip would hide a failure."""
    if os.environ.get("WHEELBOT_CAS_REQUIRE_ARM") == "1":
        assert HAVE_ARM and HAVE_QEMU and Path("/usr/lib/arm-none-eabi/include/math.h").exists()


QEMU = ["qemu-system-arm", *footprint.QEMU[1:-3], "-kernel"]  # the bench command without -icount
VARIANTS = [f"{cpu}-{opt}/{prec}" for cpu in ("m4f", "m0plus") for opt in ("Os", "O2") for prec in ("double", "float")]
DOUBLE_RUNTIME = re.compile(r"^__aeabi_(d[a-z0-9]+|f2d|d2f|[ul]?l2d|[ui]2d)$")
DOUBLE_LIBM = {
    "sin",
    "cos",
    "tan",
    "atan",
    "atan2",
    "tanh",
    "exp",
    "log",
    "sqrt",
    "pow",
    "fmin",
    "fmax",
    "fabs",
    "sincos",
    "hypot",
    "floor",
    "ceil",
    "round",
    "trunc",
    "copysign",
    "expm1",
    "log1p",
}


@pytest.fixture(scope="module")
def arm_build(tmp_path_factory):
    """`make arm` in a copy of codegen/: every cross-built variant (compile errors fail here)."""
    if not HAVE_ARM:
        pytest.skip("ARM toolchain not installed")
    work = tmp_path_factory.mktemp("arm") / "codegen"
    shutil.copytree(CODEGEN, work, ignore=shutil.ignore_patterns("build"))
    proc = subprocess.run(["make", "-C", str(work), "-j4", "arm"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    return work


def _undefined(obj):
    out = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def _instructions(obj):
    """(mnemonic, operands) of every instruction of ``obj`` (arm-none-eabi-objdump -d)."""
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", str(obj)], capture_output=True, text=True, check=True)
    rows = re.findall(r"^\s*[0-9a-f]+:\t[0-9a-f ]+\t(\S+)\s*([^\n]*)$", dis.stdout, re.MULTILINE)
    assert rows, obj
    return rows


@needs_arm
def test_make_arm_builds_every_variant_with_double_promotion_an_error(arm_build):
    makefile = (arm_build / "Makefile").read_text()
    assert "-Wdouble-promotion" in makefile and "-Werror" in makefile
    for v in VARIANTS:
        d = arm_build / "build" / "arm" / v
        lib = "libwheelbot_float.a" if v.endswith("float") else "libwheelbot.a"
        for f in (lib, "test/test_wheelbot.elf", "arm/bench.elf", "probe0.elf", "probe1.elf", "probe2.elf"):
            assert (d / f).is_file(), f"{v}: {f} missing"


@needs_arm
@pytest.mark.parametrize("opt", ["Os", "O2"])
def test_m4f_float_objects_use_no_double_precision(arm_build, opt):
    d = arm_build / "build" / "arm" / f"m4f-{opt}" / "float"
    seen, f32 = set(), 0
    for src in LIBRARY_SOURCES:
        obj = d / src.replace(".c", ".o")
        undefined = _undefined(obj)
        seen |= undefined
        assert not {s for s in undefined if DOUBLE_RUNTIME.match(s)}, f"{src}: soft-double calls"
        assert not undefined & DOUBLE_LIBM, f"{src}: double libm calls {undefined & DOUBLE_LIBM}"
        code = _instructions(obj)
        # (vpush/vpop {d8-d9} only save callee-saved s16-s19; an f64 operation would be .f64 or a vmov of d<n>)
        bad = [i for i in code if ".f64" in i[0] or (i[0].startswith("vmov") and re.search(r"\bd\d+\b", i[1]))]
        assert not bad, f"{src}: double-precision VFP code {bad[:3]}"
        f32 |= sum(".f32" in i[0] for i in code)
    assert f32 > 10  # the single-precision FPU is used
    assert {"sinf", "atan2f", "tanhf", "expf", "sqrtf"} <= seen
    # the same check sees the soft-double calls of the double build and of the linked float firmware none
    dd = arm_build / "build" / "arm" / f"m4f-{opt}" / "double"
    dbl = set().union(*(_undefined(dd / s.replace(".c", ".o")) for s in LIBRARY_SOURCES))
    assert {"__aeabi_dmul", "__aeabi_ddiv"} <= dbl and {"sin", "tanh"} <= dbl
    for probe in ("probe1.elf", "probe2.elf"):
        syms = subprocess.run(["arm-none-eabi-nm", str(d / probe)], capture_output=True, text=True, check=True).stdout
        names = {line.split()[-1] for line in syms.splitlines()}
        assert not {s for s in names if DOUBLE_RUNTIME.match(s)}, f"{probe}: soft-double routines linked in"
        assert "wheelbot_positioning_step" in names or "wheelbot_avoidance_step" in names


@needs_qemu
@pytest.mark.parametrize("variant", VARIANTS)
def test_reference_vectors_pass_on_the_emulated_board(arm_build, variant):
    elf = arm_build / "build" / "arm" / variant / "test" / "test_wheelbot.elf"
    proc = subprocess.run([*QEMU, str(elf)], cwd=arm_build, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    prec = variant.split("/")[1]
    assert f"positioning ({prec}): 128 rows, 0 failures" in proc.stdout
    assert f"avoidance ({prec}): 128 rows, 0 failures" in proc.stdout


@needs_qemu
def test_the_emulated_test_fails_when_it_should(arm_build, tmp_path):
    """A corrupted reference value makes the firmware exit non-zero through semihosting."""
    elf = arm_build / "build" / "arm" / "m4f-O2" / "double" / "test" / "test_wheelbot.elf"  # checks every row
    (tmp_path / "test").mkdir()
    for name in ("reference_positioning.txt", "reference_avoidance.txt"):
        shutil.copy(arm_build / "test" / name, tmp_path / "test" / name)
    path = tmp_path / "test" / "reference_positioning.txt"
    lines = path.read_text().splitlines()
    row = lines[3].split()
    row[10] = repr(float(row[10]) + 0.5)  # u of the first row
    lines[3] = " ".join(row)
    path.write_text("\n".join(lines) + "\n")
    proc = subprocess.run([*QEMU, str(elf)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    assert "positioning row 0" in proc.stderr + proc.stdout


@needs_qemu
def test_make_arm_test_target(arm_build):
    proc = subprocess.run(["make", "-C", str(arm_build), "arm-test"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.count("128 rows, 0 failures") == 2 * len(VARIANTS)


@needs_arm
@pytest.mark.skipif(shutil.which("cmake") is None, reason="cmake not installed")
@pytest.mark.parametrize("cpu", ["cortex-m4f", "cortex-m0plus"])
def test_cmake_toolchain_file_cross_builds_both_libraries(tmp_path, cpu):
    build = tmp_path / "build"
    toolchain = CODEGEN / "arm" / "toolchain-arm-none-eabi.cmake"
    for cmd in (
        [
            "cmake",
            "-S",
            str(CODEGEN),
            "-B",
            str(build),
            f"-DCMAKE_TOOLCHAIN_FILE={toolchain}",
            f"-DWHEELBOT_ARM_CPU={cpu}",
        ],
        ["cmake", "--build", str(build), "--verbose"],
    ):
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    assert (build / "libwheelbot.a").is_file() and (build / "libwheelbot_float.a").is_file()
    assert "-Wdouble-promotion" in proc.stdout
    assert ("-mfpu=fpv4-sp-d16" in proc.stdout) == (cpu == "cortex-m4f")


def test_cmake_toolchain_file_refuses_an_unknown_cpu(tmp_path):
    if shutil.which("cmake") is None or not HAVE_ARM:
        pytest.skip("cmake or the ARM toolchain not installed")
    toolchain = CODEGEN / "arm" / "toolchain-arm-none-eabi.cmake"
    proc = subprocess.run(
        [
            "cmake",
            "-S",
            str(CODEGEN),
            "-B",
            str(tmp_path),
            f"-DCMAKE_TOOLCHAIN_FILE={toolchain}",
            "-DWHEELBOT_ARM_CPU=z80",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0 and "WHEELBOT_ARM_CPU must be" in proc.stderr


def test_footprint_file_was_measured_on_the_current_sources():
    """codegen/FOOTPRINT.md is measured, not regenerated: its digest must match the generated files."""
    text = (CODEGEN / "FOOTPRINT.md").read_text()
    assert footprint.recorded_digest(text) == footprint.digest_files(codegen_files()), (
        "codegen/ changed since the footprint was measured: run `python -m wheelbot_cas.codegen.footprint`"
    )
    assert "FOOTPRINT.md" in (CODEGEN / "README.md").read_text()
    for label, _cpu, _prec in footprint.TARGETS:
        assert label in text


def test_static_stack_follows_the_call_graph(tmp_path):
    ci = tmp_path / "a.ci"
    ci.write_text(
        'node: { title: "wheelbot_avoidance_step" label: "s\\nf.c:1:1\\n40 bytes (static)" }\n'
        'node: { title: "wheelbot_avoidance_check" label: "c\\nf.c:1:1\\n8 bytes (static)" }\n'
        'node: { title: "wheelbot_avoidance_graph_k0_direct" label: "g\\nf.c:1:1\\n16 bytes (static)" }\n'
        'node: { title: "wheelbot_avoidance_graph_k1_direct" label: "g\\nf.c:1:1\\n64 bytes (static)" }\n'
        'node: { title: "wheelbot_avoidance_graph_k1" label: "g\\nf.c:1:1\\n900 bytes (static)" }\n'
        'edge: { sourcename: "wheelbot_avoidance_step" targetname: "wheelbot_avoidance_check" label: "x" }\n'
        'edge: { sourcename: "wheelbot_avoidance_step" targetname: "__indirect_call" label: "x" }\n'
        'edge: { sourcename: "wheelbot_avoidance_graph_k1_direct" targetname: "sinf" label: "x" }\n'
    )
    size, bounded, ext = footprint.static_stack([ci])["wheelbot_avoidance_step"]
    assert (size, bounded, ext) == (104, True, ["sinf"])


@needs_qemu
@pytest.mark.slow
def test_footprint_measures_every_target():
    results = footprint.measure(CODEGEN)
    for (cpu, _opt, prec), v in results.items():
        assert v.instructions["positioning"] and v.instructions["avoidance"]
        assert min(v.instructions["positioning"]) > 50
        assert v.stack_measured["avoidance"] > 0 and v.stack_static["avoidance"][0] > 0
        if cpu == "m4f" and prec == "float":
            assert not v.double_runtime
    f, d = results["m4f", "O2", "float"], results["m4f", "O2", "double"]
    assert sum(d.instructions["avoidance"]) > 5 * sum(f.instructions["avoidance"])  # soft-double is slow
