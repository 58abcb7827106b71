"""The whole evidence dict of check_identity, one crafted statement per path (issue 17 item 5, verify/ part A).

Each case is a one-variable identity built here whose path through check_identity is known from its form: the
test asserts the verdict, the *set* of evidence keys (nothing missing, nothing extra) and every value that follows
from the input by hand (the working is in the comments). Values that are not hand-derivable (the number of boxes a
bisection needed) are checked by their defining property instead. Nothing is copied from a committed output.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.verify import checkers

X = ca.SX.sym("x")
DIGITS = 50  # check_identity's default dps
CERTIFIED = "lhs and rhs enclosures disjoint at the point (interval arithmetic)"
UNDEFINED_CERTIFIED = (
    "one side not a real number at the point (an operation certainly outside its domain, interval arithmetic), the"
    " other a finite real number"
)
CEX_KEYS = {"point", "lhs", "rhs", "rel_error", "digits", "certified"}
#: the branch cover's record (the proof's stage adds uncovered_volume_fraction)
COVER_KEYS = {
    "branch_operations",
    "boxes",
    "signatures_decided",
    "undecided_boxes",
    "undecided_volume_fraction",
    "complete",
}


def _f(expr, name):
    return ca.Function(name, [X], [expr], ["x"], ["o"])


def _dom(lo, hi):
    return checkers.Domain("Crafted Box", (("x", lo, hi),), lambda v: v, f"x in [{lo}, {hi}]")


def _domain_ev(lo, hi):
    return {"name": "Crafted Box", "box": {"x": [lo, hi]}, "description": f"x in [{lo}, {hi}]"}


def _check(lhs, rhs, lo, hi, **kw):
    return checkers.check_identity(_f(lhs, "L"), _f(rhs, "R"), _dom(lo, hi), n_points=50, **kw)


def _base(lo, hi):
    # every evidence starts with the sampling: 50 points, the digits, the domain as given
    return {"points": 50, "digits": DIGITS, "domain": _domain_ev(lo, hi)}


def _assert_cex(cex, point, lhs, rhs, rel_error):
    assert set(cex) == CEX_KEYS
    assert cex["point"] == point
    assert [float(v) for v in cex["lhs"]] == pytest.approx(lhs, rel=1e-15)
    assert [float(v) for v in cex["rhs"]] == pytest.approx(rhs, rel=1e-15)
    assert cex["rel_error"] == rel_error
    assert cex["digits"] == [DIGITS, 2 * DIGITS]
    assert cex["certified"] == CERTIFIED


def _consistent(r):
    """Cross-field invariants of any record: a counterexample point iff refuted by a point, shown in the evidence."""
    if r.counterexample is not None:
        assert r.verdict == "refuted"
        assert r.evidence["counterexample"]["point"] == r.counterexample
    if r.verdict in ("proved", "holds-numerically", "inconclusive"):
        assert "counterexample" not in r.evidence and r.counterexample is None
    if r.verdict == "proved":
        assert r.evidence["symbolic"].startswith("difference reduced to 0 by sympy on every branch (")


def test_proved_without_branches():
    # x + x ≡ 2x: no branch operation; the two sides are the same numbers (max error below NOISE), one group
    r = _check(X + X, 2 * X, 0.0, 1.0)
    assert r.verdict == "proved"
    assert r.evidence == _base(0.0, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 1,
        "symbolic": "difference reduced to 0 by sympy on every branch (identical)",
    }
    _consistent(r)


def test_refuted_by_the_double_screen():
    # x/|x| (NaN at x = 0, 1 elsewhere) against 1.00123 on [0, 1]: every finite point mismatches by
    # 0.00123/1.00123 = 1.228489…e-3 (3 digits: 0.00123, not 4: 0.001228) > 1e-6, and x = 0 (a corner) is non-finite
    # on one side
    # (infinite error): 50 of 50 mismatching. The worst five: x = 0 first (infinite, no refutation there: lhs NaN),
    # then finite ties; the refutation at a finite point shows lhs 1, rhs 1.00123.
    # (A sample with one side non-finite must not spoil the screen: seed-4 survivor check_identity 41 made the
    # scale NaN, every double error NaN, and this refutation came from the later stage with other evidence keys.)
    r = _check(X / ca.fabs(X), ca.SX(1.00123), 0.0, 1.0)
    assert r.verdict == "refuted"
    ev = r.evidence
    assert set(ev) == set(_base(0, 1)) | {"screen", "mismatching_points", "max_rel_error_double", "counterexample"}
    assert {k: ev[k] for k in _base(0, 1)} == _base(0.0, 1.0)
    assert ev["screen"] == "double precision"
    assert ev["mismatching_points"] == 50
    assert ev["max_rel_error_double"] == 0.00123
    x = r.counterexample["x"]
    assert 0.0 < x <= 1.0  # not the undefined corner
    _assert_cex(ev["counterexample"], {"x": x}, [1.0], [1.00123], 0.00123)
    _consistent(r)


def test_refuted_by_the_double_screen_on_a_few_points():
    # fmax(x, 0) against fmax(x, 0) + 0.001·(x < −0.99) on [−1, 1]: only samples with x < −0.99 mismatch; there
    # lhs = 0, rhs = 0.001, relative error 1. Count them in the domain's own sample points.
    r = _check(ca.fmax(X, 0), ca.fmax(X, 0) + 1e-3 * (X < -0.99), -1.0, 1.0)
    pts = _dom(-1.0, 1.0).points(50)
    n = int(np.sum(pts[:, 0] < -0.99))
    assert n >= 1  # the corner −1 at least
    assert r.verdict == "refuted"
    assert r.evidence == _base(-1.0, 1.0) | {
        "screen": "double precision",
        "mismatching_points": n,
        "max_rel_error_double": 1.0,
        "counterexample": r.evidence["counterexample"],
    }
    x = r.counterexample["x"]
    assert -1.0 <= x < -0.99
    _assert_cex(r.evidence["counterexample"], {"x": x}, [0.0], [0.001], 1.0)
    _consistent(r)


def test_refuted_at_high_precision_below_the_double_screen():
    # x + 1e-9 against x on [1, 2]: relative error 1e-9/(x + 1e-9) ≤ 1e-9 < 1e-6 (no double screen) but far above the
    # noise at 50 digits; the worst point is x = 1 (the corner), error 1e-9/(1 + 1e-9) → 3 digits 1e-09
    r = _check(X + 1e-9, X, 1.0, 2.0)
    assert r.verdict == "refuted" and r.counterexample == {"x": 1.0}
    ev = r.evidence
    assert set(ev) == set(_base(1, 2)) | {"max_rel_error", "counterexample"}
    assert ev["max_rel_error"] == 1e-09
    _assert_cex(ev["counterexample"], {"x": 1.0}, [1.0 + 1e-9], [1.0], 1e-09)
    _consistent(r)


def test_refuted_where_one_side_is_undefined():
    # √x against √|x| on [−1, 1]: where x < 0 the left side is NaN, the right one finite; where x ≥ 0 they agree.
    # non_finite_points = the samples with x < 0; the first of them (stable order of the points) refutes.
    r = _check(ca.sqrt(X), ca.sqrt(ca.fabs(X)), -1.0, 1.0)
    pts = _dom(-1.0, 1.0).points(50)
    neg = pts[pts[:, 0] < 0, 0]
    assert r.verdict == "refuted"
    ev = r.evidence
    assert set(ev) == set(_base(-1, 1)) | {"max_rel_error", "non_finite_points", "counterexample", "found_by"}
    assert ev["max_rel_error"] == f"< {checkers.NOISE:g}"
    assert ev["non_finite_points"] == neg.size
    assert ev["found_by"] == "a sample point where one side is undefined and the other defined"
    cex = ev["counterexample"]
    assert set(cex) == {"point", "lhs", "rhs", "nonzero", "digits", "certified"}
    x = r.counterexample["x"]
    assert x == neg[0] and cex["point"] == {"x": x}
    assert cex["lhs"] == ["nan"] and float(cex["rhs"][0]) == pytest.approx(np.sqrt(-x), rel=1e-15)
    assert cex["nonzero"] == 0  # the first (only) output
    assert cex["digits"] == [2 * DIGITS]
    assert cex["certified"] == UNDEFINED_CERTIFIED


def test_inconclusive_where_both_sides_are_undefined():
    # log x against 2·log √x on [−1, 1]: both undefined (NaN, or −inf at 0) where x ≤ 0, equal elsewhere: no side is
    # defined where the other is not, so nothing refutes, and the non-finite samples make it inconclusive
    r = _check(ca.log(X), 2 * ca.log(ca.sqrt(X)), -1.0, 1.0)
    pts = _dom(-1.0, 1.0).points(50)
    assert r.verdict == "inconclusive" and r.counterexample is None
    n = int(np.sum(pts[:, 0] <= 0))
    assert r.evidence == _base(-1.0, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "non_finite_points": n,
        # the reason (session 18): both sides are non-finite together, so no point has only one side so
        "why_inconclusive": (
            f"{n} of the 50 sample points have a side that is not a finite number (0 of them only one side), and"
            " none is a certified counterexample: the symbolic proof is not tried"
        ),
    }


def test_holds_numerically_without_a_symbolic_proof():
    # symbolic=False, no branch operation: the interval search finds no box where x + x − 2x ≠ 0
    r = _check(X + X, 2 * X, 0.0, 1.0, symbolic=False)
    assert r.verdict == "holds-numerically"
    assert r.evidence == _base(0.0, 1.0) | {"max_rel_error": f"< {checkers.NOISE:g}"}


def _cover_ok(cover, n_ops, undecided):
    """The branch cover's record: the counts that follow from the input, and the bisection's own invariants."""
    assert set(cover) >= COVER_KEYS
    assert cover["branch_operations"] == n_ops
    assert cover["undecided_boxes"] == undecided
    assert cover["boxes"] % 2 == 1  # a bisection tree: every split adds two boxes to the root
    assert cover["complete"] is True
    assert (cover["undecided_volume_fraction"] == 0.0) == (undecided == 0)
    assert 0.0 <= cover["undecided_volume_fraction"] < 1e-12  # only a box at the width floor is left


FMAX = (ca.fmax(X, 0), (X + ca.fabs(X)) / 2)


def test_proved_through_the_branch_cover():
    # fmax(x, 0) ≡ (x + |x|)/2 on [−1, 1]: two branch operations (fmax, fabs); the bisection decides x < 0 and x > 0
    # (2 signatures) and leaves the one box at 0 at its width floor (undecided). Each side's expressions reduce to
    # the same (identical); the two mixed combinations the undecided box might hold are contradictory (empty).
    r = _check(*FMAX, -1.0, 1.0)
    assert r.verdict == "proved"
    ev = r.evidence
    assert set(ev) == set(_base(-1, 1)) | {
        "max_rel_error",
        "branch_cover",
        "branch_groups",
        "empty_branches",
        "symbolic",
    }
    assert set(ev["branch_cover"]) == COVER_KEYS | {"uncovered_volume_fraction"}
    _cover_ok(ev["branch_cover"], 2, 1)
    assert ev["branch_cover"]["signatures_decided"] == 2
    assert ev["branch_cover"]["uncovered_volume_fraction"] == 0.0
    assert ev["branch_groups"] == 2 and ev["empty_branches"] == 2
    assert ev["symbolic"] == "difference reduced to 0 by sympy on every branch (identical)"
    _consistent(r)


def test_branch_groups_above_max_groups():
    # the same pair with max_groups=1: 2 non-empty groups > 1, so not tried; the interval search finds nothing
    r = _check(*FMAX, -1.0, 1.0, max_groups=1)
    assert r.verdict == "holds-numerically"
    assert set(r.evidence) == set(_base(-1, 1)) | {"max_rel_error", "branch_cover", "branch_groups", "symbolic"}
    assert r.evidence["branch_groups"] == 2
    assert r.evidence["symbolic"] == "not tried: 2 non-empty branch signatures on the domain (> 1)"
    _cover_ok(r.evidence["branch_cover"], 2, 1)


def test_symbolic_off_keeps_the_cover_only():
    # symbolic=False: the cover runs (its record without the uncovered fraction, set only by the proof's stage)
    r = _check(*FMAX, -1.0, 1.0, symbolic=False)
    assert r.verdict == "holds-numerically"
    assert set(r.evidence) == set(_base(-1, 1)) | {"max_rel_error", "branch_cover"}
    assert "uncovered_volume_fraction" not in r.evidence["branch_cover"]
    _cover_ok(r.evidence["branch_cover"], 2, 1)


def test_cover_off_leaves_the_box_uncovered():
    # cover=False with branch operations: every branch found reduces, but nothing covers the box (uncovered = 1)
    r = _check(*FMAX, -1.0, 1.0, cover=False)
    assert r.verdict == "holds-numerically"
    assert r.evidence == _base(-1.0, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 2,  # the samples meet x < 0 and x > 0
        "symbolic": "every branch found reduces to 0, but part of the box is not covered by the branch analysis",
    }


# a narrow band |x − 0.3| < 1e-9 no sample meets (the 50 points are corners, centres and random doubles)
NARROW = (X, X + 1e-3 * (ca.fabs(X - 0.3) < 1e-9))
NARROW_CEX = {"x": 0.3}
# at 0.3: lhs 0.3, rhs 0.301, relative error 0.001/0.301 = 3.3222…e-3 → 0.00332


def test_narrow_band_refuted_by_the_branch_cover():
    r = _check(*NARROW, -1.0, 1.0)
    assert r.verdict == "refuted" and r.counterexample == NARROW_CEX
    ev = r.evidence
    assert set(ev) == set(_base(-1, 1)) | {"max_rel_error", "branch_cover", "found_by", "counterexample"}
    assert ev["max_rel_error"] == f"< {checkers.NOISE:g}"  # the samples all agree
    assert ev["found_by"] == "branch cover (centre of a box where interval arithmetic decides every branch)"
    # fabs and < are the two branch operations; the band is decided, nothing left undecided
    _cover_ok(ev["branch_cover"], 2, 0)
    assert 2 <= ev["branch_cover"]["signatures_decided"] <= 4  # of the 2 × 2 sign combinations
    _assert_cex(ev["counterexample"], NARROW_CEX, [0.3], [0.301], 0.00332)


@pytest.mark.parametrize("symbolic", [True, False])
def test_narrow_band_refuted_by_the_interval_search(symbolic):
    # no cover: the samples meet only the band's outside (proof reduces there, but the box is uncovered), so the
    # interval search for a sub-box with lhs − rhs away from 0 runs and finds the band: its centre 0.3 refutes.
    # (seed-4 survivor check_identity 430 skipped this search: the refutation was lost.)
    r = _check(*NARROW, -1.0, 1.0, cover=False, symbolic=symbolic)
    assert r.verdict == "refuted" and r.counterexample == NARROW_CEX
    expected_keys = set(_base(-1, 1)) | {"max_rel_error", "found_by", "counterexample"}
    if symbolic:
        expected_keys.add("branch_groups")
        # the samples meet (|x − 0.3| > 0, not less) on both sides of 0.3: two signatures
        assert r.evidence["branch_groups"] == 2
    assert set(r.evidence) == expected_keys
    assert r.evidence["found_by"] == "interval search: lhs − rhs enclosed away from 0 on a sub-box (its centre)"
    _assert_cex(r.evidence["counterexample"], NARROW_CEX, [0.3], [0.301], 0.00332)


def test_signature_limit(monkeypatch):
    # FMAX on [−1, 1] has 2 sampled/decided signatures + the undecided box's combinations of 2 operations; with
    # MAX_SIGNATURES = 1 every count above 1 is "not tried", the text naming the count and the limit
    monkeypatch.setattr(checkers, "MAX_SIGNATURES", 1)
    r = _check(*FMAX, -1.0, 1.0)
    assert r.verdict == "holds-numerically"
    assert set(r.evidence) == set(_base(-1, 1)) | {"max_rel_error", "branch_cover", "branch_groups", "symbolic"}
    n = r.evidence["branch_groups"]
    assert n >= 2
    assert r.evidence["symbolic"] == f"not tried: {n} branch signatures on the domain (> 1)"
    assert r.evidence["branch_cover"]["uncovered_volume_fraction"] == 0.0


def test_tape_limit_whole_evidence(monkeypatch):
    # the proof's tape limit one below the joint tape's size: not tried, and nothing else in the evidence
    dom = _dom(0.0, 1.0)
    n = checkers.joint(dom.compose(_f(X + X, "L")), dom.compose(_f(2 * X, "R"))).n_instructions()
    monkeypatch.setattr(checkers, "SYMBOLIC_MAX_TAPE", n - 1)
    r = _check(X + X, 2 * X, 0.0, 1.0)
    assert r.evidence == _base(0.0, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 1,
        "symbolic": f"not tried: the tape has {n} instructions (> {n - 1})",
    }


def test_atoms_limit_whole_evidence(monkeypatch):
    # x·(x + 1) against x² + x: sympy's difference x·(x + 1) − x² − x is not 0 before expanding (a few
    # operations); ATOMS_MAX_OPS = 0 refuses any group with an operation
    monkeypatch.setattr(checkers, "ATOMS_MAX_OPS", 0)
    checkers._is_zero.cache_clear()  # its cached results depend on the limits: none made under 0 may be served later
    try:
        r = _check(X * (X + 1), X * X + X, 0.0, 1.0)
    finally:
        checkers._is_zero.cache_clear()
    assert r.verdict == "holds-numerically"
    assert set(r.evidence) == set(_base(0, 1)) | {"max_rel_error", "branch_groups", "symbolic"}
    assert r.evidence["branch_groups"] == 1
    assert r.evidence["symbolic"].startswith("not tried: a branch group's difference has ")
    n = int(r.evidence["symbolic"].split(" has ")[1].split()[0])
    assert n > 0 and r.evidence["symbolic"] == f"not tried: a branch group's difference has {n} operations"


def test_atan2_sides_only_skip_the_cover():
    # atan2(x, 2) + atan2(x, 3) ≡ atan2(x, 3) + atan2(x, 2): the tape's only branch operations are the two atan2s'
    # sides of their cut (x's sign), which do not change the formula: one symbolic proof for all sides, one group,
    # and the cover's record says it was skipped and why (two operations)
    r = _check(ca.atan2(X, 2) + ca.atan2(X, 3), ca.atan2(X, 3) + ca.atan2(X, 2), -1.0, 1.0)
    assert r.verdict == "proved"
    assert r.evidence == _base(-1.0, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_cover": {"branch_operations": 2, "skipped": checkers.SIDES_ONLY},
        "branch_groups": 1,
        "symbolic": "difference reduced to 0 by sympy on every branch (identical)",
    }


def test_refuted_where_the_values_are_small_beside_the_largest():
    # 10³⁰x⁸ against 10³⁰x⁸ + 10⁻²⁴ on [0, 1]: S = 10³⁰, so the floor 10⁻¹²·S = 10¹⁸ hides the difference 10⁻²⁴
    # everywhere (relative 10⁻⁴², below the noise 10⁻⁴⁰ of 50 digits; max_rel_error shown as the NOISE bound); at
    # x = 0 (a corner) the values themselves are 0 and 10⁻²⁴: relative to the point's own values the error is 1,
    # stable at 100 digits and certified — the refutation relative to the point (mismatch(local=True))
    r = _check(1e30 * X**8, 1e30 * X**8 + 1e-24, 0.0, 1.0)
    assert r.verdict == "refuted" and r.counterexample == {"x": 0.0}
    assert set(r.evidence) == set(_base(0, 1)) | {"max_rel_error", "counterexample"}
    assert r.evidence["max_rel_error"] == f"< {checkers.NOISE:g}"
    _assert_cex(r.evidence["counterexample"], {"x": 0.0}, [0.0], [1e-24], 1.0)


def test_a_difference_sympy_cannot_reduce_holds_numerically():
    # atan(tan x) against x on [0, 1]: equal (|x| < π/2) but sympy's fixed rewrites do not reduce atan(tan x) − x;
    # no branch operation, so the one combination (no outcomes, from the samples) goes to branch pinning, which has
    # no condition to settle it with: one sub-box (the whole box, nothing to bisect), not settled, the whole
    # volume undecided; the interval search finds no box away from 0
    r = _check(ca.atan(ca.tan(X)), X, 0.0, 1.0)
    assert r.verdict == "holds-numerically"
    detail = {
        "outcomes": "",
        "from": "sampled",
        "undecided_boxes": 0,
        "settled": False,
        "sub_boxes": 1,
        "empty": 0,
        "pinned": {},
        "undecided_volume_fraction": 1.0,
    }
    assert r.evidence == _base(0.0, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 1,
        "branch_pinning": {
            "combinations": 1,
            "settled": 0,
            "sub_boxes": 1,
            "undecided_volume_fraction": 1.0,
            "detail": [detail],
        },
        "symbolic": "sympy's fixed rewrites did not reduce the difference to 0",
    }


DEFINED = (
    "1 condition(s) where sympy's form (or an operation in real arithmetic) is undefined: each empty on the box"
    " (interval arithmetic) or proved on its own slice"
)


def test_proved_where_sympys_form_is_defined_on_the_whole_box():
    # x²/x against x on [1/2, 1]: sympy cancels x²/x to x (identical), recording the one condition x = 0 where its
    # form is undefined; interval arithmetic shows x = 0 holds nowhere on [1/2, 1]: proved, and the evidence says so
    r = _check((X * X) / X, X, 0.5, 1.0)
    assert r.verdict == "proved"
    assert r.evidence == _base(0.5, 1.0) | {
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_groups": 1,
        "defined": DEFINED,
        "symbolic": "difference reduced to 0 by sympy on every branch (identical)",
    }


def test_refuted_at_the_one_sample_where_a_side_is_undefined():
    # the same on [−1, 1]: the centre x = 0 is a sample, where x²/x is 0/0 (NaN) and x is 0: the only non-finite
    # sample (the others are x ≠ 0), refuted there
    r = _check((X * X) / X, X, -1.0, 1.0)
    pts = _dom(-1.0, 1.0).points(50)
    assert int(np.sum(pts[:, 0] == 0)) == 1
    assert r.verdict == "refuted" and r.counterexample == {"x": 0.0}
    ev = r.evidence
    assert set(ev) == set(_base(-1, 1)) | {"max_rel_error", "non_finite_points", "counterexample", "found_by"}
    assert ev["non_finite_points"] == 1
    assert ev["counterexample"] == {
        "point": {"x": 0.0},
        "lhs": ["nan"],
        "rhs": ["0.0"],
        "nonzero": 0,
        "digits": [2 * DIGITS],
        "certified": UNDEFINED_CERTIFIED,
    }


#: an identity reduced to 0 only where sympy's form is defined, a condition left: the evidence keys past the sampling
UNDEFINED_IN_SYMPY_KEYS = {"max_rel_error", "branch_cover", "branch_groups", "undefined_in_sympy", "symbolic"}


def test_inconclusive_where_sympys_form_may_be_undefined():
    # atan2(x², x) on both sides (the right one with a second atan2 that adds 0): atan2's sides only, one symbolic
    # proof (identical); but sympy's atan2 is undefined at x² = x = 0, which lies in [−1, 1] and pins no linear
    # slice, and the tape's C value there (atan2(0, 0) = 0) agrees: no counterexample, inconclusive, the one condition
    # named
    a = ca.atan2(X * X, X)
    r = _check(a, ca.atan2(X, 1) * 0 + a, -1.0, 1.0)
    assert r.verdict == "inconclusive"
    ev = r.evidence
    assert set(ev) == set(_base(-1, 1)) | UNDEFINED_IN_SYMPY_KEYS
    assert ev["branch_cover"] == {"branch_operations": 1, "skipped": checkers.SIDES_ONLY}
    assert ev["branch_groups"] == 1
    (cond,) = ev["undefined_in_sympy"]
    assert "x in [0, 0]" in cond  # x = 0, as an interval the expression must lie in
    assert ev["symbolic"] == (
        "difference reduced to 0 by sympy (identical) only where sympy's form is defined: 1 condition(s) where it is"
        " undefined (the tape may be defined there) not shown empty on the box"
    )


def test_inconclusive_after_the_branch_by_branch_proof_names_its_method():
    # the same undefined condition of atan2(x², x) (x² = x = 0, inside [−1, 1], no linear slice), now past the
    # branch cover (the fmax makes the sides-only shortcut inapplicable): each branch's difference 2·max(x, 0) −
    # max(x, 0) − max(x, 0) + sin²x + cos²x − 1 reduces to 0 modulo sin² + cos² = 1, and the words name that method
    # (session 18's sample: a mutant that dropped it, "(None)", survived)
    a = ca.atan2(X * X, X)
    r = _check(
        a + 2 * ca.fmax(X, 0), a + ca.fmax(X, 0) + ca.fmax(X, 0) * 1.0 + ca.sin(X) ** 2 + ca.cos(X) ** 2 - 1, -1.0, 1.0
    )
    assert r.verdict == "inconclusive"
    ev = r.evidence
    assert set(ev) == set(_base(-1, 1)) | UNDEFINED_IN_SYMPY_KEYS
    assert ev["branch_cover"]["complete"] is True and "skipped" not in ev["branch_cover"]
    assert ev["symbolic"] == (
        "difference reduced to 0 by sympy (zero modulo sin² + cos² = 1 and (√A)² = A (polynomial reduction, Gröbner"
        " basis)) only where sympy's form is defined: 1 condition(s) where it is undefined (the tape may be defined"
        " there) not shown empty on the box"
    )
