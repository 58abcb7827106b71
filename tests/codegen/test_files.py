"""The committed codegen/ folder is exactly what `wheelbot-cas codegen` regenerates, and it
builds with a strict C99 compiler in both precisions, with no Python involved."""

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from wheelbot_cas.build.compiler import STRICT_FLAGS
from wheelbot_cas.build.csource import LIBM
from wheelbot_cas.cli import main
from wheelbot_cas.codegen.controllers import LIBRARY_SOURCES, ControllerSpec
from wheelbot_cas.codegen.project import codegen_files

ROOT = Path(__file__).resolve().parents[2]
CODEGEN = ROOT / "codegen"
CC = shutil.which("gcc") or shutil.which("cc")
#: Measured (not regenerated) files of codegen/: checked by digest in test_arm.py.
MEASURED = {"FOOTPRINT.md"}


def _committed_files():
    return {
        p.relative_to(CODEGEN).as_posix(): p.read_text()
        for p in CODEGEN.rglob("*")
        if p.is_file() and "build" not in p.relative_to(CODEGEN).parts and p.name not in MEASURED
    }


def test_committed_codegen_equals_regenerated():
    fresh = codegen_files()
    committed = _committed_files()
    assert sorted(committed) == sorted(fresh), "run `wheelbot-cas codegen` and commit codegen/"
    for rel, text in fresh.items():
        assert committed[rel] == text, f"codegen/{rel} differs from what `wheelbot-cas codegen` writes"


def test_cli_codegen_writes_the_same_files(tmp_path):
    assert main(["codegen", "--out", str(tmp_path / "cg")]) == 0
    cg = tmp_path / "cg"
    written = {p.relative_to(cg).as_posix(): p.read_text() for p in cg.rglob("*") if p.is_file()}
    assert written == codegen_files()


def test_cli_codegen_options_change_the_generated_limits(tmp_path):
    assert main(["codegen", "--out", str(tmp_path), "--max-obstacles", "2", "--switch-order", "3"]) == 0
    header = (tmp_path / "wheelbot_avoidance.h").read_text()
    assert "#define WHEELBOT_AVOIDANCE_MAX_OBSTACLES 2" in header
    assert "#define WHEELBOT_AVOIDANCE_SWITCH_ORDER 3" in header


def test_cli_codegen_rejects_a_bad_obstacle_count(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        main(["codegen", "--out", str(tmp_path / "x"), "--max-obstacles", "0"])
    assert err.value.code == 2
    assert "--max-obstacles" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_spec_refuses_non_integer_counts():
    with pytest.raises(ValueError, match="max_obstacles"):
        ControllerSpec(max_obstacles=0)
    with pytest.raises(ValueError, match="n must"):
        ControllerSpec(n=1.5)


def _compile(src: Path, obj: Path, float_build: bool):
    cmd = [CC, *STRICT_FLAGS, "-O2", "-I", str(CODEGEN), "-c", str(src), "-o", str(obj)]
    if float_build:
        cmd.insert(1, "-DWHEELBOT_FLOAT")
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    """Strict C99 objects of the library, the example and the test, per precision."""
    out = tmp_path_factory.mktemp("cobj")
    objs = {}
    for prec in ("double", "float"):
        for src in (*LIBRARY_SOURCES, "example/main.c", "test/test_wheelbot.c"):
            obj = out / f"{prec}_{Path(src).stem}.o"
            _compile(CODEGEN / src, obj, prec == "float")
            objs[prec, Path(src).stem] = obj
    return out, objs


def _link(out, objs, prec, main_stem):
    lib = [str(objs[prec, Path(s).stem]) for s in LIBRARY_SOURCES]
    exe = out / f"{prec}_{main_stem}"
    proc = subprocess.run([CC, str(objs[prec, main_stem]), *lib, "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return exe


@pytest.mark.parametrize("prec", ["double", "float"])
def test_c_reference_test_program_passes(objects, prec):
    out, objs = objects
    exe = _link(out, objs, prec, "test_wheelbot")
    proc = subprocess.run([str(exe), str(CODEGEN / "test")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"positioning ({prec}): 128 rows, 0 failures" in proc.stdout
    assert f"avoidance ({prec}): 128 rows, 0 failures" in proc.stdout


@pytest.mark.parametrize("prec", ["double", "float"])
def test_example_runs_and_reaches_the_targets(objects, prec):
    out, objs = objects
    exe = _link(out, objs, prec, "main")
    proc = subprocess.run([str(exe)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = re.findall(
        r"at \(\s*([-\d.]+),\s*([-\d.]+)\); target \(([-\d.]+), ([-\d.]+)\), distance ([-\d.e+]+) m: (PASS|FAIL) "
        r"\(tolerance ([\d.]+) m\)",
        proc.stdout,
    )
    assert len(rows) == 2, proc.stdout
    for x, y, tx, ty, d, verdict, tol in rows:
        assert verdict == "PASS" and float(d) <= float(tol)
        assert abs(float(x) - float(tx)) <= float(tol) and abs(float(y) - float(ty)) <= float(tol)
    assert [(float(r[2]), float(r[3])) for r in rows] == [(0.0, 0.0), (0.8, 0.0)]  # Fig. 12, Figs. 7-8 targets


def _nm(obj):
    proc = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True)
    rows = [line.split() for line in proc.stdout.splitlines()]
    undefined = {r[-1] for r in rows if r[-2] == "U"}
    defined_global = {r[-1] for r in rows if len(r) == 3 and r[1].isupper() and r[1] != "U"}
    return undefined, defined_global


DOUBLE_LIBM = set(LIBM) | {"sincos"}


def test_float_objects_call_only_single_precision_libm(objects):
    _, objs = objects
    seen = set()
    for src in LIBRARY_SOURCES:
        undefined, _ = _nm(objs["float", Path(src).stem])
        assert not undefined & DOUBLE_LIBM, f"{src}: double libm calls {undefined & DOUBLE_LIBM}"
        seen |= undefined
    assert {"tanhf", "atan2f", "expf", "sqrtf"} <= seen
    assert seen & {"sinf", "cosf", "sincosf"}
    double_undefined = set().union(*(_nm(objs["double", Path(s).stem])[0] for s in LIBRARY_SOURCES))
    assert {"tanh", "atan2", "exp"} <= double_undefined  # the same check sees double calls in the double build


def test_float_objects_contain_no_double_precision_instructions(objects):
    _, objs = objects
    pattern = re.compile(r"\t(cvtss2sd|cvtsd2ss|\w+sd)\s")
    for prec, expect_double in (("float", False), ("double", True)):
        count = 0
        for src in LIBRARY_SOURCES:
            dis = subprocess.run(["objdump", "-d", str(objs[prec, Path(src).stem])], capture_output=True, text=True)
            count += len(pattern.findall(dis.stdout))
        assert (count > 0) == expect_double, f"{prec}: {count} double-precision SSE instructions"


def test_every_library_symbol_is_prefixed(objects):
    _, objs = objects
    for prec in ("double", "float"):
        for src in LIBRARY_SOURCES:
            _, defined = _nm(objs[prec, Path(src).stem])
            assert defined, src
            assert all(s.startswith("wheelbot_") for s in defined), sorted(defined)


def test_library_uses_no_malloc_and_no_stdio(objects):
    _, objs = objects
    forbidden = {"malloc", "calloc", "realloc", "free", "printf", "fprintf", "puts", "fopen", "sprintf"}
    for prec in ("double", "float"):
        for src in LIBRARY_SOURCES:
            undefined, _ = _nm(objs[prec, Path(src).stem])
            assert not undefined & forbidden, (src, undefined & forbidden)


@pytest.mark.slow
def test_cmake_builds_and_ctest_passes(tmp_path):
    build = tmp_path / "build"
    for cmd in (
        ["cmake", "-S", str(CODEGEN), "-B", str(build)],  # no build type: the default must be Release
        ["cmake", "--build", str(build)],
        ["ctest", "--test-dir", str(build), "--output-on-failure"],
    ):
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "100% tests passed" in proc.stdout
    assert "CMAKE_BUILD_TYPE:STRING=Release" in (build / "CMakeCache.txt").read_text()


def test_cmake_keeps_the_users_build_type(tmp_path):
    build = tmp_path / "build"
    proc = subprocess.run(
        ["cmake", "-S", str(CODEGEN), "-B", str(build), "-DCMAKE_BUILD_TYPE=Debug"], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "CMAKE_BUILD_TYPE:STRING=Debug" in (build / "CMakeCache.txt").read_text()


@pytest.mark.slow
def test_plain_make_builds_and_tests(tmp_path):
    work = tmp_path / "codegen"
    shutil.copytree(CODEGEN, work, ignore=shutil.ignore_patterns("build"))
    proc = subprocess.run(["make", "-C", str(work), "test"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "avoidance (float): 128 rows, 0 failures" in proc.stdout


def test_precision_generic_rewrites_calls_and_literals():
    from wheelbot_cas.build.csource import precision_generic

    src = "/* head 1.0 */\nstatic double f(double x, double y) { return sin(x) * 2.5 + atan2(x, 1e-12) + s2.v; }\n"
    out = precision_generic(src)
    assert out.startswith("/* head 1.0 */")  # the header comment is left alone
    assert "WB_MATH(sin)(x)" in out and "WB_MATH(atan2)(x, WB_C(1e-12))" in out and "WB_C(2.5)" in out
    assert "s2.v" in out  # not a literal
    assert "(void)y;" in out


def test_cli_codegen_refuses_more_obstacle_slots_than_the_limit_before_any_work(tmp_path, capsys):
    from wheelbot_cas.codegen.controllers import MAX_OBSTACLE_SLOTS

    assert main(["codegen", "--out", str(tmp_path / "x"), "--max-obstacles", str(10**12)]) == 2
    err = capsys.readouterr().err
    assert "--max-obstacles" in err and f"at most {MAX_OBSTACLE_SLOTS}" in err
    assert not (tmp_path / "x").exists()
    ControllerSpec(max_obstacles=MAX_OBSTACLE_SLOTS)  # the limit itself is allowed
