"""The whole evidence dict of the run checkers, one crafted input per outcome (issue 17 item 5, verify/ part A).

check_runs, check_bound_along, check_relations and combine: for each outcome and path the test builds a tiny input
and asserts the *complete* evidence — the key set by set equality, every count and text worked out by hand from
the input (the working is in the comments). No expectation is copied from a run's output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.checkers import Result, RunOutcome


def _run(label, reached=True, stalled=False, clearance=None, final=0.0, **details):
    return RunOutcome(label, reached, stalled, clearance, final, details)


# ---------------------------------------------------------------------------
# check_runs: (outcomes, kwargs) -> (verdict, whole evidence)
RUNS = [
    pytest.param(
        # two runs reach, no clearance asked: nothing fails, nothing open; no clearance listed (both None)
        [_run("a"), _run("b")],
        {},
        "holds-numerically",
        {"runs": 2, "failures": 0},
        id="all-reach",
    ),
    pytest.param(
        # clearances 0.5 and 0.25 against the limit 0.1: both clear; the smallest is 0.25
        [_run("a", clearance=0.5), _run("b", clearance=0.25)],
        {"clearance": 0.1},
        "holds-numerically",
        {"runs": 2, "failures": 0, "min_clearance": 0.25},
        id="clear",
    ),
    pytest.param(
        # run b at 0.05 < 0.1: one failure, its why "clearance 0.05 < 0.1" (.4g and :g of the numbers), its
        # details merged in; min_clearance is min(0.5, 0.05) = 0.05
        [_run("a", clearance=0.5), _run("b", clearance=0.05, start=[1, 2])],
        {"clearance": 0.1},
        "refuted",
        {
            "runs": 2,
            "failures": 1,
            "min_clearance": 0.05,
            "counterexample": {"run": "b", "why": "clearance 0.05 < 0.1", "start": [1, 2]},
            "failing_runs": ["b"],
        },
        id="too-close",
    ),
    pytest.param(
        # a stalls at distance 1.234567 (.4g → 1.235), c is still moving (open, but a failure wins), b reaches
        [_run("a", reached=False, stalled=True, final=1.234567, k=1), _run("b"), _run("c", reached=False)],
        {},
        "refuted",
        {
            "runs": 3,
            "failures": 1,
            "counterexample": {"run": "a", "why": "stalls at an equilibrium at distance 1.235", "k": 1},
            "failing_runs": ["a"],
        },
        id="stall",
    ),
    pytest.param(
        # two failures: the first listed is the counterexample, both named in order
        [_run("s", reached=False, stalled=True, final=2.0), _run("t", clearance=0.0)],
        {"clearance": 0.5},
        "refuted",
        {
            "runs": 2,
            "failures": 2,
            "min_clearance": 0.0,
            "counterexample": {"run": "s", "why": "stalls at an equilibrium at distance 2"},
            "failing_runs": ["s", "t"],
        },
        id="two-failures",
    ),
    pytest.param(
        # c neither reaches nor stalls: open with its details; no failure
        [_run("a"), _run("c", reached=False, z=3)],
        {},
        "inconclusive",
        {"runs": 2, "failures": 0, "open_runs": [{"run": "c", "why": "still moving at the horizon", "z": 3}]},
        id="still-moving",
    ),
    pytest.param(
        # need_reach=False (collision-freedom only): a stalled run is neither a failure nor open
        [_run("a", reached=False, stalled=True, final=3.0, clearance=0.5), _run("b", reached=False, clearance=0.4)],
        {"need_reach": False, "clearance": 0.1},
        "holds-numerically",
        {"runs": 2, "failures": 0, "min_clearance": 0.4},
        id="no-reach-needed",
    ),
    pytest.param(
        # a NaN clearance: not < 0.1 (NaN compares False), so open; it is left out of min_clearance (0.3 only)
        [_run("n", clearance=math.nan), _run("m", clearance=0.3)],
        {"clearance": 0.1},
        "inconclusive",
        {
            "runs": 2,
            "failures": 0,
            "min_clearance": 0.3,
            "open_runs": [{"run": "n", "why": "its minimum clearance is NaN"}],
        },
        id="nan-clearance",
    ),
    pytest.param(
        # only a NaN clearance: no min_clearance key at all
        [_run("n", clearance=math.nan)],
        {"clearance": 0.1},
        "inconclusive",
        {"runs": 1, "failures": 0, "open_runs": [{"run": "n", "why": "its minimum clearance is NaN"}]},
        id="only-nan-clearance",
    ),
    pytest.param(
        # clearances listed but no limit asked: min_clearance shown (0.125), nothing checked against it
        [_run("a", clearance=0.125)],
        {},
        "holds-numerically",
        {"runs": 1, "failures": 0, "min_clearance": 0.125},
        id="clearance-without-limit",
    ),
]


@pytest.mark.parametrize(("outcomes", "kw", "verdict", "evidence"), RUNS)
def test_check_runs_whole_evidence(outcomes, kw, verdict, evidence):
    r = checkers.check_runs(outcomes, **kw)
    assert r.verdict == verdict
    assert set(r.evidence) == set(evidence)
    assert r.evidence == evidence
    assert r.counterexample is None  # runs are named in the evidence, never as a point
    # cross-field: the failure count is the length of the named failing runs, refuted iff a failure
    assert r.evidence["failures"] == len(r.evidence.get("failing_runs", []))
    assert (r.verdict == "refuted") == (r.evidence["failures"] > 0)
    assert r.evidence["runs"] == len(outcomes)


def test_check_runs_refuses_no_runs():
    with pytest.raises(ValueError, match=r"^check_runs: no runs \(a verdict needs at least one\)$"):
        checkers.check_runs([])


# ---------------------------------------------------------------------------
# check_bound_along
BOUNDS = [
    pytest.param(
        # |a| = [1, 2, 0.5] under 4: worst sample 1 (2), margin 4 − 2 = 2; b = [3] under 10: margin 7, so a is worst;
        # 3 + 1 = 4 samples
        {"a": np.array([1.0, -2.0, 0.5]), "b": np.array([3.0])},
        {"a": 4.0, "b": 10.0},
        "holds-numerically",
        {
            "runs": 2,
            "trajectory_samples": 4,
            "bound": 4.0,
            "max_abs": 2.0,
            "worst_run": "a",
            "worst_sample": 1,
            "margin": 2.0,
        },
        id="holds",
    ),
    pytest.param(
        # b's |−12| = 12 over 10 by 2 (a's 2 under 4: excess −2): refuted at b's sample 0
        {"a": np.array([1.0, 2.0]), "b": np.array([-12.0, 1.0])},
        {"a": 4.0, "b": 10.0},
        "refuted",
        {
            "runs": 2,
            "trajectory_samples": 4,
            "bound": 10.0,
            "max_abs": 12.0,
            "worst_run": "b",
            "worst_sample": 0,
            "margin": -2.0,
            "counterexample": {"run": "b", "sample": 0, "value": 12.0, "bound": 10.0},
        },
        id="refuted",
    ),
    pytest.param(
        # a NaN beside 100 under 1: the 100 (index 1) still refutes; one NaN counted for run a
        {"a": np.array([math.nan, 100.0])},
        {"a": 1.0},
        "refuted",
        {
            "runs": 1,
            "trajectory_samples": 2,
            "bound": 1.0,
            "max_abs": 100.0,
            "worst_run": "a",
            "worst_sample": 1,
            "margin": -99.0,
            "non_finite_samples": {"a": 1},
            "counterexample": {"run": "a", "sample": 1, "value": 100.0, "bound": 1.0},
        },
        id="nan-beside-excess",
    ),
    pytest.param(
        # NaNs under the bound: inconclusive, 2 NaNs of run a; the finite 0.5 at index 2 is the worst, margin 0.5
        {"a": np.array([math.nan, math.nan, 0.5])},
        {"a": 1.0},
        "inconclusive",
        {
            "runs": 1,
            "trajectory_samples": 3,
            "bound": 1.0,
            "max_abs": 0.5,
            "worst_run": "a",
            "worst_sample": 2,
            "margin": 0.5,
            "non_finite_samples": {"a": 2},
            "why_inconclusive": "some samples are NaN: the bound is not shown there",
        },
        id="nan-inconclusive",
    ),
    pytest.param(
        # every sample NaN: no worst run at all, so no bound/max_abs/... keys
        {"a": np.array([math.nan])},
        {"a": 1.0},
        "inconclusive",
        {
            "runs": 1,
            "trajectory_samples": 1,
            "non_finite_samples": {"a": 1},
            "why_inconclusive": "some samples are NaN: the bound is not shown there",
        },
        id="all-nan",
    ),
    pytest.param(
        # an infinite sample exceeds the finite bound: value shown as the text "inf", margin "-inf"
        {"a": np.array([0.0, -math.inf])},
        {"a": 1.0},
        "refuted",
        {
            "runs": 1,
            "trajectory_samples": 2,
            "bound": 1.0,
            "max_abs": "inf",
            "worst_run": "a",
            "worst_sample": 1,
            "margin": "-inf",
            "counterexample": {"run": "a", "sample": 1, "value": "inf", "bound": 1.0},
        },
        id="infinite",
    ),
    pytest.param(
        # equal to the bound is no excess (excess 0 is not > 0): margin 0
        {"a": np.array([-3.0, 3.0])},
        {"a": 3.0},
        "holds-numerically",
        {
            "runs": 1,
            "trajectory_samples": 2,
            "bound": 3.0,
            "max_abs": 3.0,
            "worst_run": "a",
            "worst_sample": 0,
            "margin": 0.0,
        },
        id="at-the-bound",
    ),
    pytest.param(
        # a 2×2 array is 4 samples (np.size), raveled: |−5| at flat index 3 is over 4.5 by 0.5
        {"a": np.array([[1.0, 2.0], [3.0, -5.0]])},
        {"a": 4.5},
        "refuted",
        {
            "runs": 1,
            "trajectory_samples": 4,
            "bound": 4.5,
            "max_abs": 5.0,
            "worst_run": "a",
            "worst_sample": 3,
            "margin": -0.5,
            "counterexample": {"run": "a", "sample": 3, "value": 5.0, "bound": 4.5},
        },
        id="2d",
    ),
]


@pytest.mark.parametrize(("samples", "bound", "verdict", "evidence"), BOUNDS)
def test_check_bound_along_whole_evidence(samples, bound, verdict, evidence):
    r = checkers.check_bound_along(samples, bound)
    assert r.verdict == verdict
    assert set(r.evidence) == set(evidence)
    assert r.evidence == evidence
    assert r.counterexample is None
    if "margin" in r.evidence and isinstance(r.evidence["margin"], float):
        # cross-field: margin = bound − max_abs, refuted iff the margin is negative
        assert r.evidence["margin"] == pytest.approx(r.evidence["bound"] - r.evidence["max_abs"])
        assert (r.verdict == "refuted") == (r.evidence["margin"] < 0)


@pytest.mark.parametrize(
    ("samples", "bound", "message"),
    [
        ({}, {}, "check_bound_along: no runs"),
        ({"a": np.array([1.0])}, {}, "check_bound_along: run 'a' has no bound"),
        (
            {"a": np.array([1.0])},
            {"a": math.nan},
            "check_bound_along: run 'a': the bound = nan is not a finite double (it is NaN); give a double",
        ),
        ({"a": np.array([])}, {"a": 1.0}, "check_bound_along: run 'a' has no samples"),
    ],
)
def test_check_bound_along_refusals(samples, bound, message):
    with pytest.raises(ValueError) as e:
        checkers.check_bound_along(samples, bound)
    assert str(e.value) == message


# ---------------------------------------------------------------------------
# check_relations and combine
def test_check_relations_whole_evidence():
    # values: the float 1/3 shown to 6 digits, the int 2 through num (→ 2.0), a text kept as it is
    values = {"a": 1 / 3, "n": 2, "s": "text"}
    rels = [("a < 1", lambda v: v["a"] < 1), ("n > 5", lambda v: v["n"] > 5), ("s is text", lambda v: v["s"] == "text")]
    r = checkers.check_relations(values, rels)
    assert r.verdict == "refuted"
    assert r.evidence == {
        "values": {"a": 0.333333, "n": 2.0, "s": "text"},
        "relations": ["a < 1", "n > 5", "s is text"],
        "failed": ["n > 5"],
    }
    r = checkers.check_relations(values, [rels[0], rels[2]])
    assert r.verdict == "holds-numerically"
    assert r.evidence == {"values": {"a": 0.333333, "n": 2.0, "s": "text"}, "relations": ["a < 1", "s is text"]}
    with pytest.raises(ValueError, match=r"^check_relations: no relations \(a verdict needs at least one\)$"):
        checkers.check_relations(values, [])


COMBINE = [
    # (verdicts of the parts) -> combined verdict: refuted wins, proved only when all are, then inconclusive
    (["proved", "proved"], "proved"),
    (["proved", "refuted", "inconclusive"], "refuted"),
    (["proved", "inconclusive", "holds-numerically"], "inconclusive"),
    (["proved", "holds-numerically"], "holds-numerically"),
    (["holds-numerically"], "holds-numerically"),
]


@pytest.mark.parametrize(("verdicts", "expected"), COMBINE)
def test_combine_whole_evidence(verdicts, expected):
    parts = {f"p{i}": Result(v, {"i": i}, {"x": float(i)} if v == "refuted" else None) for i, v in enumerate(verdicts)}
    r = checkers.combine(parts)
    assert r.verdict == expected
    # each part's evidence under its name with its verdict first, nothing else
    assert r.evidence == {f"p{i}": {"verdict": v, "i": i} for i, v in enumerate(verdicts)}
    refuted = [i for i, v in enumerate(verdicts) if v == "refuted"]
    assert r.counterexample == ({"x": float(refuted[0])} if refuted else None)


def test_combine_takes_the_first_refuted_part_with_a_point():
    # the first refuted part has no point (refuted by a box): the counterexample is the next refuted one's point
    parts = {
        "a": Result("refuted", {}, None),
        "b": Result("refuted", {}, {"x": 2.0}),
        "c": Result("refuted", {}, {"x": 3.0}),
    }
    assert checkers.combine(parts).counterexample == {"x": 2.0}
    with pytest.raises(ValueError, match=r"^combine: no sub-checks \(a verdict needs at least one\)$"):
        checkers.combine({})


@pytest.mark.parametrize(
    ("x", "digits", "shown"),
    # num: 6 significant digits by default; None stays None; non-finite as its text
    [
        (1 / 3, 6, 0.333333),
        (123456789.0, 6, 123457000.0),
        (2 / 3, 3, 0.667),
        (None, 6, None),
        (math.inf, 6, "inf"),
        (-math.inf, 6, "-inf"),
        (math.nan, 6, "nan"),
        (5, 6, 5.0),
    ],
)
def test_num(x, digits, shown):
    assert checkers.num(x, digits) == shown or (shown is None and checkers.num(x, digits) is None)
    assert type(checkers.num(x, digits)) is type(shown)


def test_result_refuses_an_unknown_verdict():
    with pytest.raises(ValueError, match=r"^verdict must be one of .*, got 'maybe'$"):
        Result("maybe")
