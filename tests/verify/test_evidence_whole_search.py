"""The whole evidence of the falsification searches at the smallest budget (issue 17 item 5, verify/ part A).

Theorem 1's search (holds numerically at budget 200, seed 1) and Theorem 2's (refuted by a confirmed collision):
the complete key sets, the sizes worked out from the budget by hand, and every count and text checked against
the numbers it is built from (outcome counts sum to the sampled runs, failures are the failing statuses, a
counterexample's derived fields follow from its own parameters, the scenario rebuilds from its unit-cube point).
Then part_against on both kinds. About 1 s of CPU per search (module-scoped fixtures).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelbot_cas.verify import checkers, search

SEED = 1


@pytest.fixture(scope="module")
def thm1():
    return search.search_theorem1(search.MIN_BUDGET, SEED)


@pytest.fixture(scope="module")
def thm2():
    return search.search_theorem2(search.MIN_BUDGET, SEED)


TOP_KEYS = {
    "family",
    "law",
    "ranges",
    "size",
    "outcomes",
    "open_fraction",
    "dt_check",
    "local_search_best_score",
    "failures",
    "seconds",
}


def _common(r, family):
    ev = r.evidence
    assert search.MIN_BUDGET == 200
    assert ev["family"] == family.name and ev["law"] == family.law and ev["ranges"] == family.ranges
    # budget 200: the local search is 4 starts × (1 + 4 iterations × 12) = 196 runs at most, so the sample is
    # max(200 − 196, 200 // 2) = 100 runs
    size = ev["size"]
    assert set(size) == {
        "sampled_runs",
        "local_search_runs",
        "total_runs",
        "local_search",
        "seed",
        "dt",
        "tol",
        "horizon",
        "rk4_steps",
    }
    assert size["sampled_runs"] == 100
    assert 0 < size["local_search_runs"] <= 196
    assert size["total_runs"] == 100 + size["local_search_runs"]
    assert size["local_search"] == "(1+12) Gaussian steps in the unit cube, 4 iterations, from the 4 worst sampled runs"
    assert size["seed"] == SEED and size["dt"] == family.dt and size["tol"] == family.tol
    assert size["horizon"] == (
        f"per run 1.5·d0/u_max + 1.5·ln(1 + d0/tol)/(K1·u_max) + transients, at most {family.t_cap:g} s"
    )
    assert size["rk4_steps"] >= 100  # every run takes at least one step
    # one count per status, summing to the sampled runs; the failures are the failing statuses
    out = ev["outcomes"]
    assert set(out) == {"ran all steps", "reached", "collision", "non-finite state", "stalled"}
    assert sum(out.values()) == 100
    assert ev["failures"] == out["collision"] + out["non-finite state"] + out["stalled"]
    assert ev["open_fraction"] == checkers.num(out["ran all steps"] / 100, 4)
    # the step check: the first min(256, 100) = 100 runs again at dt/2
    assert ev["dt_check"]["runs"] == 100 and ev["dt_check"]["dt_half"] == family.dt / 2
    assert set(ev["dt_check"]) == {"runs", "dt_half", "same_status", "max_abs_change_min_clearance"}
    assert 0 <= ev["dt_check"]["same_status"] <= 100 and ev["dt_check"]["max_abs_change_min_clearance"] >= 0
    assert len(ev["local_search_best_score"]) == 4  # one per start
    assert set(ev["seconds"]) == {"sampling", "batch", "local_search_and_dt_check", "confirmation"}
    assert all(v >= 0 for v in ev["seconds"].values())


def test_theorem1_search_holds_numerically(thm1):
    _common(thm1, search.THM1)
    ev = thm1.evidence
    assert set(ev) == TOP_KEYS  # no clearance (positioning), no counterexample, nothing unconfirmed
    # the verdict rule: no failure found and at most 1 % of runs open
    assert ev["failures"] == 0 and ev["outcomes"]["ran all steps"] <= 1
    assert thm1.verdict == "holds-numerically"
    assert search.counterexample_scenarios(thm1) == []


def test_theorem2_search_is_refuted_by_a_confirmed_collision(thm2):
    fam = search.THM2
    _common(thm2, fam)
    ev = thm2.evidence
    assert thm2.verdict == "refuted" and thm2.counterexample is None  # runs, not a point
    assert set(ev) >= TOP_KEYS | {"min_clearance_over_chi_b", "counterexample", "counterexamples"}
    assert set(ev) <= TOP_KEYS | {
        "min_clearance_over_chi_b",
        "counterexample",
        "counterexamples",
        "unconfirmed_failures",
    }
    assert ev["failures"] >= 1
    cexs = ev["counterexamples"]
    assert ev["counterexample"] == cexs[0]
    kinds = [e["kind"] for e in cexs]
    assert len(set(kinds)) == len(kinds)  # the worst of each kind only
    for e in cexs + ev.get("unconfirmed_failures", []):
        assert e["confirmation"].get("confirmed") is (e in cexs)
    e = cexs[0]
    assert set(e) == {"kind", "start", "params", "batch", "confirmation", "why", "scenario"}
    p = e["params"]
    assert set(p) == {
        "K1",
        "u_max",
        "omega_max",
        "Ks",
        "chi_a",
        "chi_b",
        "n",
        "obstacles",
        "obstacle_distance_from_target",
    }
    assert len(e["start"]) == 3 and len(p["obstacles"]) == len(p["obstacle_distance_from_target"]) >= 1
    for (ox, oy, _, _), d in zip(p["obstacles"], p["obstacle_distance_from_target"], strict=True):
        assert d == pytest.approx(math.hypot(ox, oy), rel=1e-6)  # 6 digits of the distance from the target
    b = e["batch"]
    assert set(b) == {"steps", "t_exit", "final_distance", "min_clearance"}
    assert b["t_exit"] == pytest.approx(b["steps"] * fam.dt)
    if e["kind"] == "collision":
        # the confirmation's clearance (vm) is of a collision: a confirmed collision is min_clearance < χ_b
        assert e["confirmation"]["vm_min_clearance"] < p["chi_b"]
        # why: the field's push β·√(2/δ)·e^(−1/2) against the distance of the obstacle nearest the start
        sx, sy = e["start"][:2]
        j = int(np.argmin([math.hypot(ox - sx, oy - sy) for ox, oy, _, _ in p["obstacles"]]))
        _, _, beta, delta = p["obstacles"][j]
        push = beta * math.sqrt(2.0 / delta) * math.exp(-0.5)
        dist = p["obstacle_distance_from_target"][j]
        assert e["why"].startswith(
            "inside chi_b the field's term of (23) is (2 beta/delta) chi e^(-chi^2/delta) <= beta sqrt(2/delta)"
            " e^(-1/2) = "
        )
        assert f"= {push:.4g} m, while the attraction |(x, y)| near the obstacle is about {dist:.4g} m: " in e["why"]
        tail = (
            "the field cannot reverse (x_s, y_s), so the robot is not turned away"
            if push < dist - p["chi_b"]
            else "the field reverses (x_s, y_s) only close to the obstacle, too late at this speed and Ks"
        )
        assert e["why"].endswith(tail)
    sc = e["scenario"]
    assert set(sc) == {"name", "t_final", "U"}
    assert sc["name"] == f"thm2-{e['kind'].replace(' ', '-')}" and len(sc["U"]) == fam.dim
    assert all(0.0 <= u <= 1.0 for u in sc["U"])
    # the counterexample file: rebuilt from U, described from the evidence
    (s, desc), *_ = search.counterexample_scenarios(thm2)
    assert s.name == sc["name"] and s.sim.t_final == sc["t_final"]
    assert desc == (
        f"Counterexample to Theorem 2 found by wheelbot_cas.verify.search (family {fam.name}, seed {SEED}): "
        f"{e['kind']} at t = {b['t_exit']:g} s in the batch engine, confirmed on the vm backend. {e['why']}"
    )


def test_part_against_each_kind(thm2):
    ev = thm2.evidence
    kinds = {e["kind"] for e in ev["counterexamples"]}
    base = {k: v for k, v in ev.items() if k not in ("counterexample", "counterexamples")}
    for against in (search.COLLISION_KINDS, search.STALL_KINDS):
        part = search.part_against(thm2, against)
        mine = [e for e in ev["counterexamples"] if e["kind"] in against]
        expected = base | {"counts_against_this_claim": list(against)}
        if mine:
            expected |= {"counterexample": mine[0], "counterexamples": mine}
            assert part.verdict == "refuted"
        else:
            others = [e for e in ev.get("unconfirmed_failures", []) if e["kind"] in against]
            open_ = others or ev["open_fraction"] > 0.01
            assert part.verdict == ("inconclusive" if open_ else "holds-numerically")
        assert part.evidence == expected
    assert "collision" in kinds  # the crafted budget/seed does find a collision (else the test above says little)


def test_part_against_a_holding_search(thm1):
    part = search.part_against(thm1, search.STALL_KINDS)
    assert part.verdict == "holds-numerically"
    assert part.evidence == thm1.evidence | {"counts_against_this_claim": ["stalled", "non-finite state"]}


@pytest.mark.parametrize(
    ("budget", "seed", "message"),
    [
        (True, 0, "budget must be an integer number of runs, got True"),
        (2.5, 0, "budget must be an integer number of runs, got 2.5"),
        (199, 0, f"budget must be in [200, {search.MAX_BUDGET}] runs, got 199"),
        (search.MAX_BUDGET + 1, 0, f"budget must be in [200, {search.MAX_BUDGET}] runs, got {search.MAX_BUDGET + 1}"),
        (300, -1, "seed must be an integer >= 0, got -1"),
        (300, False, "seed must be an integer >= 0, got False"),
    ],
)
def test_budget_and_seed_refusals(budget, seed, message):
    with pytest.raises(ValueError) as e:
        search.search_theorem1(budget, seed)
    assert str(e.value) == message
