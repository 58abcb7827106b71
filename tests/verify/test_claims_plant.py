"""Extra claims on a saturating plant (verify.claims.plant): families, searches, counterexample files."""

import dataclasses
import json
from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.reporting.counterexamples import write_counterexamples
from wheelbot_cas.verify import claims, search
from wheelbot_cas.verify.claims import plant


@pytest.fixture(scope="module")
def sat2():
    return search.search_family(plant.SAT2, search.MIN_BUDGET, 0, label="sat2", threads=2)


def test_claims_are_registered_as_extra_in_their_section():
    ids = [c.id for c in claims.registry()]
    for cid in ("thm1_saturated", "thm2_collision_free_saturated", "thm2_convergence_saturated"):
        assert cid in ids and claims.by_id(cid).extra and cid not in claims.REQUIRED_IDS
    assert ids[-3:] == ["thm1_saturated", "thm2_collision_free_saturated", "thm2_convergence_saturated"]


def test_pinned_family_has_the_compiled_limits():
    U = np.random.default_rng(3).random((50, plant.SAT2.dim))
    run = search.theorem2_runs(U, plant.SAT2)
    assert plant.SAT2.limits == (plant.U_MAX, 1.0) and abs(plant.U_MAX - 1.0) < 1e-15
    assert np.all(run.values["u_max"] == plant.U_MAX) and np.all(run.values["omega_max"] == 1.0)
    assert np.all(run.values["K1"] * run.values["u_max"] <= run.values["omega_max"])  # (25)
    free = search.theorem2_runs(U)
    assert not np.all(free.values["u_max"] == plant.U_MAX)  # the pin changes the map, the theorem's family not
    assert np.array_equal(U, np.random.default_rng(3).random((50, plant.SAT2.dim)))  # U not modified


def test_saturating_search_confirms_on_the_saturating_plant(sat2):
    assert sat2.evidence["family"] == plant.SAT2.name
    assert sat2.evidence["size"]["total_runs"] >= search.MIN_BUDGET
    for ex in sat2.evidence.get("counterexamples", []):
        assert ex["confirmation"]["confirmed"]
    if sat2.verdict == "refuted":
        s = search.counterexample_scenarios(sat2)[0][0]
        assert s.plant == PlantSettings(saturate=True) and s.robot.omega_max == 1.0 and s.robot.u_max == 1.0


def test_counterexample_file_carries_the_plant_and_reproduces(sat2, tmp_path):
    if sat2.verdict != "refuted":
        pytest.fail(f"the saturating family at seed 0 was expected to collide (Theorem 2 does): {sat2.verdict}")
    paths = write_counterexamples(tmp_path / "cx", results={"sat": sat2}, figures=False)
    toml = next(p for p in paths if p.suffix == ".toml" and "collision" in p.name)
    assert "[plant]\nsaturate = true\n" in toml.read_text()
    assert load_scenario(toml).plant.saturate
    assert main(["simulate", str(toml), "--out", str(tmp_path / "run")]) == 0
    m = json.loads((tmp_path / "run" / f"{toml.stem}.json").read_text())
    chi_b = sat2.evidence["counterexample"]["params"]["chi_b"]
    assert m["min_clearance"] < chi_b
    assert m["max_abs_omega_applied"] <= 1.0  # the plant clipped what reached the unicycle


def test_scenario_toml_writes_plant_only_off_default(tmp_path):
    s = load_scenario("fig12-two-obstacles")
    assert "[plant]" not in search.scenario_toml(s, "x")
    sp = dataclasses.replace(s, plant=PlantSettings(saturate=True, tau=0.1))
    text = search.scenario_toml(sp, "x")
    assert "[plant]\nsaturate = true\ntau = 0.1\n" in text
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert load_scenario(f).plant == sp.plant


def test_another_family_under_a_registered_name_is_refused():
    other = dataclasses.replace(plant.SAT2, t_cap=10.0)
    with pytest.raises(ValueError, match="another family"):
        search.search_family(other, search.MIN_BUDGET, 0, label="x")


def _fake_run(name, max_u, u_max=0.5, max_omega=0.5, omega_max=1.0):
    metrics = {"max_abs_u": max_u, "max_abs_omega": max_omega}
    robot = SimpleNamespace(u_max=u_max, omega_max=omega_max)
    traj = SimpleNamespace(u=np.array([0.0, max_u, -0.1]))
    return SimpleNamespace(scenario=SimpleNamespace(name=name, robot=robot), metrics=metrics, trajectory=traj)


def test_u_saturation_check_refutes_a_run_that_saturates():
    ok = plant._u_never_saturated([_fake_run("a", 0.5)])
    bad = plant._u_never_saturated([_fake_run("a", 0.5), _fake_run("b", 0.6)])
    assert ok.verdict == "holds-numerically"
    assert bad.verdict == "refuted" and bad.evidence["worst_run"] == "b"


class _Ctx:
    def __init__(self, runs):
        self.runs, self.asked = runs, []

    def sim(self, s):
        self.asked.append(s.name)
        return self.runs[s.name]


def test_only_runs_beyond_the_limits_are_simulated_anew():
    s = load_scenario("fig12-two-obstacles")
    inside, beyond = dataclasses.replace(s, name="in"), dataclasses.replace(s, name="out")
    sat = _fake_run("out-saturating", 0.5, max_omega=1.5)
    runs = {"in": _fake_run("in", 0.5), "out": _fake_run("out", 0.5, max_omega=1.5), "out-saturating": sat}
    ctx = _Ctx(runs)
    got, anew = plant.on_saturating_plant(ctx, [inside, beyond])
    assert got == [runs["in"], sat] and anew == ["out-saturating"]
    assert ctx.asked == ["in", "out", "out-saturating"]


def test_saturating_scenario_is_renamed_and_clips():
    s = plant.saturating(load_scenario("fig06-start1"))
    assert s.name == "fig06-start1-saturating" and s.plant.saturate


def test_integrate_from_starts_at_the_given_state_on_both_plants():
    s = dataclasses.replace(load_scenario("fig06-start1"), sim=dataclasses.replace(load_scenario("fig06-start1").sim,
                            t_final=2.0))  # fmt: skip
    for sc in (s, plant.saturating(s)):
        X = search.integrate_from(sc, (1.0, 2.0, 0.3, 0.7))
        assert X.shape[0] == 4 and np.array_equal(X[:, 0], [1.0, 2.0, 0.3, 0.7])
    ideal = search.integrate_from(s, (1.0, 2.0, 0.3, 0.0))
    assert not np.array_equal(ideal[:, -1], search.integrate_from(s, (1.0, 2.0, 0.3, 0.7))[:, -1])


def test_saturated_claims_share_one_search_and_compare_with_the_ideal_plant():
    from wheelbot_cas.verify.claims.record import Context

    ctx = Context(search_budget=plant.BUDGET_FRACTION * search.MIN_BUDGET)
    col = claims.by_id("thm2_collision_free_saturated").run(ctx)
    conv = claims.by_id("thm2_convergence_saturated").run(ctx)
    assert list(ctx.searches) == ["theorem2_saturated"]  # one search, cached for both claims
    assert col.evidence["counts_against_this_claim"] == list(search.COLLISION_KINDS)
    assert conv.evidence["counts_against_this_claim"] == list(search.STALL_KINDS)
    ideal = col.evidence["ideal_plant"]
    assert sum(ideal["outcomes"].values()) == col.evidence["size"]["sampled_runs"]
    assert "on the ideal plant" in col.evidence["in_words"]
    names = {c["name"] for c in ideal["counterexamples_on_the_ideal_plant"]}
    assert names == {e["scenario"]["name"] for e in ctx.searches["theorem2_saturated"].evidence["counterexamples"]}
