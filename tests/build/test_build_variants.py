"""Build messages: two builds of one library name say what differs (SIMD width and precision, obstacle
slots for the batch integrator; decision variables and parameters for the MPC's generated C)."""

from __future__ import annotations

import casadi as ca
import pytest

from wheelbot_cas.build import compiler as cbuild
from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.mpc import generated
from wheelbot_cas.mpc.ocp import build_ocp
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.tape.vector_c import TARGETS


def test_batch_builds_of_one_law_name_their_simd_width_and_obstacle_slots(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path))
    p = build_problem(load_scenario("fig12-two-obstacles"))
    batch.batch_library.cache_clear()  # the in-process cache would hide the builds
    with caplog.at_level("INFO", logger="wheelbot_cas"):
        batch.batch_library(p.law, simd=False, spec=p.spec, n=1)
        batch.batch_library(p.law, simd=TARGETS["avx2", "single"], spec=p.spec, n=1)
    batch.batch_library.cache_clear()
    said = [r.getMessage() for r in caplog.records if r.name == cbuild.log.name]
    assert len(said) == 2, said
    name = f"wb_batch_{p.law.name()}"
    assert said[0].startswith(f"compiling the C library {name} (scalar double, 2 obstacle slots; ")
    assert said[1].startswith(f"compiling the C library {name} (avx2 single, 8 lanes, lean step, 2 obstacle slots; ")


@pytest.mark.parametrize("n_a, m_a, n_b, m_b", [(10, 1, 20, 1), (10, 1, 10, 3)])
def test_mpc_builds_of_one_name_differ_in_their_variant(n_a, m_a, n_b, m_b, monkeypatch):
    """The MPC's N and obstacle count change the variant text of the build (no compile here)."""
    said = []

    def fake_build(name, sources, flags=(), **kw):
        said.append((name, kw["variant"]))
        raise cbuild.CompilerNotFoundError("no compiler in this test")

    monkeypatch.setattr(cbuild, "build_shared", fake_build)
    for n, m in ((n_a, m_a), (n_b, m_b)):
        ocp = build_ocp(MPCSettings(N=n), 1, m)
        nlp = ca.nlpsol("s", "ipopt", ocp.nlp, {"print_time": False, "ipopt.print_level": 0})
        with pytest.warns(RuntimeWarning, match="no compiler"):
            assert generated.compile_generated([nlp.oracle()], "wb_mpc_x", (), "x runs") is None
    (name_a, var_a), (name_b, var_b) = said
    assert name_a == name_b and var_a != var_b
    assert "decision variables (N)" in var_a and "parameters (obstacles)" in var_a
