"""The comparison's RTI rows do not change with the machine: the suite names ``qp_interface = "direct"``, refuses a
machine where that call does not build before any run, and records the interface each controller ran.

Without a C compiler ``qp_interface = "auto"`` (the default) runs the conic after a warning, whose round-off moved 10
of the 16 RTI rows of compare.json (session 10) while compare.json recorded only the setting "auto".
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from wheelbot_cas.config.scenario import ScenarioError, parse_scenario
from wheelbot_cas.mpc import closed_loop, solvers
from wheelbot_cas.reporting import compare, compare_random, compare_tuned

REPORTS = Path(__file__).resolve().parents[2] / "reports"
RTI_CONTROLLERS = [k for k in compare.CONTROLLERS if k.law == "mpc" and k.mpc["solver"] == "rti"]


def _no_compiler(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path / "empty-cache"))  # nothing built to find
    solvers.build_nlp.cache_clear()


def test_every_rti_controller_of_the_suites_names_the_direct_call():
    assert len(RTI_CONTROLLERS) == 2  # one per terminal
    for k in RTI_CONTROLLERS:
        sc = parse_scenario(compare.scenario_data(compare.CASES[0], k))
        assert sc.mpc.qp_interface == "direct", k.name
    # the random suite and the tuned section take their MPC from the same table
    assert set(compare_random.MPC_VARIANTS) <= {k.name for k in RTI_CONTROLLERS}
    assert compare_tuned.MPC in {k.name for k in RTI_CONTROLLERS}
    # the NLP solvers have no QP interface to pin
    assert all("qp_interface" not in k.mpc for k in compare.CONTROLLERS if k.law == "mpc" and k not in RTI_CONTROLLERS)


def test_without_a_compiler_the_suites_are_refused_before_any_run_naming_the_key(monkeypatch, tmp_path):
    _no_compiler(monkeypatch, tmp_path)

    def no_run(*args, **kwargs):
        raise AssertionError("a run started")

    monkeypatch.setattr(compare, "run_suite", no_run)
    monkeypatch.setattr(compare_random, "_run_mpc", no_run)
    out = tmp_path / "out"
    try:
        with pytest.raises(ScenarioError, match=r'mpc-rti-quadratic, mpc-rti-blf with qp_interface = "direct"') as e:
            compare.write_compare(out)
        assert e.value.key == "mpc.qp_interface" and "no C compiler" in str(e.value) and "install gcc" in str(e.value)
        with pytest.raises(ScenarioError, match=r'mpc-rti-blf with qp_interface = "direct".*no C compiler') as e:
            compare_random.write_random(out, cases=3, bars=False)
        assert e.value.key == "mpc.qp_interface"
        assert not out.exists()  # nothing written
        # a suite without an RTI controller needs no compiler for this
        compare.require_direct_hpipm([k for k in compare.CONTROLLERS if k not in RTI_CONTROLLERS])
    finally:
        solvers.build_nlp.cache_clear()


def _short(ctrl: compare.Controller, **mpc):
    k = compare.Controller(ctrl.name, ctrl.law, ctrl.description, {**ctrl.mpc, **mpc})
    return closed_loop.simulate_mpc(parse_scenario(compare.scenario_data(compare.CASES[1], k, 3.0)))


def test_runs_record_the_interface_that_ran_and_the_compare_controller_entry_holds_it(monkeypatch, tmp_path):
    """ "auto" resolves to "direct" here and to "casadi" without a compiler: the run's metrics say which; the
    NLP solvers have none. compare.json's controller entry is that value, and runs that disagree are refused."""
    ipopt = next(k for k in compare.CONTROLLERS if k.name == "mpc-ipopt-blf")
    rti = next(k for k in RTI_CONTROLLERS if k.name == "mpc-rti-blf")
    solvers.build_nlp.cache_clear()
    try:
        runs = {"ipopt": _short(ipopt), "direct": _short(rti), "auto": _short(rti, qp_interface="auto")}
        _no_compiler(monkeypatch, tmp_path)
        with pytest.warns(RuntimeWarning, match=r"ca\.conic instead"):
            runs["auto, no compiler"] = _short(rti, qp_interface="auto")
    finally:
        solvers.build_nlp.cache_clear()
    used = {name: r.metrics["qp_interface"] for name, r in runs.items()}
    assert used == {"ipopt": None, "direct": "direct", "auto": "direct", "auto, no compiler": "casadi"}
    assert list(runs["direct"].metrics)[-len(closed_loop.MPC_METRIC_KEYS) :] == list(closed_loop.MPC_METRIC_KEYS)
    assert compare.ran_qp_interface(ipopt, [runs["ipopt"]]) is None
    assert compare.ran_qp_interface(rti, [runs["direct"], runs["auto"]]) == "direct"
    with pytest.raises(ValueError, match="different QP interfaces"):
        compare.ran_qp_interface(rti, [runs["direct"], runs["auto, no compiler"]])
    law = compare.CONTROLLERS[0]
    assert compare.ran_qp_interface(law, []) is None


def _with_interfaces(obj: dict) -> dict:
    """``obj`` (a compare.json) with each controller entry's ``qp_interface`` as :func:`compare.compare_json` writes
    it for a run on a machine with a C compiler (the committed file may predate the key)."""
    obj = copy.deepcopy(obj)
    for k in obj["controllers"]:
        v = k.pop("qp_interface", None)
        k["qp_interface"] = "direct" if (k["mpc"] or {}).get("solver") == "rti" else v
    return obj


@pytest.mark.parametrize(
    ("name", "value"),
    [("mpc-rti-blf", None), ("mpc-rti-blf", "auto"), ("mpc-ipopt-blf", "direct"), ("avoidance", "casadi")],
)
def test_schema_refuses_a_controller_entry_without_the_interface_that_ran(name, value):
    obj = _with_interfaces(json.loads((REPORTS / "compare.json").read_text()))
    compare.validate_compare(obj)
    bad = copy.deepcopy(obj)
    next(k for k in bad["controllers"] if k["name"] == name)["qp_interface"] = value
    with pytest.raises(ValueError, match=r"qp_interface"):
        compare.validate_compare(bad)
    bad = copy.deepcopy(obj)
    next(k for k in bad["controllers"] if k["name"] == name).pop("qp_interface")
    with pytest.raises(ValueError, match=r"keys must be"):
        compare.validate_compare(bad)
