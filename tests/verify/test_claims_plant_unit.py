"""The saturating-plant claims (verify/claims/plant.py) built and checked on the smallest budget.

Issue 17 item 5: these claims were reached only by the byte-compared audit. Here they run at the search's
minimum budget (``search_budget = 2000``: a tenth, 200 runs, as the audit's :data:`plant.BUDGET_FRACTION` says)
and the tests assert what the paper and the claims' docstrings say must hold, not the current numbers:

* law (9) commands u = u_max tanh(·), so |u| ≤ u_max at every sample (Theorem 1's anti-saturation): no run
  commands |u| > u_max, and the |u| check holds;
* the counts are consistent: outcomes add up to the sampled runs, the runs beyond ω_max are exactly those
  re-simulated, a run within the limits keeps its ideal-plant outcome;
* the ideal-plant comparison runs *the same* sampled runs (the first draw of ``default_rng(seed)``) unclipped;
* each Theorem 2 claim keeps only the counterexamples of its own kinds (collision vs stall).
"""

import dataclasses

import numpy as np
import pytest

from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.verify import checkers, claims, search
from wheelbot_cas.verify.claims import plant

BUDGET = 2000  # the claims' searches use BUDGET // BUDGET_FRACTION = 200 = search.MIN_BUDGET runs


@pytest.fixture(scope="module")
def ctx():
    return claims.Context(search_budget=BUDGET)


@pytest.fixture(scope="module")
def sat(ctx):
    return plant._search_saturated(ctx)


@pytest.fixture(scope="module")
def family(ctx):
    return plant._family_on_the_saturating_plant(ctx)


# ---------------------------------------------------------------------------------------------------------------
# Theorem 2 on the saturating plant


def test_the_saturated_search_runs_once_per_context_under_its_own_key(ctx, sat):
    assert ctx.searches["theorem2_saturated"] is sat
    assert plant._search_saturated(ctx) is sat  # cached: not searched again
    assert sat.evidence["family"] == plant.SAT2.name
    assert sat.evidence["size"]["seed"] == ctx.search_seed
    assert sat.evidence["size"]["total_runs"] >= max(search.MIN_BUDGET, BUDGET // plant.BUDGET_FRACTION)


def test_the_ideal_plant_runs_the_same_sample_unclipped(sat):
    ideal = sat.evidence["ideal_plant"]
    n = sat.evidence["size"]["sampled_runs"]
    assert ideal["family"] == plant.SAT2_IDEAL.name and ideal["sampled_runs"] == n
    assert list(ideal["outcomes"]) == [batch.STATUS[k] for k in sorted(batch.STATUS)]
    assert sum(ideal["outcomes"].values()) == n
    # the same runs: the search's first draw of default_rng(seed), with the limits pinned alike, ideal plant
    U = np.random.default_rng(sat.evidence["size"]["seed"]).random((n, plant.SAT2.dim))
    o = search.simulate_runs(search.theorem2_runs(U, plant.SAT2_IDEAL))
    assert ideal["outcomes"] == {batch.STATUS[k]: int(np.sum(o.status == k)) for k in sorted(batch.STATUS)}
    # ... and the saturating sample is those runs clipped (so the comparison is run by run)
    o_sat = search.simulate_runs(search.theorem2_runs(U, plant.SAT2))
    assert sat.evidence["outcomes"] == {batch.STATUS[k]: int(np.sum(o_sat.status == k)) for k in sorted(batch.STATUS)}


def test_the_ideal_plant_counterexamples_are_rerun_and_said_in_words(sat):
    ideal = sat.evidence["ideal_plant"]
    assert "in_words" not in ideal  # moved to the evidence the sheet renders
    words = sat.evidence["in_words"]
    n = sat.evidence["size"]["sampled_runs"]
    sat_out, id_out = sat.evidence["outcomes"], ideal["outcomes"]
    head = f"The same {n} sampled runs on the ideal plant (limits pinned alike, unclipped): " + ", ".join(
        f"{k} {id_out[k]} (saturating: {sat_out[k]})" for k in id_out
    )
    assert words.startswith(head + ".")
    scenarios = search.counterexample_scenarios(sat)
    cx = ideal["counterexamples_on_the_ideal_plant"]
    assert [c["name"] for c in cx] == [s.name for s, _ in scenarios]
    assert len(cx) >= 1  # the saturating search collides at seed 0 (Theorem 2 does on the ideal plant too)
    said = []
    for c, (s, _) in zip(cx, scenarios, strict=True):
        assert c["collides"] == (c["vm_min_clearance"] < s.field.chi_b)
        said.append(
            f"`{c['name']}` on the ideal plant (vm): min clearance {c['vm_min_clearance']:.6g} m, "
            f"{'collides' if c['collides'] else 'no collision'}, {'reaches' if c['vm_reached'] else 'does not reach'}."
        )
    # whole: the head, then one sentence per counterexample, one space apart (session 14's mutation sample: another
    # separator survived the head and the sentences asserted one by one)
    assert words == " ".join([head + "."] + said)
    # rerun on the ideal plant: the vm run of the counterexample scenario with the plant reset
    s0 = dataclasses.replace(scenarios[0][0], plant=PlantSettings())
    from wheelbot_cas.simulation import simulate

    m = simulate(s0, backend="vm").metrics
    assert cx[0]["vm_min_clearance"] == checkers.num(m["min_clearance"]) and cx[0]["vm_reached"] == bool(m["reached"])


@pytest.mark.parametrize(
    ("run", "kinds"),
    [
        (plant._thm2_collision_saturated, search.COLLISION_KINDS),
        (plant._thm2_convergence_saturated, search.STALL_KINDS),
    ],
)
def test_each_theorem2_claim_keeps_its_own_counterexamples(ctx, sat, run, kinds):
    r = run(ctx)
    assert ctx.searches["theorem2_saturated"] is sat  # the one search of the audit
    assert r.evidence["counts_against_this_claim"] == list(kinds)
    mine = [e for e in sat.evidence.get("counterexamples", []) if e["kind"] in kinds]
    assert r.evidence.get("counterexamples", []) == mine
    assert (r.verdict == "refuted") == bool(mine)
    if mine:
        assert r.evidence["counterexample"] == mine[0]


def test_the_saturated_theorem2_claims_are_the_parts_of_a_crafted_search():
    """With a search result crafted here: the collision claim is refuted by the collision only, the convergence
    claim by the stall only, and each asks the context for the key ``theorem2_saturated``."""

    class Ctx:
        asked = []

        def search(self, key, run=None):
            self.asked.append(key)
            assert callable(run)
            ev = {"counterexamples": [{"kind": "collision", "i": 0}, {"kind": "stalled", "i": 1}], "open_fraction": 0}
            return checkers.Result("refuted", ev)

    c = Ctx()
    col = plant._thm2_collision_saturated(c)
    conv = plant._thm2_convergence_saturated(c)
    assert c.asked == ["theorem2_saturated", "theorem2_saturated"]
    assert col.verdict == conv.verdict == "refuted"
    assert col.evidence["counterexample"] == {"kind": "collision", "i": 0}
    assert conv.evidence["counterexample"] == {"kind": "stalled", "i": 1}


# ---------------------------------------------------------------------------------------------------------------
# Theorem 1's family on the saturating plant

FIRST = "family: within the limits, ideal-plant outcome (batch)"
BEYOND = "family: beyond omega_max, re-simulated on the saturating plant (vm)"
U_CHECK = "family: |u| <= u_max (batch peaks, re-simulated samples)"


def test_family_sample_size_seed_and_counts(ctx, family):
    ev = family[FIRST].evidence["family"]
    n = max(search.MIN_BUDGET, BUDGET // plant.BUDGET_FRACTION)
    assert ev["sampled_family"] == search.THM1.name and ev["ranges"] == search.THM1.ranges
    assert (
        ev["sample"]["runs"] == n and ev["sample"]["seed"] == ctx.search_seed and ev["sample"]["dt"] == search.THM1.dt
    )
    assert list(ev["ideal_plant_outcomes"]) == [batch.STATUS[k] for k in sorted(batch.STATUS)]
    assert sum(ev["ideal_plant_outcomes"].values()) == n
    assert ev["open_fraction"] == checkers.num(ev["ideal_plant_outcomes"]["ran all steps"] / n, 4)
    assert "in_words" not in ev and ev["why"].startswith("a run whose commanded |u| <= u_max")
    k = ev["runs_commanded_omega_over_omega_max"]
    assert family[FIRST].evidence["runs"] == n - k  # the runs within the limits keep their outcome
    rs = ev["resimulated_on_the_saturating_plant"]
    assert rs["runs"] == k and rs["reached"] + rs["stalled"] <= k
    assert k > 0, "(11) does not bound ω: some sampled run commands |ω| > ω_max (eq11_omega_bound)"
    assert list(family) == [FIRST, BEYOND, U_CHECK]
    assert family[BEYOND].evidence["runs"] == k


def test_law9_never_commands_more_than_u_max(family):
    """(9): u = u_max tanh(·), so |u| ≤ u_max at every sample, on either plant."""
    ev = family[FIRST].evidence["family"]
    n = ev["sample"]["runs"]
    assert ev["runs_commanded_u_over_u_max"] == 0 and ev["max_abs_u_over_u_max"] <= 1.0
    assert ev["resimulated_on_the_saturating_plant"]["runs_u_over_u_max"] == 0
    u = family[U_CHECK]
    assert u.verdict == "holds-numerically" and u.evidence["margin"] >= 0
    assert (u.evidence["quantity"], u.evidence["bound_name"]) == ("|u|", "u_max")
    assert u.evidence["runs"] == n + ev["resimulated_on_the_saturating_plant"]["runs"]
    assert ev["max_abs_omega_over_omega_max"] > 1.0  # the runs re-simulated exceed ω_max somewhere


def test_family_in_words_states_the_sample(ctx, family):
    ev = family[FIRST].evidence["family"]
    words = family[FIRST].evidence["in_words"]
    rs = ev["resimulated_on_the_saturating_plant"]
    assert words.startswith(f"Sampled family `{search.THM1.name}` (")
    for part in (
        f"{ev['sample']['runs']} runs, seed {ctx.search_seed}, RK4 at dt = {search.THM1.dt:g} s, on the ideal plant",
        ", ".join(f"{k} {v}" for k, v in ev["ideal_plant_outcomes"].items()),
        f"Commanded |u| > u_max in 0 runs (largest |u|/u_max {ev['max_abs_u_over_u_max']:.6g})",
        f"commanded |ω| > ω_max in {ev['runs_commanded_omega_over_omega_max']} runs",
        f"Those {rs['runs']} re-simulated on the saturating plant (vm, horizon up to 4× if not reached): "
        f"{rs['reached']} reach, {rs['stalled']} stall, 0 command |u| > u_max",
        f"t_reach at most {rs['max_t_reach_ratio_saturated_over_ideal']:.4g}× the ideal plant's.",
    ):
        assert part in words, part


def test_the_slowest_resimulated_run_and_the_reach_ratio(family):
    rs = family[FIRST].evidence["family"]["resimulated_on_the_saturating_plant"]
    slow = rs["slowest"]
    assert set(slow) >= {"start", "gains", "limits", "t_reach", "t_reach_ideal", "reached", "stalled"}
    if slow["reached"] and slow["t_reach_ideal"]:
        assert rs["max_t_reach_ratio_saturated_over_ideal"] >= slow["t_reach"] / slow["t_reach_ideal"] * (1 - 1e-5)


def test_resimulate_one_run_on_the_saturating_plant():
    U = np.random.default_rng(5).random((3, search.THM1.dim))
    sat = search.theorem1_runs(U, plant.SAT1)
    rec, u = plant._resimulate(sat, 1, np.inf)
    s = search.run_scenario(sat, 1, "sat1-1", t_final=float(sat.horizon[1]))
    assert rec["limits"] == [s.robot.u_max, s.robot.omega_max] and rec["gains"] == dict(s.gains)
    assert rec["start"] == [checkers.num(x, 8) for x in sat.starts[1]]
    assert rec["t_reach_ideal"] is None  # the ideal run did not reach (inf)
    assert rec["t_final"] in (checkers.num(sat.horizon[1]), checkers.num(plant.HORIZON_EXTENSION * sat.horizon[1]))
    assert rec["reached"] == (rec["t_reach"] is not None)
    if rec["reached"]:
        assert not rec["stalled"]
        steps = rec["t_reach"] / sat.family.dt
        assert abs(steps - round(steps)) < 1e-6  # reached at a sample
    assert 0.0 <= rec["omega_saturated_fraction"] <= 1.0
    assert rec["max_abs_u_over_u_max"] <= 1.0  # (9): |u| ≤ u_max
    assert np.max(np.abs(u)) <= s.robot.u_max * (1 + 1e-12)
    rec2, _ = plant._resimulate(sat, 1, 12.345678901)
    assert rec2["t_reach_ideal"] == 12.3457


def test_thm1_saturated_combines_reach_u_bound_and_the_family(ctx, monkeypatch):
    """The claim on two of Fig. 6's starts: under (11) with z(0) = 0 the law keeps |ω| ≤ ω_max (eq11_omega_bound),
    so each ideal-plant run is its own saturating-plant run and none is simulated anew (the path that simulates
    anew is tested with crafted runs in test_claims_plant.py)."""
    runs = [load_scenario("fig06-start1"), load_scenario("fig06-start2")]
    monkeypatch.setattr(plant, "thm1_scenarios", lambda: runs)
    r = plant._thm1_saturated(ctx)
    assert list(r.evidence)[:2] == ["reach on the saturating plant", "|u| <= u_max unsaturated"]
    assert list(r.evidence)[2:] == [FIRST, BEYOND, U_CHECK]
    reach = r.evidence["reach on the saturating plant"]
    assert reach["verdict"] == "holds-numerically"  # Theorem 1: every run reaches the target
    assert reach["runs"] == 2 and reach["simulated_on_the_saturating_plant"] == []
    assert {s.name for s in runs} <= set(ctx.sims) and not any(k.endswith("-saturating") for k in ctx.sims)
    ub = r.evidence["|u| <= u_max unsaturated"]
    assert ub["verdict"] == "holds-numerically" and ub["runs"] == 2 and ub["bound_name"] == "u_max"
    assert ub["bound"] == runs[0].robot.u_max
    assert r.verdict == checkers.combine({k: checkers.Result(v["verdict"]) for k, v in r.evidence.items()}).verdict
