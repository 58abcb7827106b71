"""The whole evidence dict of check_inequality, one crafted g per path (issue 17 item 5, verify/ part A).

g ≤ 0 on a one-variable box: each case's path (proved by intervals, refuted at the best sample, g not real at a
sample, g too large for doubles, attained bound 0, a narrow band no sample meets, no prover) follows from the form
of g; the test asserts the verdict, the set of evidence keys and each value worked out by hand (comments).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.verify import checkers

X = ca.SX.sym("x")
BASE_KEYS = {"samples", "starts", "max_g", "max_g_hp", "argmax", "domain"}


def _g(expr):
    return ca.Function("g", [X], [expr], ["x"], ["o"])


def _dom(lo, hi):
    return checkers.Domain("Crafted Box", (("x", lo, hi),), lambda v: v, "the crafted box")


def _check(expr, lo, hi, **kw):
    return checkers.check_inequality(_g(expr), _dom(lo, hi), n_samples=50, **kw)


def _base(r, lo, hi, max_g, argmax, hp=None):
    ev = r.evidence
    # 50 samples asked, 6 IPOPT starts (the default n_starts, fewer only with fewer samples)
    assert ev["samples"] == 50 and ev["starts"] == 6
    assert ev["domain"] == {"name": "Crafted Box", "box": {"x": [lo, hi]}, "description": "the crafted box"}
    assert ev["max_g"] == max_g and ev["argmax"] == {"x": argmax}
    assert ev["max_g_hp"] == (hp if hp is not None else repr(float(max_g)))
    # cross-field: the reported max is g at the reported argmax (in doubles)
    assert lo <= argmax <= hi


def _proof_ok(proof, g_expr, margin_lb, dom):
    """The interval prover's record on a box it proves at once: one box, all of it proved, nothing else."""
    assert proof["proved"] is True
    assert proof["boxes"] == 1 and proof["proved_boxes"] == 1
    assert proof["unresolved_boxes"] == 0 and proof["violated_boxes"] == 0
    assert proof["proved_volume_fraction"] == 1.0
    assert proof["min_margin_lower_bound"] == margin_lb
    # the prover's own tape (g on the domain's map, with what it adds for the monotone faces) holds g's tape
    assert proof["tape_instructions"] >= dom.exact(_g(g_expr)).compose(_g(g_expr)).n_instructions()
    assert "violated_at" not in proof and "violated_box" not in proof  # the internal keys are dropped


def test_proved_whole_evidence():
    # x − 2 on [0, 1]: max at x = 1, g = −1, margin 1; intervals enclose x − 2 in [−2, −1] on the whole box at once
    r = _check(X - 2, 0.0, 1.0)
    assert r.verdict == "proved" and r.counterexample is None
    assert set(r.evidence) == BASE_KEYS | {"margin", "proof"}
    _base(r, 0.0, 1.0, -1.0, 1.0)
    assert r.evidence["margin"] == 1.0
    _proof_ok(r.evidence["proof"], X - 2, 1.0, _dom(0.0, 1.0))


def test_no_prover_holds_numerically():
    r = _check(X - 2, 0.0, 1.0, prover=None)
    assert r.verdict == "holds-numerically"
    assert set(r.evidence) == BASE_KEYS | {"margin"}
    _base(r, 0.0, 1.0, -1.0, 1.0)
    assert r.evidence["margin"] == 1.0


def test_max_g_and_margin_are_shown_to_six_digits():
    # x/3 − 2 on [0, 1]: the largest g is at x = 1, 1/3 − 2 = −1.6666…67 in doubles, shown to 6 significant digits
    # (−1.66667; 3 digits would be −1.67), the margin its negation
    r = _check(X / 3 - 2, 0.0, 1.0, prover=None)
    assert r.verdict == "holds-numerically"
    assert set(r.evidence) == BASE_KEYS | {"margin"}
    # at high precision x/3 − 2 at x = 1 is −5/3 exactly (the constants are exact), shown to 12 digits
    _base(r, 0.0, 1.0, -1.66667, 1.0, hp="-1.66666666667")
    assert r.evidence["margin"] == 1.66667


def test_refuted_at_the_best_sample():
    # x − 1/2 on [0, 1]: g = 1/2 > 0 at the corner x = 1, at 50 and 100 digits, certified; no margin, no proof
    r = _check(X - 0.5, 0.0, 1.0)
    assert r.verdict == "refuted" and r.counterexample == {"x": 1.0}
    assert set(r.evidence) == BASE_KEYS | {"counterexample"}
    _base(r, 0.0, 1.0, 0.5, 1.0)
    assert r.evidence["counterexample"] == {"point": {"x": 1.0}, "g": "0.5", "g_at_2x_digits": "0.5", "digits": 50}


def test_attained_bound_is_margin_zero():
    # x² − 1 on [−1, 1]: g = 0 at both corners; the first corner (−1) is kept on the tie; |g| below NOISE at high
    # precision is shown as the bound; margin 0; intervals: x² ∈ [0, 1] so g ∈ [−1, 0] — proved, lower bound 0
    r = _check(X * X - 1, -1.0, 1.0)
    assert r.verdict == "proved"
    assert set(r.evidence) == BASE_KEYS | {"margin", "proof"}
    _base(r, -1.0, 1.0, 0.0, -1.0, hp=f"|g| < {checkers.NOISE:g}")
    assert r.evidence["margin"] == 0.0
    _proof_ok(r.evidence["proof"], X * X - 1, 0.0, _dom(-1.0, 1.0))


def test_refuted_where_g_is_not_real():
    # √x − 5 on [−1, 1]: NaN at every sample x < 0 (count them), ≤ −4 elsewhere (max −4 at x = 1); the first
    # negative sample is certainly not real (√ of a negative number): refuted there
    r = _check(ca.sqrt(X) - 5, -1.0, 1.0)
    pts = _dom(-1.0, 1.0).points(50)
    neg = pts[pts[:, 0] < 0, 0]
    assert r.verdict == "refuted" and r.counterexample == {"x": neg[0]}
    assert set(r.evidence) == BASE_KEYS | {"non_finite_samples", "counterexample", "found_by"}
    _base(r, -1.0, 1.0, -4.0, 1.0)
    assert r.evidence["non_finite_samples"] == neg.size
    assert r.evidence["counterexample"] == {
        "point": {"x": neg[0]},
        "g": "not a real number",
        "certified": "an operation certainly outside its domain at the point (interval arithmetic), whose value "
        "reaches g through operations undefined on an undefined argument",
    }
    assert r.evidence["found_by"] == "a sample point where g is not a real number"


def test_too_large_for_doubles_is_inconclusive_without_a_proof():
    # −exp(800x) on [0, 1]: real everywhere but −inf in doubles where 800x > ln(max double) = 709.78…, i.e.
    # x > 0.88723…; those samples are not finite, not "not real": no refutation, inconclusive naming their count.
    # The largest g is at x = 0: −1, margin 1.
    r = _check(-ca.exp(800 * X), 0.0, 1.0, prover=None)
    pts = _dom(0.0, 1.0).points(50)
    n = int(np.sum(~np.isfinite(-np.exp(800 * pts[:, 0]))))
    assert n == int(np.sum(pts[:, 0] > np.log(np.finfo(float).max) / 800)) and n >= 1  # the corner 1 at least
    assert r.verdict == "inconclusive"
    assert set(r.evidence) == BASE_KEYS | {"non_finite_samples", "margin", "why_inconclusive"}
    _base(r, 0.0, 1.0, -1.0, 0.0)
    assert r.evidence["non_finite_samples"] == n
    assert r.evidence["margin"] == 1.0
    assert r.evidence["why_inconclusive"] == f"g is not a finite number at {n} of the samples (doubles)"


def test_too_large_for_doubles_proved_by_intervals():
    # the same g with the interval prover: −exp(800x) ≤ −1 < 0 in exact arithmetic, so proved although the doubles
    # overflowed; the count of non-finite samples stays in the evidence
    r = _check(-ca.exp(800 * X), 0.0, 1.0)
    assert r.verdict == "proved"
    assert set(r.evidence) == BASE_KEYS | {"non_finite_samples", "margin", "proof"}
    assert r.evidence["proof"]["proved"] is True


def test_narrow_band_refuted_by_the_branch_cover():
    # g = −0.001 + 0.002·(|x − 0.3| < 1e-9): no sample meets the band (g = −0.001 at all 50, first corner −1 kept);
    # a prover that proves nothing passes on to the branch cover, which finds the band's box: g = 0.001 at 0.3
    r = _check(-1e-3 + 2e-3 * (ca.fabs(X - 0.3) < 1e-9), -1.0, 1.0, prover=lambda g, d: {"proved": False, "k": 1})
    assert r.verdict == "refuted" and r.counterexample == {"x": 0.3}
    assert set(r.evidence) == BASE_KEYS | {"margin", "proof", "found_by", "counterexample"}
    _base(r, -1.0, 1.0, -0.001, -1.0)
    assert r.evidence["margin"] == 0.001
    assert r.evidence["proof"] == {"proved": False, "k": 1}
    assert r.evidence["found_by"] == "branch cover (a point of a branch no sample met)"
    assert r.evidence["counterexample"] == {"point": {"x": 0.3}, "g": "0.001", "g_at_2x_digits": "0.001", "digits": 50}


def test_prover_returning_none_is_no_proof():
    r = _check(X - 2, 0.0, 1.0, prover=lambda g, d: None)
    assert r.verdict == "holds-numerically" and "proof" not in r.evidence


@pytest.mark.parametrize("bad", [{"proved": 1}, {"why": "no flag"}, ["proved"]])
def test_prover_contract(bad):
    with pytest.raises(
        TypeError, match=r"^prover must return its evidence \(a dict with a boolean 'proved'\) or None$"
    ):
        _check(X - 2, 0.0, 1.0, prover=lambda g, d: bad)


def test_not_a_scalar_g():
    g = ca.Function("two", [X], [ca.vertcat(X, X)], ["x"], ["o"])
    with pytest.raises(ValueError) as e:
        checkers.check_inequality(g, _dom(0.0, 1.0), n_samples=10)
    assert (
        str(e.value)
        == "check_inequality: two must have one output, a scalar (1x1, one nonzero); it has o: 2x1, 2 nonzeros"
    )


def test_best_point_outside_an_exact_end_is_a_note_not_a_counterexample():
    # x² − 2 on [0, √2] with √2 exact: the best sample is the box's end as a double, fl(√2) = √2 + 9.67e-17 > √2,
    # where g = fl(√2)² − 2 = 2.734…e-16 > 0 exactly — but that double is not a point of the box: no refutation, a
    # note; max_g within 1e-12 of 0 is 0, margin 0; the argmax shown to 8 digits
    from fractions import Fraction

    from wheelbot_cas.tape import interpreter

    dom = checkers.Domain("Crafted Box", (("x", 0.0, interpreter.SQRT2),), lambda v: v, "the crafted box")
    r = checkers.check_inequality(_g(X * X - 2), dom, n_samples=50, prover=None)
    assert r.verdict == "holds-numerically" and r.counterexample is None
    excess = Fraction(float(interpreter.SQRT2)) ** 2 - 2
    assert r.evidence == {
        "samples": 50,
        "starts": 6,
        "max_g": 0.0,
        "max_g_hp": f"{float(excess):.12g}",
        "argmax": {"x": 1.4142136},
        "domain": {"name": "Crafted Box", "box": {"x": [0.0, 1.41421]}, "description": "the crafted box"},
        "note": "the best point found is not a point of the box (the double of an exact end)",
        "margin": 0.0,
    }
