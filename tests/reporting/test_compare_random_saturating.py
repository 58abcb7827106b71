"""compare-random.md's section "tuned, on a saturating plant" (compare_random.run_saturating): the committed
numbers are those of runs (rows recomputed from vm simulations), the statistics and the spread those of the
rows, the verdicts follow the numbers."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from wheelbot_cas.reporting import compare, compare_tuned
from wheelbot_cas.reporting import compare_random as cr
from wheelbot_cas.simulation import simulate

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def committed():
    return json.loads((REPORTS / "compare-random.json").read_text())


def _case(obj, name):
    return next(c for c in cr.random_cases(obj["settings"]["cases"], obj["settings"]["seed"]) if c.name == name)


def test_committed_section_is_consistent(committed):
    """The section's settings are compare_tuned's; tuned gains are grid points within (25), tuned on the tuning
    cases; the paper rows at Table 1's gains; the markdown renders the JSON."""
    cr.validate_random(committed)  # includes validate_saturating: statistics and spread recomputed
    sec = committed["saturating"]
    assert sec["plant"] == compare_tuned.SATURATING and sec["noisy_plant"] == compare_tuned.NOISY
    assert sec["seeds"] == list(compare_tuned.SEEDS) and sec["grid"] == {
        k: list(v) for k, v in compare_tuned.GRID.items()
    }
    n_tuning = sum(c["split"] == "tuning" for c in committed["cases"])
    paper = {k: compare.table1()["gains"][k] for k in ("K1", "Ks")}
    for k in sec["controllers"]:
        if k["name"].endswith("-paper"):
            assert k["gains"] == paper
        elif k["name"].endswith("-tuned"):
            t = sec["tuning"][k["law"]]
            assert k["gains"] == {"K1": t["K1"], "Ks": t["Ks"]} and t["of"] == n_tuning
            assert k["gains"] in cr.grid_points(k["law"], compare_tuned.GRID)  # within its constraint (25)
            assert t["points"] == len(cr.grid_points(k["law"], compare_tuned.GRID))
        else:
            assert k["name"] == sec["mpc"] == compare_tuned.MPC
    text = (REPORTS / "compare-random.md").read_text()
    assert text == cr.random_markdown(committed)
    assert "## Tuned, on a saturating plant" in text and "### With noise and delay" in text


def _prefix_row(sc):
    """A run's row recomputed from simulate() (vm, all steps) over the samples up to the batch engine's exit
    (the first sample within sim.tol of the target): the fields of the section's rows, rounded like them."""
    r = simulate(sc)
    tr, rob = r.trajectory, sc.robot
    d = np.hypot(tr.x - sc.target[0], tr.y - sc.target[1])
    hit = np.flatnonzero(d <= sc.sim.tol)
    assert hit.size, "the recomputed row must be of a run that reached"
    k = int(hit[0])
    obs = np.array([(o.x, o.y) for o in sc.obstacles], dtype=float)
    clear = np.min(np.hypot(tr.x[: k + 1, None] - obs[None, :, 0], tr.y[: k + 1, None] - obs[None, :, 1]))
    n_u = int(np.count_nonzero(np.abs(tr.u[: k + 1]) > rob.u_max))
    n_w = int(np.count_nonzero(np.abs(tr.omega[: k + 1]) > rob.omega_max))
    num = cr.round_significant
    return {
        "outcome": "reached",
        "t_reach": num(float(tr.t[k])),
        "path_length": float(np.sum(np.hypot(np.diff(tr.x[: k + 1]), np.diff(tr.y[: k + 1])))),
        "min_clearance": num(float(clear)),
        "saturation_u": num(float(np.max(np.abs(tr.u[: k + 1]))) / rob.u_max),
        "saturation_omega": num(float(np.max(np.abs(tr.omega[: k + 1]))) / rob.omega_max),
        "saturation_u_applied": num(float(np.max(np.abs(tr.u_applied[: k + 1]))) / rob.u_max),
        "saturation_omega_applied": num(float(np.max(np.abs(tr.omega_applied[: k + 1]))) / rob.omega_max),
        "u_at_bound": num(n_u / (k + 1)),
        "omega_at_bound": num(n_w / (k + 1)),
        "u_at_bound_time": num(n_u * sc.sim.dt),
        "omega_at_bound_time": num(n_w * sc.sim.dt),
    }


def _check(row, want):
    for key, v in want.items():
        if key == "path_length":  # a sum: numpy's pairwise order vs the engine's running sum; the row has 4 digits
            assert row[key] == pytest.approx(v, rel=5e-4), key
        else:
            assert row[key] == v, key


def test_a_saturating_row_is_that_of_a_vm_run(committed):
    """The tuned law's row of the case with the largest commanded |ω| (clipped by the plant) that it reached:
    recomputed from simulate() (vm) of the same scenario on the saturating plant."""
    sec = committed["saturating"]
    k = next(k for k in sec["controllers"] if k["name"] == "avoidance-tuned")
    rows = [r for r in sec["results"] if r["controller"] == k["name"] and r["outcome"] == "reached"]
    row = max(rows, key=lambda r: r["saturation_omega"])
    assert row["saturation_omega"] > 1 and row["saturation_omega_applied"] <= 1  # the plant clipped it
    sc = cr._scenario(_case(committed, row["case"]), k["law"], k["gains"], plant=sec["plant"])
    _check(row, _prefix_row(sc))


def test_a_noisy_row_is_that_of_a_vm_run_with_its_seed(committed):
    sec = committed["saturating"]
    row = next(r for r in sec["noisy_results"] if r["controller"] == "apf-tuned" and r["outcome"] == "reached")
    k = next(k for k in sec["controllers"] if k["name"] == row["controller"])
    sc = cr._scenario(_case(committed, row["case"]), k["law"], k["gains"], plant={**sec["noisy_plant"],
                                                                                  "seed": row["seed"]})  # fmt: skip
    _check(row, _prefix_row(sc))


def test_an_mpc_row_is_its_run(committed):
    """An MPC row on the saturating plant is the closed-loop run's, equal to it (no wall-clock limit ends a
    solve: ``[mpc] max_solve_time = 0``, so a loaded machine reruns the committed row exactly)."""
    sec = committed["saturating"]
    row = next(r for r in sec["results"] if r["controller"] == sec["mpc"])
    again = cr._rounded(cr._mpc_row(_case(committed, row["case"]), sec["mpc"], sec["plant"]))
    again = {"case": row["case"], "controller": row["controller"], **again}
    assert again == row


def test_statistics_and_spread_are_those_of_the_rows(committed):
    sec = committed["saturating"]
    per = sec["statistics"]["controllers"]
    for k in sec["controllers"]:
        rs = [r for r in sec["results"] if r["controller"] == k["name"]]
        n_ok = sum(r["outcome"] == "reached" for r in rs)
        lo, hi = cr.wilson(n_ok, len(rs))
        assert (per[k["name"]]["wilson_low"], per[k["name"]]["wilson_high"]) == (cr._num(lo), cr._num(hi))
    s = sec["spread"][0]
    rs = [r for r in sec["noisy_results"] if (r["case"], r["controller"]) == (s["case"], s["controller"])]
    assert s["seeds"] == len(sec["seeds"]) == len(rs) and s["reached"] == sum(r["outcome"] == "reached" for r in rs)
    for key, bad_part in (("statistics", "statistics"), ("spread", "spread"), ("noisy_results", "noisy_results")):
        bad = copy.deepcopy(committed)
        if key == "statistics":
            bad["saturating"]["statistics"]["paired"][0]["law_faster"] += 1
        elif key == "spread":
            bad["saturating"]["spread"][0]["reached"] += 1
        else:
            bad["saturating"]["noisy_results"].pop()
        with pytest.raises(ValueError, match=bad_part):
            cr.validate_random(bad)
    bad = copy.deepcopy(committed)
    bad["saturating"]["results"][0].pop("omega_at_bound")
    with pytest.raises(ValueError, match="keys must be"):
        cr.validate_random(bad)


def test_verdicts_follow_the_numbers(committed):
    text = "\n".join(cr.saturating_verdicts(committed))
    sec = committed["saturating"]
    for law in cr.LAWS:
        assert f"**`{law}` tuned on the saturating plant: K1 = {sec['tuning'][law]['K1']:g}" in text
    # the MPC's rows equal its ideal ones iff the sentence says so
    test = [c["name"] for c in committed["cases"] if c["split"] == "test"]
    mpc = sec["mpc"]
    ideal = {r["case"]: r for r in committed["results"] if r["controller"] == mpc}
    same = [
        r["case"]
        for r in sec["results"]
        if r["controller"] == mpc
        and all(r[f] == ideal[r["case"]][f] for f in ("outcome", "t_reach", "path_length", "min_clearance"))
    ]
    assert f"as on the ideal plant in {len(same)}/{len(test)} cases" in text
    assert same, "the committed MPC has a case the clipping leaves as it was"
    bad = copy.deepcopy(committed)
    row = next(r for r in bad["saturating"]["results"] if r["controller"] == mpc and r["case"] == same[0])
    row["path_length"] = ideal[row["case"]]["path_length"] + 1.0
    moved = "\n".join(cr.saturating_verdicts(bad))
    assert f"as on the ideal plant in {len(same) - 1}/{len(test)} cases" in moved
    assert "the clipping does nothing)" not in moved
    # "Why: a larger K1" only when the tuned K1 is above the paper's; "clips it" only when |ω| was clipped
    bad = copy.deepcopy(committed)
    for k in bad["saturating"]["controllers"]:
        if k["gains"]:
            k["gains"]["K1"] = 0.1
    for r in bad["saturating"]["results"]:
        r["saturation_omega"] = min(r["saturation_omega"], 1.0)
    text = "\n".join(cr.saturating_verdicts(bad))
    assert "Why: a larger K1" not in text and "so the plant clips it" not in text
    assert "Why: a larger K1" in "\n".join(cr.saturating_verdicts(committed)) or all(
        sec["tuning"][law]["K1"] <= 0.1 for law in cr.LAWS
    )
