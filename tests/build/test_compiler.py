"""Compilation cache, missing compiler, Python-side parameter checks."""

import numpy as np
import pytest

from wheelbot_cas.build import compiler as cbuild
from wheelbot_cas.codegen.params import AvoidanceParams, PositioningParams, from_scenario
from wheelbot_cas.config.scenario import ScenarioError, load_scenario

SRC = {"x.c": "double wbx_answer(void);\ndouble wbx_answer(void) { return 42.0; }\n"}


def test_cache_reuses_and_recompiles_when_the_source_changes(tmp_path, monkeypatch):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    a = cbuild.build_shared("x", SRC)
    assert a.fresh and a.path.is_file()
    again = cbuild.build_shared("x", SRC)
    assert not again.fresh and again.path == a.path
    changed = cbuild.build_shared("x", {"x.c": SRC["x.c"].replace("42.0", "43.0")})
    assert changed.fresh and changed.key != a.key
    flagged = cbuild.build_shared("x", SRC, ("-DWHATEVER",))
    assert flagged.fresh and flagged.key not in (a.key, changed.key)
    import ctypes

    lib = ctypes.CDLL(str(changed.path))
    lib.wbx_answer.restype = ctypes.c_double
    assert lib.wbx_answer() == 43.0


def test_a_build_that_is_not_cached_is_announced_once(tmp_path, monkeypatch, caplog):
    """The first build says 'compiling …' (INFO, shown by the CLI); a cache hit says nothing."""
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    with caplog.at_level("INFO", logger="wheelbot_cas"):
        cbuild.build_shared("x", SRC)
        cbuild.build_shared("x", SRC)
    said = [r.getMessage() for r in caplog.records if r.name == cbuild.log.name]
    assert len(said) == 1 and said[0].startswith("compiling the C library x (once; cached in ")


def test_the_cli_shows_a_build_on_stderr(tmp_path, monkeypatch, capsys):
    from wheelbot_cas.cli import main
    from wheelbot_cas.sim import batch

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path / "cache"))
    batch.batch_library.cache_clear()  # a library loaded by an earlier test would not be built again
    out = tmp_path / "out"
    assert main(["simulate", "fig07-positioning", "--backend", "c", "--out", str(out)]) == 0
    assert "compiling the C library" in capsys.readouterr().err
    assert main(["simulate", "fig07-positioning", "--backend", "c", "--out", str(out)]) == 0
    assert "compiling" not in capsys.readouterr().err


@pytest.mark.parametrize("damage", ["truncated", "emptied"])
def test_a_damaged_cached_library_is_rebuilt_not_loaded(damage, tmp_path, monkeypatch):
    import ctypes

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    src = {"y.c": SRC["x.c"].replace("42.0", "7.0").replace("wbx_", f"wby_{damage}_")}
    built = cbuild.build_shared("y", src)
    size = built.path.stat().st_size
    with open(built.path, "r+b") as fh:
        fh.truncate(size // 2 if damage == "truncated" else 0)
    again = cbuild.build_shared("y", src)
    assert again.fresh and again.path == built.path and again.path.stat().st_size == size
    f = getattr(ctypes.CDLL(str(again.path)), f"wby_{damage}_answer")
    f.restype = ctypes.c_double
    assert f() == 7.0
    assert not cbuild.build_shared("y", src).fresh


def test_cc_with_arguments_is_split_like_a_shell(tmp_path, monkeypatch):
    """CC="gcc -DX=5" (or "ccache gcc") is a command, not a program name; its arguments reach the build."""
    import ctypes

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    src = {"z.c": "double wbz_from_cc(void);\ndouble wbz_from_cc(void) { return WBZ_VALUE; }\n"}
    (gcc,) = cbuild.compiler()  # the default compiler's full path
    values = {}
    for v in ("5.0", "6.0"):
        monkeypatch.setenv("CC", f"  {gcc} '-DWBZ_VALUE={v}' ")
        assert cbuild.compiler() == (gcc, f"-DWBZ_VALUE={v}")
        build = cbuild.build_shared("z", src)
        f = ctypes.CDLL(str(build.path)).wbz_from_cc
        f.restype = ctypes.c_double
        values[v] = (build.key, f())
    assert values["5.0"][1] == 5.0 and values["6.0"][1] == 6.0
    assert values["5.0"][0] != values["6.0"][0]  # the arguments are part of the cache key
    monkeypatch.setenv("CC", "gcc '-DWBZ")
    with pytest.raises(cbuild.CompilerNotFoundError, match="cannot be split"):
        cbuild.compiler()


def test_compile_error_carries_the_compiler_message(tmp_path, monkeypatch):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    with pytest.raises(cbuild.CompileError, match="error"):
        cbuild.build_shared("bad", {"bad.c": "int f(void) { return }\n"})


def test_a_silent_failing_compiler_still_gives_a_message(tmp_path, monkeypatch):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "false")  # exits 1 without a word
    with pytest.raises(cbuild.CompileError, match=r"failed with exit status 1:\n\(no output\)$"):
        cbuild.build_shared("x", SRC)


def test_missing_compiler_is_a_clear_error_and_vm_still_works(tmp_path, monkeypatch):
    from wheelbot_cas.simulation import simulate

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "no-such-compiler-wheelbot")
    with pytest.raises(cbuild.CompilerNotFoundError, match="backend='vm'"):
        cbuild.build_shared("x", SRC)
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(cbuild.CompilerNotFoundError, match="no C compiler found"):
        cbuild.compiler()
    scenario = load_scenario("fig07-positioning")
    res = simulate(scenario, backend="vm")
    assert res.metrics["reached"]


def test_python_side_refuses_violated_gain_constraints():
    with pytest.raises(ScenarioError, match=r"\(11\)"):
        PositioningParams((0, 0), K1=4, Kp=0.1, Ki=0, u_max=0.05, omega_max=1)  # u_max K1 = 0.2 > Kp
    with pytest.raises(ScenarioError, match=r"\(11\)"):
        PositioningParams((0, 0), K1=4, Kp=0.75, Ki=0.1, u_max=0.05, omega_max=1)  # Kp + sqrt(Ki) pi > 1
    with pytest.raises(ScenarioError, match=r"\(25\)"):
        AvoidanceParams((0, 0), K1=10, Ks=1, u_max=0.2, omega_max=1, chi_a=2, chi_b=1)
    with pytest.raises(ScenarioError, match="field.chi_a"):
        AvoidanceParams((0, 0), K1=0.1, Ks=1, u_max=0.2, omega_max=1, chi_a=1, chi_b=1)
    with pytest.raises(ScenarioError, match=r"obstacles\[0\].delta"):
        AvoidanceParams((0, 0), 0.1, 1, 0.2, 1, 2, 1, obstacles=((3, 3, 100, 0),))
    with pytest.raises(ScenarioError, match="gains.Ks"):
        AvoidanceParams((0, 0), 0.1, -1, 0.2, 1, 2, 1)


def test_python_side_refuses_more_obstacles_than_generated():
    p = AvoidanceParams((0, 0), 0.1, 1, 0.2, 1, 2, 1, obstacles=tuple((i, i, 100, 1) for i in range(5)))
    with pytest.raises(ScenarioError, match="at most 4"):
        p.record("double", max_obstacles=4)


def test_struct_from_a_scenario_matches_its_values():
    s = load_scenario("fig12-two-obstacles")
    rec = from_scenario(s).record("float")
    assert rec["n_obstacles"] == 2
    assert rec["obstacles"]["x"][1] == np.float32(8.0)
    assert rec["K1"] == np.float32(0.1) and rec.dtype["K1"] == np.float32
    with pytest.raises(ScenarioError, match="law"):
        from_scenario(load_scenario("fig13-apf"))


def test_two_builds_of_one_name_say_what_differs(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    with caplog.at_level("INFO", logger="wheelbot_cas"):
        cbuild.build_shared("x", SRC, variant="n = 1")
        cbuild.build_shared("x", SRC, ("-DOTHER",), variant="n = 2")
    said = [r.getMessage() for r in caplog.records if r.name == cbuild.log.name]
    assert [m.split(";")[0] for m in said] == ["compiling the C library x (n = 1", "compiling the C library x (n = 2"]


@pytest.mark.parametrize("which", ["library", "digest"])
def test_a_folder_in_the_cache_where_a_file_belongs_is_a_build_error(which, tmp_path, monkeypatch):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    built = cbuild.build_shared("x", SRC)
    target = built.path if which == "library" else built.path.with_name(built.path.name + ".sha256")
    target.unlink()
    target.mkdir()
    with pytest.raises(cbuild.CompileError, match="holds a folder"):
        cbuild.build_shared("x", SRC)


def test_a_damaged_library_in_a_read_only_cache_is_a_build_error(tmp_path, monkeypatch):
    import os

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    built = cbuild.build_shared("x", SRC)
    if os.geteuid() == 0:  # root writes into read-only folders: emulate the failure of the write
        monkeypatch.setattr(cbuild.tempfile, "TemporaryDirectory", _refuse)
    built.path.write_bytes(b"damaged")
    built.path.parent.chmod(0o555)
    try:
        with pytest.raises(cbuild.CompileError, match="cannot write the build cache"):
            cbuild.build_shared("x", SRC)
    finally:
        built.path.parent.chmod(0o755)


def _refuse(*args, **kwargs):
    raise PermissionError(13, "Permission denied")


def test_garbage_with_a_matching_digest_is_a_build_error_not_a_dlopen_traceback(tmp_path, monkeypatch):
    import hashlib

    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    src = {"z.c": SRC["x.c"].replace("wbx_", "wbz_")}
    built = cbuild.build_shared("z", src)
    built.path.write_bytes(b"not an ELF file")
    built.path.with_name(built.path.name + ".sha256").write_text(hashlib.sha256(b"not an ELF file").hexdigest())
    again = cbuild.build_shared("z", src)
    assert not again.fresh  # the digest matches: the cache cannot tell
    with pytest.raises(cbuild.CompileError, match="cannot load"):
        cbuild.load(again)
