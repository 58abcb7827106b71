"""The search's outputs a reader or a later run reads back (issue 17 item 5): the counterexample scenario files
(written by :func:`search.scenario_toml`, read back by the scenario loader: every key round-trips), their TOML
numbers, and :func:`search.part_against`, the verdict table by which one search result bears on each claim.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import parse_scenario
from wheelbot_cas.verify import checkers, search


@pytest.mark.parametrize(
    ("x", "text"),
    [(True, "true"), (False, "false"), (3, "3"), (0, "0"), (1.0, "1.0"), (-2.5, "-2.5"), (1e-7, "1e-07"),
     (1e300, "1e+300"), (math.inf, "inf"), (-math.inf, "-inf"), (0.1, "0.1"), (np.float64(2.0), "2.0")],
)  # fmt: skip
def test_toml_values_are_toml_numbers_that_read_back_exactly(x, text):
    """bool before int (True is an int), an int as it is, a float with a point or exponent (TOML has no "2" float)."""
    assert search._toml_value(x) == text
    back = tomllib.loads(f"v = {text}")["v"]
    assert back == x and type(back) is (bool if isinstance(x, bool) else int if isinstance(x, int) else float)


@pytest.mark.parametrize("law", ["positioning", "avoidance"])
@pytest.mark.parametrize("plant", [False, True])
def test_a_counterexample_scenario_file_reads_back_as_the_scenario(law, plant):
    """Every key of the written file is the scenario's: robot, start, target, gains, field and obstacles, sim, the
    plant when off its defaults; the description round-trips its backslashes and triple quotes."""
    fam, make = (search.THM1, search.theorem1_runs) if law == "positioning" else (search.THM2, search.theorem2_runs)
    run = make(np.full((1, fam.dim), 0.3), fam)
    s = search.run_scenario(run, 0, "cex-file")
    if plant:
        import dataclasses

        s = dataclasses.replace(s, plant=PlantSettings(saturate=True, tau=0.15, delay_steps=2, seed=7))
    words = 'found by a test: a """ b \\ c'
    back = parse_scenario(tomllib.loads(search.scenario_toml(s, words)), allow_constraint_violation=True)
    assert (back.name, back.law, back.description) == ("cex-file", law, words)
    assert back.robot == s.robot and back.start == s.start and back.target == s.target
    assert dict(back.gains) == dict(s.gains) and back.sim == s.sim and back.plant == s.plant
    assert back.obstacles == s.obstacles
    if law == "avoidance":
        f, g = back.field, s.field
        assert (f.beta, f.delta, f.n, f.chi_a, f.chi_b) == (g.beta, g.delta, g.n, g.chi_a, g.chi_b)
        assert len(back.obstacles) == int(run.values["m"][0]) >= 1


# ---------------------------------------------------------------------------
# part_against: one search, the claims it bears on
def _full(verdict="holds-numerically", cex=(), unconfirmed=(), open_fraction=0.0):
    ev = {"family": "thm2", "runs": 10, "open_fraction": open_fraction}
    if cex:
        ev["counterexamples"] = list(cex)
        ev["counterexample"] = cex[0]
    if unconfirmed:
        ev["unconfirmed_failures"] = list(unconfirmed)
    return checkers.Result(verdict, ev)


def test_a_counterexample_of_the_claims_kind_refutes_it_with_its_own_counterexamples_only():
    cex = [{"kind": "stalled", "i": 1}, {"kind": "collision", "i": 2}, {"kind": "non-finite state", "i": 3}]
    full = _full("refuted", cex)
    r = search.part_against(full, search.COLLISION_KINDS)
    assert r.verdict == "refuted"
    assert r.evidence["counterexample"] == {"kind": "collision", "i": 2}
    assert r.evidence["counterexamples"] == [{"kind": "collision", "i": 2}]
    assert r.evidence["counts_against_this_claim"] == ["collision"]
    assert r.evidence["runs"] == 10 and r.evidence["family"] == "thm2"  # the rest of the search's evidence
    r = search.part_against(full, search.STALL_KINDS)
    assert r.verdict == "refuted" and r.evidence["counterexamples"] == [cex[0], cex[2]]
    assert r.evidence["counterexample"] == cex[0]


def test_counterexamples_of_other_kinds_leave_the_claim_at_the_search_verdict():
    r = search.part_against(_full("refuted", [{"kind": "stalled"}]), search.COLLISION_KINDS)
    assert r.verdict == "holds-numerically"
    assert "counterexample" not in r.evidence and "counterexamples" not in r.evidence


@pytest.mark.parametrize(
    ("full", "verdict"),
    [
        (_full(unconfirmed=[{"kind": "collision"}]), "inconclusive"),  # a failure of its kind, not confirmed
        (_full(unconfirmed=[{"kind": "stalled"}]), "holds-numerically"),  # … of another kind
        (_full("inconclusive"), "inconclusive"),
        (_full(open_fraction=0.01), "holds-numerically"),  # at most 1 % of the runs open: still holds
        (_full(open_fraction=0.0101), "inconclusive"),
        (_full(open_fraction=None), "holds-numerically"),
    ],
)
def test_without_a_counterexample_the_verdict_is_at_most_holds_numerically(full, verdict):
    assert search.part_against(full, search.COLLISION_KINDS).verdict == verdict
