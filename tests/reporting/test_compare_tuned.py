"""compare.md's section "tuned, on a saturating plant" (wheelbot_cas.reporting.compare_tuned): the committed
numbers are consistent, the verdicts follow them, the tuner is the random suite's on the saturating plant."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

from wheelbot_cas.config.scenario import ScenarioError
from wheelbot_cas.reporting import compare, compare_random, compare_tuned
from wheelbot_cas.simulation import simulate

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def committed():
    return json.loads((REPORTS / "compare.json").read_text())


def test_committed_section_is_consistent(committed):
    """Every case x controller once, the tuned gains grid points within (25), the paper rows at Table 1's gains."""
    compare.validate_compare(committed)  # includes validate_tuned
    t = committed["tuned"]
    assert t["plant"] == compare_tuned.SATURATING and t["noisy_plant"] == compare_tuned.NOISY
    assert t["seeds"] == list(compare_tuned.SEEDS) and t["mpc"] == compare_tuned.MPC
    paper = {k: compare.table1()["gains"][k] for k in ("K1", "Ks")}
    for k in t["controllers"]:
        if k["name"].endswith("-paper"):
            assert k["gains"] == paper
        elif k["name"].endswith("-tuned"):
            v = t["tuning"][k["law"]]
            assert k["gains"] == {"K1": v["K1"], "Ks": v["Ks"]}
            assert v["K1"] in compare_tuned.GRID["K1"] and v["Ks"] in compare_tuned.GRID["Ks"]
            assert k["gains"] in compare_random.grid_points(k["law"], compare_tuned.GRID)  # within its constraint
            assert v["of"] == len(committed["cases"])
            rows = [r for r in t["results"] if r["controller"] == k["name"]]
            assert v["reached"] == sum(r["reached"] for r in rows)  # tuned and evaluated on the same runs
    text = (REPORTS / "compare.md").read_text()
    assert text == compare.compare_markdown(committed)
    assert "## Tuned, on a saturating plant" in text and "### With noise and delay" in text


def test_a_tuned_row_is_the_vm_simulation(committed):
    """A row of the batch engine equals simulate() (vm) of the same scenario: tuned gains, saturating plant."""
    t = committed["tuned"]
    case = compare.CASES[1]  # fig11
    k = next(k for k in t["controllers"] if k["name"] == "avoidance-tuned")
    sc = compare_random._scenario(case, "avoidance", k["gains"], plant=t["plant"])
    m = simulate(sc).metrics
    row = next(r for r in t["results"] if r["case"] == case.name and r["controller"] == k["name"])
    assert row == compare_random.tuned_row(case.name, k["name"], m, compare.table1()["robot"])


def test_verdicts_follow_the_numbers(committed):
    text = "\n".join(compare_tuned.verdicts(committed))
    statements = ("so the plant's clipping does nothing", "so the plant clips it", "Why: a larger K1")
    assert all(s in text for s in statements)
    bad = copy.deepcopy(committed)
    t = bad["tuned"]
    for r in t["results"]:
        r["omega_commanded"] = min(r["omega_commanded"], 1.0)
        if r["controller"] == t["mpc"]:
            r["path_length"] += 1.0
    for k in t["controllers"]:
        if k["gains"]:
            k["gains"] = {"K1": 0.1, "Ks": 1.0}
    text = "\n".join(compare_tuned.verdicts(bad))
    assert not any(s in text for s in statements)
    assert "equal the ideal plant's in 0/8 cases" in text


def test_noise_verdict_names_what_noise_changed(committed):
    t = committed["tuned"]
    newly = [
        (s["case"], s["controller"])
        for s in t["spread"]
        for r in t["results"]
        if (r["case"], r["controller"]) == (s["case"], s["controller"]) and s["reached"] and not r["reached"]
    ]
    text = "\n".join(compare_tuned.verdicts(committed))
    assert ("noise and delay perturb it off such points" in text) == bool(newly)
    bad = copy.deepcopy(committed)
    by = {(r["case"], r["controller"]): r for r in bad["tuned"]["results"]}
    for s in bad["tuned"]["spread"]:
        if not by[s["case"], s["controller"]]["reached"]:
            s["reached"], s["t_reach"] = 0, None
    assert "noise and delay perturb it off such points" not in "\n".join(compare_tuned.verdicts(bad))


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda t: t.pop("spread"), "keys"),
        (lambda t: t["results"].pop(), "one entry per case x controller"),
        (lambda t: t["spread"].pop(), "one entry per case x controller"),
        (lambda t: t["results"][0].update(reached=not t["results"][0]["reached"]), "t_reach exactly when reached"),
        (lambda t: t["spread"][0].update(reached=t["spread"][0]["seeds"] + 1), "reached must be 0"),
    ],
)
def test_validation_rejects_a_broken_section(committed, mutate, match):
    bad = copy.deepcopy(committed)
    mutate(bad["tuned"])
    with pytest.raises(ValueError, match=match):
        compare.validate_compare(bad)


def test_tuning_is_the_random_suites_tuner_on_the_saturating_plant(monkeypatch):
    """compare_random.run_tuned calls compare_random.tune (no second tuner) with the section's grid and plant."""
    seen = {}

    class Stop(Exception):
        pass

    def tune(cases, progress=True, **kw):
        seen.update(kw, cases=cases)
        raise Stop

    monkeypatch.setattr(compare_random, "tune", tune)
    with pytest.raises(Stop):
        compare_random.run_tuned(compare.CASES, compare.CONTROLLERS)
    assert seen["plant"] == compare_tuned.SATURATING and seen["grid"] == compare_tuned.GRID
    assert seen["laws"] == ["avoidance", "apf", "gaussian"] and seen["cases"] == compare.CASES


def test_the_grid_reaches_the_bound_of_eq25_and_no_further():
    """K1 = ω_max/u_max satisfies (25) (K1·u_max ≤ ω_max); a K1 above it is refused by the scenario."""
    rob = compare.table1()["robot"]
    bound = rob["omega_max"] / rob["u_max"]
    assert max(compare_tuned.GRID["K1"]) == bound
    case = compare.CASES[0]
    compare_random._scenario(case, "avoidance", {"K1": bound, "Ks": 1.0})
    with pytest.raises(ScenarioError, match="25"):
        compare_random._scenario(case, "avoidance", {"K1": bound * 1.01, "Ks": 1.0})


def _mpc(**plant):
    import tomllib

    from wheelbot_cas.config.scenario import parse_scenario, resolve_scenario

    with open(resolve_scenario("fig10-avoidance"), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    data["sim"]["t_final"] = 3.0
    data["mpc"] = {"N": 10, "codegen": "vm"}
    data["plant"] = plant
    return parse_scenario(data)


def test_mpc_spread_runs_are_the_single_runs_of_each_seed():
    import dataclasses

    s = _mpc(saturate=True, delay_steps=2, sigma_x=0.05, sigma_y=0.05, sigma_psi=0.05)
    spread = compare_random.mpc_seed_spread(s, [7, 8])
    assert set(spread.metrics) == {"reached", "failed_updates", *compare_random.MPC_SPREAD_KEYS}
    for i, seed in enumerate((7, 8)):
        m = simulate(dataclasses.replace(s, plant=dataclasses.replace(s.plant, seed=seed))).metrics
        for k in ("final_distance", "max_abs_omega", "max_abs_omega_applied", "min_clearance"):
            assert spread.metrics[k][i] == m[k], k
        assert spread.metrics["failed_updates"][i] == m["failed_updates"]
    assert spread.metrics["final_distance"][0] != spread.metrics["final_distance"][1]  # the seeds differ
    summary = spread.summary()
    assert summary["seeds"] == 2 and summary["reached_fraction"] == 0.0  # 3 s: far from the target
    assert summary["t_reach"] == {"min": None, "median": None, "max": None}
    with pytest.raises(ValueError, match="needs a \\[plant\\] with noise"):
        compare_random.mpc_seed_spread(_mpc(saturate=True), [1])
    with pytest.raises(ValueError, match="at least one seed"):
        compare_random.mpc_seed_spread(s, [])
