"""Session 18 (issue 17): statements of check_identity / check_inequality no selected test reached (in-process
coverage of the mutmut selection); each test pins the verdict and the evidence of that path.

Ground truth is set up by each test itself (Python's exact double arithmetic and ``math``, Fractions, sympy), never
computed by the code under test.
"""

import math
from fractions import Fraction

import casadi as ca
import sympy

from wheelbot_cas.verify import checkers as C

x, y, z = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("z")
#: the 50-digit counterexamples are shown to 12 significant digits
PI_12 = "3.14159265359"


def _domain(*box):
    return C.Domain("d", tuple(box), lambda v: dict(v), "")


def _fn(name, args, e):
    return ca.Function(name, list(args), [e], [str(a) for a in args], ["o"])


# -- check_identity: finish()'s points on atan2's cut inside the box ------------------------------------------------
def test_identity_refuted_on_a_cut_line_inside_the_box_read_with_one_zero():
    """atan2(−(y − 0.3), x) ≡ −atan2(y − 0.3, x) on x ∈ [−1, 0.5], y ∈ [0, 1], without the branch cover.

    Ground truth: y − 0.3 is exactly 0 at the double y = 0.3 (Sterbenz), and −(+0) is −0: C gives
    atan2(−0, −0.25) = −π on both sides, the real reading atan2(0, −0.25) = π on the left and −π on the right: false
    on the segment y = 0.3, x < 0 only. No structured point has y = 0.3 (y ∈ {0, 0.5, 1}) and no random sample does:
    every sample agrees (max error below NOISE). Without the cover, sympy does not reduce the difference (it is 2π on
    the cut), search() finds no sub-box enclosed away from 0 (the cut is a line), and finish() reads the samples on
    atan2's side of the cut with one zero (none is on the line). Then the zero line y − 0.3 = 0 of atan2's first
    argument is solved at the box's centre x = −0.25: the point (−0.25, 0.3), read with one zero, is π against −π."""
    assert 0.3 - 0.3 == 0.0 and math.copysign(1.0, -(0.3 - 0.3)) == -1.0
    assert math.atan2(-(0.3 - 0.3), -0.25) == -math.atan2(0.3 - 0.3, -0.25) == -math.pi  # C: both sides −π
    assert sympy.atan2(0, -sympy.Rational(1, 4)) == sympy.pi  # the real reading of the left side there
    assert (-1.0 + 0.5) / 2 == -0.25
    dom = _domain(("x", -1.0, 0.5), ("y", 0.0, 1.0))
    lhs = _fn("l", (x, y), ca.atan2(-(y - 0.3), x))
    rhs = _fn("r", (x, y), -ca.atan2(y - 0.3, x))
    r = C.check_identity(lhs, rhs, dom, cover=False)
    assert r.verdict == "refuted", r.evidence
    ev = r.evidence
    assert ev["found_by"] == f"a point where an atan2's first argument is 0 inside the box; {C.ONE_ZERO}"
    assert ev["max_rel_error"] == f"< {C.NOISE:g}" and "branch_cover" not in ev
    assert r.counterexample == {"x": -0.25, "y": 0.3}
    cex = ev["counterexample"]
    assert cex["point"] == {"x": -0.25, "y": 0.3}
    assert cex["lhs"] == [PI_12] and cex["rhs"] == ["-" + PI_12] and cex["rel_error"] == 2.0


# -- check_identity, where_undefined: a pinned slice outside the box is dropped -------------------------------------
def test_identity_proved_when_atan2s_origin_condition_pins_no_point_of_the_box(monkeypatch):
    """cos(atan2(x, x − t))·√((x − t)² + x²) ≡ x − t on [−1, 1], t = 2⁻²⁰⁰.

    Ground truth: for (X, Y) ≠ (0, 0), cos(atan2(Y, X)) = X/√(X² + Y²), so the identity holds wherever atan2's
    arguments are not both 0; here they never are: Y = x = 0 and X = x − t = 0 have no common solution (t ≠ 0,
    exactly). sympy's atan2 is undefined where Y = X = 0: interval bisection of [−1, 1] cannot show that condition
    empty within UNDEFINED_MAX_BOXES = 256 sub-boxes, since 0 and t lie in one dyadic sub-box [0, 2⁻ᵏ] until
    2⁻ᵏ < t, i.e. k > 200 levels of two boxes each (> 400 boxes). So the condition is left, and _pinned_domain solves
    x = 0 from the first conjunct, reads the second as the number −t ≠ 0: "outside" (empty exactly), and it is
    dropped. The other condition (√ of X² + Y² < 0) is empty on the box: nothing is left, proved."""
    t = 2.0**-200
    assert Fraction(t) == Fraction(1, 2**200) and Fraction(t) != 0  # no common zero of x and x − t
    assert 2 * 200 > C.UNDEFINED_MAX_BOXES
    seen = []
    original = C._pinned_domain

    def spy(cond, domain, sym):
        out = original(cond, domain, sym)
        seen.append(out)
        return out

    monkeypatch.setattr(C, "_pinned_domain", spy)
    X = x - t
    lhs = _fn("l", (x,), ca.cos(ca.atan2(x, X)) * ca.sqrt(X * X + x * x))
    rhs = _fn("r", (x,), X)
    r = C.check_identity(lhs, rhs, _domain(("x", -1.0, 1.0)))
    assert r.verdict == "proved", r.evidence
    assert seen == ["outside"]  # the one condition left by the bisection, dropped as outside
    ev = r.evidence
    assert ev["defined"] == (
        "2 condition(s) where sympy's form (or an operation in real arithmetic) is undefined: each empty on the box"
        " (interval arithmetic) or proved on its own slice"
    )
    assert "undefined_in_sympy_slices" not in ev and "undefined_in_sympy" not in ev
    assert ev["branch_cover"] == {"branch_operations": 1, "skipped": C.SIDES_ONLY}


# -- check_identity, where_undefined: a point of a condition that pins no slice --------------------------------------
def test_identity_refuted_where_sympys_form_is_undefined_on_a_curve():
    """cos(atan2(Y, X)) ≡ −cos(atan2(Yn, Xn)) on [0, 2]² × [0, 1] with Y = x − g(z), X = y − g(z),
    g(z) = 0.5 + (z − 0.5)·h(z)·1e-4, h = Σ_{k ≤ 60} zᵏ (Horner), and Yn = (1 − Y) − 1, Xn = (1 − X) − 1.

    Ground truth: off Y = X = 0, atan2(−Y, −X) = atan2(Y, X) ± π, so cos(atan2(Y, X)) = −cos(atan2(−Y, −X)) (sympy
    proves it, through the atan2-sides shortcut). On the curve x = y = g(z) the tape has C's atan2(0, 0) = 0: at
    z = 0.5, g = 0.5 exactly (0·h = 0), Y = X = 0 and Yn = Xn = +0, so the left side is cos 0 = 1 and the right
    −cos(atan2(+0, +0)) = −1: false there. The curve stays within 0.5 ± 0.5·61·1e-4 in x and y, away from every
    structured point (x, y ∈ {0, 1, 2}); no random sample is on it. Three inputs, because only then does the
    condition (Y = 0, X = 0) pin no slice: its solution x = y = g(z) is no number (with two inputs both would be pinned
    to numbers, a slice checked on its own). And Y² + X² has more than IMPLIED_MAX_OPS = 200 operations, so no
    implied conjunct is added (it would be the number 0 once x and y are solved, and _on_undefined gives no point
    then): the condition's point (g(0.5), g(0.5), 0.5) = (0.5, 0.5, 0.5) is the counterexample."""
    zs, xs, ys = sympy.symbols("z x y", real=True)
    h_s, h = sympy.Integer(1), 1
    for _ in range(60):
        h_s, h = h_s * zs + 1, h * z + 1
    g_s = sympy.Rational(1, 2) + (zs - sympy.Rational(1, 2)) * h_s / 10**4
    assert sympy.count_ops((xs - g_s) ** 2 + (ys - g_s) ** 2) > 200  # no implied conjunct Y² + X² = 0
    assert 0.5 + (0.5 - 0.5) * 61.0 * 1e-4 == 0.5  # g(0.5) = 0.5 exactly
    assert math.atan2(0.0, 0.0) == 0.0 and math.copysign(1.0, (1 - 0.0) - 1) == 1.0  # C's atan2(0, 0); Yn = +0
    assert math.cos(math.atan2(0.0, 0.0)) == 1.0 and -math.cos(math.atan2((1 - 0.0) - 1, (1 - 0.0) - 1)) == -1.0
    g = 0.5 + (z - 0.5) * h * 1e-4
    Y, X = x - g, y - g
    Yn, Xn = (1 - Y) - 1, (1 - X) - 1
    dom = _domain(("x", 0.0, 2.0), ("y", 0.0, 2.0), ("z", 0.0, 1.0))
    lhs = _fn("l", (x, y, z), ca.cos(ca.atan2(Y, X)))
    rhs = _fn("r", (x, y, z), -ca.cos(ca.atan2(Yn, Xn)))
    r = C.check_identity(lhs, rhs, dom)
    assert r.verdict == "refuted", r.evidence
    ev = r.evidence
    assert ev["found_by"] == "a point where sympy's form is undefined but the tape is not"
    assert len(ev["undefined_in_sympy"]) == 2 and "undefined_in_sympy_slices" not in ev
    assert ev["max_rel_error"] == f"< {C.NOISE:g}"
    assert r.counterexample == {"x": 0.5, "y": 0.5, "z": 0.5}
    cex = ev["counterexample"]
    assert cex["lhs"] == ["1.0"] and cex["rhs"] == ["-1.0"] and cex["rel_error"] == 2.0


# -- check_identity: an undecided cover box whose outcomes cannot be combined ----------------------------------------
def test_identity_cover_boxes_with_unbounded_floor_outcomes_are_uncovered():
    """2·⌊2⁶⁰x⌋ ≡ ⌊2⁶⁰x⌋ / 0.5 on [0, 1] (true: both sides are exactly 2k on ⌊2⁶⁰x⌋ = k; ·2 and /0.5 are exact).

    Ground truth: the cover halves a box at most COVER_MAX_DEPTH = 48 times, and a box of width 2⁻⁴⁸ still holds
    2¹² + 1 > MAX_INTEGER_OUTCOMES = 64 values of ⌊2⁶⁰x⌋: no box is ever decided (the budget of 4000 boxes is spent),
    every floor outcome set is unknown (None), so no undecided box's outcomes can be combined into branches — all of
    them, which partition the box, count as uncovered: volume 1. The branches met at the samples reduce to 0
    (2k − k/(1/2)), so the verdict is holds-numerically, for that uncovered volume."""
    assert 2.0**60 * 2.0**-48 + 1 > 64
    K = 2.0**60
    lhs = _fn("l", (x,), ca.floor(K * x) * 2)
    rhs = _fn("r", (x,), ca.floor(K * x) / 0.5)
    r = C.check_identity(lhs, rhs, _domain(("x", 0.0, 1.0)), n_points=20)
    assert r.verdict == "holds-numerically", r.evidence
    cov = r.evidence["branch_cover"]
    assert cov["signatures_decided"] == 0 and cov["boxes"] == 4000 and cov["complete"] is False
    assert cov["undecided_volume_fraction"] == 1.0 and cov["uncovered_volume_fraction"] == 1.0
    assert r.evidence["symbolic"] == (
        "every branch found reduces to 0, but part of the box is not covered by the branch analysis"
    )


# -- check_inequality: a structured point on atan2's cut, read with one zero -----------------------------------------
def test_inequality_refuted_at_a_face_centre_on_atan2s_cut():
    """atan2(sin y, x) + atan2(−sin y, x) − 1 ≤ 0 on x ∈ [−2, −1], y ∈ [−1, 1].

    Ground truth: atan2 is odd in its first argument off the cut, so g = −1 wherever sin y ≠ 0, i.e. y ≠ 0 on the
    box; at y = 0, sin 0 = +0 and −sin 0 = −0: C gives π − π − 1 = −1, the real reading (one zero) 2π − 1 > 0.
    Every sample (doubles) and the 50-digit best point show g = −1; the prover cannot close the boxes around the cut
    (g > 0 only on a line, never on a whole box); the branch cover's points miss it (sin y is not linear, so no
    boundary line of atan2's first argument is solved; its second argument's line x = 0 is outside the box). The
    structured points are screened last: the first face centre (x, y) = (−2, 0) is on the cut, g = 2π − 1 there."""
    assert math.sin(0.0) == 0.0 and math.copysign(1.0, -math.sin(0.0)) == -1.0
    assert math.atan2(math.sin(0.0), -2.0) + math.atan2(-math.sin(0.0), -2.0) - 1 == -1.0  # C's signed zeros
    real = 2 * sympy.atan2(0, -2) - 1
    assert real == 2 * sympy.pi - 1 and real > 0
    g = _fn("g", (x, y), ca.atan2(ca.sin(y), x) + ca.atan2(-ca.sin(y), x) - 1)
    r = C.check_inequality(g, _domain(("x", -2.0, -1.0), ("y", -1.0, 1.0)))
    assert r.verdict == "refuted", r.evidence
    ev = r.evidence
    assert ev["found_by"] == C.ONE_ZERO
    assert ev["max_g"] == -1.0 and ev["margin"] == 1.0 and ev["proof"]["proved"] is False
    assert r.counterexample == {"x": -2.0, "y": 0.0}
    cex = ev["counterexample"]
    assert cex["point"] == {"x": -2.0, "y": 0.0}
    assert abs(float(cex["g"]) - float(real)) < 1e-10 and cex["g"] == cex["g_at_2x_digits"]


# -- check_identity: a pole at a corner on atan2's cut (read again with mpmath) ---------------------------------------
def test_an_identity_with_a_pole_on_atan2s_cut_is_inconclusive_with_its_reason_not_a_crash():
    """atan2(y, x) + 1/(x + 1) ≡ the same + 0·y on x ∈ [−1, 0.5], y ∈ [0, 1] (found in session 18: a
    ZeroDivisionError from mpmath). Ground truth: the sides are the same expression where defined; at the corners
    x = −1 (y = 0 on atan2's cut, and y = 1) both are 1/(+0) = +inf, no real number: nothing to refute, and the
    checker does not try a proof with non-finite samples."""
    assert math.copysign(1.0, -1.0 + 1) == 1.0  # x + 1 at x = −1 is +0, and 1/(+0) is +inf in IEEE
    lhs = _fn("l", (x, y), ca.atan2(y, x) + 1 / (x + 1))
    rhs = _fn("r", (x, y), ca.atan2(y, x) + 1 / (x + 1) + 0 * y)
    r = C.check_identity(lhs, rhs, _domain(("x", -1.0, 0.5), ("y", 0.0, 1.0)))
    assert r.verdict == "inconclusive", r.evidence
    n = r.evidence["non_finite_points"]
    assert n >= 2  # the corners (−1, 0) and (−1, 1) at least
    assert r.evidence["why_inconclusive"] == (
        f"{n} of the {r.evidence['points']} sample points have a side that is not a finite number (0 of them only"
        " one side), and none is a certified counterexample: the symbolic proof is not tried"
    )
