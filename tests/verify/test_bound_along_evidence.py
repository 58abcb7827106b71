"""check_bound_along: every evidence field, the boundary |x| = bound, the worst run (mutants that survived)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelbot_cas.verify import checkers


def test_holding_bound_reports_the_run_closest_to_it():
    # a: |x| − 0.6 = (−0.5, −0.1); b: |x| − 0.3 = (−0.05, −0.2): b's sample 0 is the closest, margin 0.05
    r = checkers.check_bound_along({"a": np.array([0.1, -0.5]), "b": np.array([0.25, 0.1])}, {"a": 0.6, "b": 0.3})
    assert r.verdict == "holds-numerically"
    assert r.evidence == {
        "runs": 2,
        "trajectory_samples": 4,
        "bound": 0.3,
        "max_abs": 0.25,
        "worst_run": "b",
        "worst_sample": 0,
        "margin": pytest.approx(0.05, rel=1e-6),
    }
    assert "counterexample" not in r.evidence


def test_violated_bound_names_the_largest_excess():
    # a: |x| − 0.6 = (−0.5, +0.1); b: (+0.05, −0.4): the counterexample is a's sample 1, |−0.7| > 0.6
    r = checkers.check_bound_along({"a": np.array([0.1, -0.7]), "b": np.array([0.65, 0.2])}, {"a": 0.6, "b": 0.6})
    assert r.verdict == "refuted"
    ev = r.evidence
    assert (ev["worst_run"], ev["worst_sample"], ev["max_abs"], ev["bound"]) == ("a", 1, 0.7, 0.6)
    assert ev["margin"] == pytest.approx(-0.1, rel=1e-6)
    assert ev["counterexample"] == {"run": "a", "sample": 1, "value": 0.7, "bound": 0.6}


def test_the_bound_itself_is_allowed():
    # |x| ≤ bound: a sample on the bound holds, with margin 0
    r = checkers.check_bound_along({"a": np.array([-0.5, 0.25])}, {"a": 0.5})
    assert r.verdict == "holds-numerically" and r.evidence["margin"] == 0.0 and r.evidence["worst_sample"] == 0
    assert math.copysign(1.0, r.evidence["margin"]) == 1.0  # +0: printed "0.0", not "-0.0" (the committed evidence)


def test_a_tie_keeps_the_first_run():
    r = checkers.check_bound_along({"a": np.array([0.5]), "b": np.array([-0.5])}, {"a": 1.0, "b": 1.0})
    assert r.evidence["worst_run"] == "a" and r.evidence["margin"] == 0.5
