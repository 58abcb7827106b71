"""Counterexample search (verify.search): a planted counterexample is found, confirmed, written and reproduced."""

import json

import numpy as np
import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.reporting.counterexamples import write_counterexamples
from wheelbot_cas.verify import search


def _planted(U, family=search.THM2):
    """Theorem 2's family pinned where the field must lose: one obstacle 200 m out, on the line, head-on."""
    U = np.array(U, float)
    U[:, 1] = 0.0  # one obstacle
    U[:, 7] = 1.0  # D = 200 m from the target
    U[:, 10] = 0.05  # collinear, heading at the target
    U[:, 12] = 0.0  # beta = 1
    return search.theorem2_runs(U, family)


def _planted_search(seed=0):
    return search._search(search.THM2, _planted, 300, seed, None, False, 2, "planted")


@pytest.fixture(scope="module")
def planted():
    return _planted_search()


def test_planted_counterexample_is_found_and_confirmed(planted):
    assert planted.verdict == "refuted"
    ex = planted.evidence["counterexample"]
    assert ex["kind"] == "collision" and ex["confirmation"]["confirmed"]
    assert ex["confirmation"]["vm_min_clearance"] < ex["params"]["chi_b"]
    assert planted.evidence["outcomes"]["collision"] >= 0.2 * planted.evidence["size"]["sampled_runs"]
    assert "cannot reverse" in ex["why"]


def test_written_scenario_reproduces_the_collision_via_the_cli(planted, tmp_path):
    paths = write_counterexamples(tmp_path / "cx", results={"planted": planted}, figures=False)
    toml = [p for p in paths if p.suffix == ".toml"]
    assert toml, paths
    assert main(["simulate", str(toml[0]), "--out", str(tmp_path / "run")]) == 0
    metrics = json.loads((tmp_path / "run" / f"{toml[0].stem}.json").read_text())
    chi_b = planted.evidence["counterexample"]["params"]["chi_b"]
    assert metrics["min_clearance"] < chi_b and not metrics["reached"]


def test_same_seed_same_files(planted, tmp_path):
    again = _planted_search()
    a = write_counterexamples(tmp_path / "a", results={"planted": planted}, figures=False)
    b = write_counterexamples(tmp_path / "b", results={"planted": again}, figures=False)
    assert [p.name for p in a] == [p.name for p in b]
    for p, q in zip(a, b, strict=True):
        assert p.read_bytes() == q.read_bytes(), p.name


def test_theorem1_search_small_budget_reports_family_and_size():
    r = search.search_theorem1(300, 1)
    assert r.verdict == "holds-numerically"  # Theorem 1 survives the search (L̇1 ≤ 0 holds under (11))
    ev = r.evidence
    assert ev["size"]["total_runs"] >= 300 and ev["family"] == search.THM1.name
    assert set(ev["seconds"]) == {"sampling", "batch", "local_search_and_dt_check", "confirmation"}
    assert sum(ev["outcomes"].values()) == ev["size"]["sampled_runs"]


@pytest.mark.parametrize("budget", [0, 10, -5, 1.5, True, "100", search.MAX_BUDGET + 1])
def test_bad_budgets_are_refused(budget):
    with pytest.raises(ValueError, match="budget"):
        search.search_theorem2(budget, 0)


def test_bad_seed_is_refused():
    with pytest.raises(ValueError, match="seed"):
        search.search_theorem1(300, -1)


def test_theorem2_search_small_budget_runs_theorem2s_family():
    """search_theorem2 searches law (22) under (25) (family THM2), not another family, with the runs it was
    given; its verdict is not asserted here (the planted and audit tests judge verdicts)."""
    r = search.search_theorem2(300, 1)
    ev = r.evidence
    assert ev["family"] == search.THM2.name != search.THM1.name
    assert ev["size"]["total_runs"] >= 300
    assert sum(ev["outcomes"].values()) == ev["size"]["sampled_runs"]


def test_theorem2_starts_lie_beyond_the_farthest_obstacle_by_the_stated_gap():
    """THM2's "start" range: on the line, beyond the farthest obstacle by χ_b·1.1 … 3·χ_a; so every obstacle is at
    least 1.1 χ_b from the start (its distance ≥ r0 − D_j along the line), which is why no start needs moving."""
    U = np.random.default_rng(18).random((4000, search.THM2.dim))
    run = search.theorem2_runs(U)
    v = run.values
    x0, y0 = run.starts[:, 0], run.starts[:, 1]
    r0 = np.hypot(x0, y0)
    ex, ey = x0 / r0, y0 / r0
    used = np.arange(3)[None, :] < v["m"][:, None]
    along = np.where(used, v["ox"] * ex[:, None] + v["oy"] * ey[:, None], -np.inf)  # D_j: the obstacle along the line
    gap = r0 - along.max(axis=1)
    chi_b, chi_a = v["chi_b"], v["chi_a"]
    assert np.all(gap >= 1.1 * chi_b * (1 - 1e-9)) and np.all(gap <= 3.0 * chi_a * (1 + 1e-9))
    assert (gap / chi_b).min() < 1.2  # the range's low end is reached, not only stated
    clear = np.where(used, np.hypot(x0[:, None] - v["ox"], y0[:, None] - v["oy"]), np.inf).min(axis=1)
    assert np.all(clear >= gap * (1 - 1e-9))
