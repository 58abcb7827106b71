"""verify/mutation.py's transcription judge, outcome by outcome, on toy checks built here (issue 17 item 5).

Every outcome of :data:`mutation.OUTCOMES` is reached by a crafted check and mutant: the expectation follows
from the toy's algebra (worked out in each test), and for the outcomes that need a verdict a checker cannot
reach on a toy ("holds-numerically" of an identity, "inconclusive") the checkers are replaced by stubs that say
what the test decides (:class:`mutation.Checkers`), so the judge's table of verdicts is tested whole, including
"corrects" (seed 4's survivor: the judge never saying it). The screen's path (the claims' own checkers) is run
on real toys: a few milliseconds each.
"""

from __future__ import annotations

import casadi as ca
import pytest

from wheelbot_cas.verify import checkers, mutation

X = ca.SX.sym("x")
DOM = checkers.Domain("toy", (("x", 1.0, 2.0),), lambda v: v, "x ∈ [1, 2]")


def _f(name, expr):
    return ca.Function(name, [X], [expr], ["x"], ["out"])


def _check(kind, printed, derived=None, options=None):
    return mutation.Check("toy", 0, kind, printed, derived, DOM, options or {})


def _mutant(expr, name="m"):
    return mutation.Mutant("twice", "instruction 1 (mul)", _f(name, expr))


def _stub(table):
    """An identity checker answering by the (lhs, rhs) Function names: ``table[(lhs, rhs)]``; the calls kept."""
    calls = []

    def identity(lhs, rhs, domain, **kw):
        calls.append((lhs.name(), rhs.name(), kw))
        return checkers.Result(table[(lhs.name(), rhs.name())], {})

    return identity, calls


# ---------------------------------------------------------------------------
# the screen's path (the claims' own checkers)
def test_a_wrong_mutant_of_a_true_identity_is_killed_by_the_screen():
    # printed x + x ≡ derived 2x; mutant 3x differs from both at every x of [1, 2]
    ch = _check("identity", _f("p", X + X), _f("d", 2 * X))
    assert mutation.judge(ch, _mutant(3 * X)) == ("killed", "refuted")
    s = mutation.screen(ch, _mutant(3 * X))
    assert set(s) == {"refuted_at", "differs_at"} and 1.0 <= s["refuted_at"]["x"] <= 2.0


def test_an_equivalent_mutant_is_equivalent_not_killed():
    # mutant 2x is the print x + x itself: the identity mutant ≡ print is proved
    ch = _check("identity", _f("p", X + X), _f("d", 2 * X))
    assert mutation.judge(ch, _mutant(2 * X)) == ("equivalent", "proved")


def test_a_mutant_equivalent_to_a_wrong_print_is_equivalent_with_the_prints_refutation():
    # printed 3x (wrong: derived 2x); mutant x + 2x is the print: refuted with it, but equivalent
    ch = _check("identity", _f("p", 3 * X), _f("d", 2 * X))
    assert mutation.judge(ch, _mutant(X + 2 * X)) == ("equivalent", "refuted")


def test_a_mutant_that_makes_a_wrong_print_right_is_true_when_proved():
    # printed 3x (wrong), mutant 2x = derived: the checker proves it; it differs from the print → "true"
    ch = _check("identity", _f("p", 3 * X), _f("d", 2 * X))
    assert mutation.judge(ch, _mutant(2 * X)) == ("true", "proved")


def test_an_inequality_mutant_still_true_is_true_and_needs_no_equivalence_check(monkeypatch):
    # printed g = x − 2 ≤ 0 on [1, 2]; mutant 2x − 4 ≤ 0 holds too (proved); it differs from the print at every
    # x < 2, certified by the screen, so the identity mutant ≡ print is never asked
    ch = _check("inequality", _f("p", X - 2))
    asked = []
    real = checkers.check_identity

    def counting(*a, **kw):
        asked.append(a[0].name())
        return real(*a, **kw)

    monkeypatch.setattr(checkers, "check_identity", counting)
    out = mutation.judge(ch, _mutant(2 * X - 4))
    assert out == ("true", "proved")
    assert asked == [], asked  # the screen's certificate of mutant ≠ print stands for the identity check


def test_an_inequality_mutant_violated_is_killed():
    # mutant x − 1 > 0 on (1, 2]: refuted at a certified point, and it differs from the print x − 2
    ch = _check("inequality", _f("p", X - 2))
    assert mutation.judge(ch, _mutant(X - 1)) == ("killed", "refuted")
    assert mutation.screen(ch, _mutant(X - 1))["refuted_at"]["x"] > 1.0


def test_an_inequality_mutant_equivalent_to_the_print():
    ch = _check("inequality", _f("p", X - 2))
    assert mutation.judge(ch, _mutant(-(2 - X))) == ("equivalent", "proved")


# ---------------------------------------------------------------------------
# the verdict table, with stub checkers (the judge's logic, verdict by verdict)
_TABLE = [
    # (mutant vs derived, mutant vs printed) -> outcome: the docstring's rules
    ("refuted", "refuted", ("killed", "refuted")),
    ("refuted", "proved", ("equivalent", "refuted")),
    ("proved", "refuted", ("true", "proved")),
    ("proved", "proved", ("equivalent", "proved")),
    ("holds-numerically", "refuted", ("corrects", "holds-numerically")),
    ("holds-numerically", "proved", ("equivalent", "holds-numerically")),
    ("holds-numerically", "inconclusive", ("survived", "holds-numerically")),
    ("holds-numerically", "holds-numerically", ("survived", "holds-numerically")),
    ("inconclusive", "refuted", ("survived", "inconclusive")),
    ("inconclusive", "proved", ("equivalent", "inconclusive")),
    ("inconclusive", "inconclusive", ("survived", "inconclusive")),
]


@pytest.mark.parametrize(("vs_derived", "vs_printed", "want"), _TABLE)
def test_identity_outcome_for_each_pair_of_verdicts(vs_derived, vs_printed, want):
    identity, calls = _stub({("m", "d"): vs_derived, ("m", "p"): vs_printed})
    ch = _check("identity", _f("p", 3 * X), _f("d", 2 * X), {"n_points": 7})
    assert mutation.judge(ch, _mutant(5 * X), mutation.Checkers(identity=identity)) == want
    # the claim's keywords go to the claim's check, not to the equivalence check
    assert calls[0] == ("m", "d", {"n_points": 7})
    assert all(c[2] == {} for c in calls[1:])
    assert [c[:2] for c in calls] == [("m", "d"), ("m", "p")]


_INEQ = [
    ("refuted", "refuted", ("killed", "refuted")),
    ("refuted", "proved", ("equivalent", "refuted")),
    ("proved", "refuted", ("true", "proved")),
    ("proved", "proved", ("equivalent", "proved")),
    ("holds-numerically", "refuted", ("survived", "holds-numerically")),  # "corrects" is only an identity's
    ("holds-numerically", "proved", ("equivalent", "holds-numerically")),
    ("inconclusive", "refuted", ("survived", "inconclusive")),
]


@pytest.mark.parametrize(("verdict", "vs_printed", "want"), _INEQ)
def test_inequality_outcome_for_each_pair_of_verdicts(verdict, vs_printed, want):
    identity, calls = _stub({("m", "p"): vs_printed})
    seen = []

    def inequality(g, domain, **kw):
        seen.append((g.name(), domain.name, kw))
        return checkers.Result(verdict, {})

    ch = _check("inequality", _f("p", X - 2), None, {"n_samples": 9})
    by = mutation.Checkers(identity=identity, inequality=inequality)
    assert mutation.judge(ch, _mutant(X - 3), by) == want
    assert seen == [("m", "toy", {"n_samples": 9})]
    assert [c[:2] for c in calls] == [("m", "p")]


def test_a_stub_judge_never_uses_the_screen(monkeypatch):
    """With a test's own checkers the screen is skipped (it would certify with the claims' arithmetic)."""
    monkeypatch.setattr(mutation, "_screen", lambda *a: pytest.fail("screen called"))
    identity, _ = _stub({("m", "d"): "refuted", ("m", "p"): "refuted"})
    ch = _check("identity", _f("p", 3 * X), _f("d", 2 * X))
    assert mutation.judge(ch, _mutant(5 * X), mutation.Checkers(identity=identity)) == ("killed", "refuted")


def test_judged_row_has_every_key_and_the_judges_outcome():
    identity, _ = _stub({("m", "d"): "holds-numerically", ("m", "p"): "refuted"})
    ch = mutation.Check("eqX", 3, "identity", _f("p", 3 * X), _f("d", 2 * X), DOM, {}, "lemma")
    row = mutation.judged_row(ch, _mutant(5 * X), mutation.Checkers(identity=identity))
    assert row == {
        "check": "eqX#3",
        "claim": "eqX",
        "kind": "identity",
        "origin": "lemma",
        "operator": "twice",
        "site": "instruction 1 (mul)",
        "outcome": "corrects",
        "verdict": "holds-numerically",
    }


def test_judged_row_screen_only_is_killed_or_left():
    ch = _check("identity", _f("p", X + X), _f("d", 2 * X))
    killed = mutation.judged_row(ch, _mutant(3 * X), screen_only=True)
    left = mutation.judged_row(ch, _mutant(2 * X), screen_only=True)
    assert (killed["outcome"], killed["verdict"]) == ("killed", "refuted")
    assert (left["outcome"], left["verdict"]) == ("left", "not refuted by the screen")


def _row(claim, kind, operator, outcome, origin="printed"):
    return {
        "check": f"{claim}#0",
        "claim": claim,
        "kind": kind,
        "origin": origin,
        "operator": operator,
        "site": "s",
        "outcome": outcome,
        "verdict": "v",
    }


def test_tally_counts_every_outcome_where_it_belongs():
    rows = [
        _row("a", "identity", "neg", "killed"),
        _row("a", "identity", "twice", "corrects"),
        _row("a", "inequality", "neg", "survived", "lemma"),
        _row("b", "identity", "swap", "equivalent"),
        _row("b", "identity", "power", "true"),
        _row("b", "identity", "neg", "killed", "lemma"),
        _row("b", "inequality", "twice", "left"),
    ]
    t = mutation.tally(rows, "sample 7 seed 1")
    assert t["mutants"] == 7 and t["mode"] == "sample 7 seed 1"
    total = t["total"]
    assert {k: total[k] for k in mutation.OUTCOMES} == {
        "killed": 2,
        "survived": 1,
        "equivalent": 1,
        "true": 1,
        "corrects": 1,
        "left": 1,
    }
    assert total["score"] == 2 / 4  # killed / (killed + survived + left)
    assert t["per_claim"]["a"]["corrects"] == 1 and t["per_claim"]["b"]["left"] == 1
    assert t["per_kind"]["inequality"]["survived"] == 1 and t["per_kind"]["identity"]["killed"] == 2
    assert t["per_operator"]["neg"]["killed"] == 2 and t["per_operator"]["swap"]["equivalent"] == 1
    assert t["per_origin"]["lemma"]["killed"] == 1 and t["per_origin"]["lemma"]["survived"] == 1
    assert [r["check"] for r in t["lists"]["corrects"]] == ["a#0"]
    assert set(t["lists"]) == {"equivalent", "true", "corrects", "survived", "left"}
    assert set(t["lists"]["survived"][0]) == {"check", "kind", "origin", "operator", "site", "verdict"}
    # the sample's Wilson interval: killed 2 of killed + survived = 3
    lo, hi = mutation.wilson(2, 3)
    assert total["wilson95"] == [round(lo, 4), round(hi, 4)]
    assert mutation.tally(rows, "subset")["total"].get("wilson95") is None
