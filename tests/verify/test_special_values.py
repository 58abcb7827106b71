"""Special values on a verdict path: exact constants that are 0 in disguise, C's NaN rules, points of the box.

Companions of the adversarial review's attacks (``hunt``): each false statement here must never be proved and each
true one must still be proved (or at least never refuted). Ground truth is stated in each test (sympy, CasADi's
doubles, or the real-number reading of README "Real numbers, not IEEE doubles").
"""

import math
from fractions import Fraction

import casadi as ca
import pytest
import sympy
from mpmath import libmp

from wheelbot_cas.tape import arb_intervals, interpreter, intervals
from wheelbot_cas.verify import PI, ExactConstant, check_identity, check_inequality

#: atan(1/2) + atan(1/3) − π/4: exactly 0 (tan of the sum is 1, both angles in (0, π/4)), not written as 0
HIDDEN_ZERO = sympy.atan(sympy.Rational(1, 2)) + sympy.atan(sympy.Rational(1, 3)) - sympy.pi / 4


def _fn(name, box, build):
    v = {n: ca.SX.sym(n) for n in box}
    return ca.Function(name, [v[n] for n in box], [ca.SX(build(v))], list(box), ["out"])


def _fraction(mpf) -> Fraction:
    p, q = libmp.to_rational(mpf)
    return Fraction(int(p), int(q))


# -- exact constants --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("prec", [53, 100, 200, 800])
def test_an_exact_constant_that_is_zero_is_enclosed_with_zero(prec):
    assert sympy.expand_trig(sympy.tan(HIDDEN_ZERO + sympy.pi / 4)) == 1  # ground truth
    lo, hi = intervals.IntervalArithmetic(prec).exact(ExactConstant("c", HIDDEN_ZERO))
    assert _fraction(lo) <= 0 <= _fraction(hi)


@pytest.mark.parametrize("expr", [sympy.pi, sympy.sqrt(2), sympy.E, sympy.pi**16, sympy.asin(sympy.Rational(1, 3))])
def test_an_exact_constant_is_enclosed_tightly(expr):
    lo, hi = intervals.IntervalArithmetic(100).exact(ExactConstant("c", expr))
    a, b = _fraction(lo), _fraction(hi)
    assert sympy.Rational(a.numerator, a.denominator) < expr < sympy.Rational(b.numerator, b.denominator)
    assert b - a <= abs(a) * Fraction(1, 2**90)


def test_an_exact_constant_without_a_rigorous_enclosure_decides_nothing():
    """sympy's GoldenRatio has no arb rule: its enclosure is the whole line, so nothing is proved from a guess."""
    c = ExactConstant("phi", sympy.GoldenRatio)
    assert arb_intervals.arb_enclosure(c.exact) is arb_intervals.UNDEFINED
    g = _fn("g", {"x": 0, "phi": 0}, lambda v: v["phi"] - 2)  # φ − 2 < 0: true, but not provable without φ
    r = check_inequality(g, {"x": (0.0, 1.0), "phi": c})
    assert r.verdict == "holds-numerically"


def test_a_true_inequality_on_a_hidden_zero_is_proved():
    """|c|·x − 1e-3 ≤ 0 with c = 0 in disguise: true, and the arb enclosure of c (radius ~2^-130) proves it."""
    g = _fn("g", {"x": 0, "c": 0}, lambda v: ca.fabs(v["c"]) * v["x"] - 1e-3)
    assert check_inequality(g, {"x": (0.0, 1.0), "c": ExactConstant("c", HIDDEN_ZERO)}).verdict == "proved"


def test_a_false_inequality_on_a_hidden_zero_is_not_proved():
    """0.5 − |c|·e^1290 ≤ 0 with c = 0 in disguise is false (g = 0.5): the old enclosure (sympy.N's noise
    2.8e-191 widened by a relative unit) excluded 0 and proved it."""
    g = _fn("g", {"x": 0, "c": 0}, lambda v: 0.5 - ca.fabs(v["c"]) * ca.exp(1290 + v["x"]))
    assert check_inequality(g, {"x": (0.0, 1.0), "c": ExactConstant("c", HIDDEN_ZERO)}).verdict != "proved"


# -- C's fmin / fmax with a NaN ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("op", [ca.fmin, ca.fmax])
@pytest.mark.parametrize("nan_first", [True, False])
def test_fmin_fmax_drop_a_nan_in_every_point_arithmetic(op, nan_first):
    x = ca.SX.sym("x")
    args = (ca.sqrt(x), 1) if nan_first else (1, ca.sqrt(x))
    f = ca.Function("f", [x], [op(*args)], ["x"], ["out"])
    assert float(f(-0.7)) == 1.0  # ground truth: CasADi (C's fmin/fmax)
    for dps in (50, 100):
        with interpreter.hp_context(dps):
            rec: list = []
            assert float(interpreter.evaluate_hp(f, [[-0.7]], dps=dps, record=rec)[0][0]) == 1.0
            assert rec == [not nan_first]  # the signature says which argument was taken: the number


def test_an_inequality_certainly_undefined_at_a_sample_is_refuted():
    """√x − 5 ≤ 0 on x ∈ [−1, −0.5]: g is not a real number anywhere (README: a statement over the reals)."""
    g = _fn("g", {"x": 0}, lambda v: ca.sqrt(v["x"]) - 5)
    r = check_inequality(g, {"x": (-1.0, -0.5)})
    assert r.verdict == "refuted", r.evidence
    assert r.evidence["counterexample"]["g"] == "not a real number"
    assert -1.0 <= r.counterexample["x"] <= -0.5


@pytest.mark.parametrize("op", [ca.fmin, ca.fmax])
def test_an_inequality_resting_on_a_dropped_nan_is_inconclusive(op):
    """fmax(1, √x) − 0.5 is 0.5 > 0 in C on [−1, −0.5] and has no real value: inconclusive, with the reason."""
    g = _fn("g", {"x": 0}, lambda v: op(1, ca.sqrt(v["x"])) - 0.5)
    r = check_inequality(g, {"x": (-1.0, -0.5)})
    assert r.verdict == "inconclusive", r.evidence
    assert "no real value" in r.evidence["why_inconclusive"]


def test_an_identity_resting_on_a_dropped_nan_is_not_proved():
    lhs = _fn("lhs", {"x": 0}, lambda v: ca.fmin(1, ca.sqrt(v["x"])))
    rhs = _fn("rhs", {"x": 0}, lambda v: v["x"] * 0 + 1)
    assert check_identity(lhs, rhs, {"x": (-1.0, -0.5)}).verdict != "proved"


@pytest.mark.parametrize(
    "build, box",
    [
        (lambda v: ca.fmin(ca.sqrt(v["x"]), 1) - 2, {"x": (0.0, 4.0)}),  # defined everywhere
        (lambda v: ca.if_else(v["x"] > 0, ca.sqrt(v["x"]), -1) - 2, {"x": (-1.0, 1.0)}),  # NaN only where untaken
    ],
)
def test_a_true_inequality_with_fmin_or_an_untaken_undefined_branch_is_proved(build, box):
    assert check_inequality(_fn("g", box, build), box).verdict == "proved"


# -- the counterexample is a point of the box -----------------------------------------------------------------------
def test_a_fixed_input_keeps_its_value_in_the_counterexample():
    """A fixed input with more than 8 digits is not rounded away: the counterexample is a point of the claim."""
    a = 0.123456789012345
    box = {"x": (0.0, 1.0), "a": a}
    r = check_inequality(_fn("g", box, lambda v: v["x"] - v["a"]), box)
    assert r.verdict == "refuted" and r.counterexample["a"] == a and r.evidence["counterexample"]["point"]["a"] == a
    r = check_identity(_fn("l", box, lambda v: v["x"] + v["a"]), _fn("r", box, lambda v: v["x"]), box)
    assert r.verdict == "refuted" and r.counterexample["a"] == a


def test_a_refutation_below_an_exact_upper_end_lies_below_it():
    """x − 3.14159265 > 0 on (3.14159265, π]: refuted at a double ≤ π (fl(π) < π is one)."""
    box = {"x": (3.0, PI)}
    r = check_inequality(_fn("g", box, lambda v: v["x"] - 3.14159265), box)
    assert r.verdict == "refuted"
    x = r.counterexample["x"]
    assert r.evidence["counterexample"]["point"]["x"] == x
    assert 3.14159265 < x and sympy.Rational(Fraction(x)) <= sympy.pi


def test_a_true_tight_inequality_at_an_exact_lower_end_is_not_refuted():
    """π^16 − x^16 ≤ 0 on [π, 4]: 0 at x = π, below it only outside the box (at fl(π) < π)."""
    box = {"x": (PI, 4.0), "q": ExactConstant("q", sympy.pi**16)}
    r = check_inequality(_fn("g", box, lambda v: v["q"] - v["x"] ** 16), box)
    assert r.verdict != "refuted", r.evidence.get("counterexample")


def test_a_true_inequality_up_to_an_exact_end_is_still_proved():
    """x² − 9.9 ≤ 0 on [0, π] (π² ≈ 9.87): proved with the exact end enclosed."""
    box = {"x": (0.0, PI)}
    assert check_inequality(_fn("g", box, lambda v: v["x"] * v["x"] - 9.9), box).verdict == "proved"


# -- the mismatch relative to the point's own values ------------------------------------------------------------------
def test_a_small_difference_beside_huge_values_elsewhere_is_refuted_at_its_point():
    """lhs − rhs = 1e-3 where both are ≈ 0.25; 1e250 elsewhere on the box (the box-wide floor was 1e238)."""
    box = {"x": (0.0, 1.0)}
    big = lambda v: ca.if_else(v["x"] > 0.75, 1e250 * v["x"], 0)  # noqa: E731
    lhs = _fn("lhs", box, lambda v: v["x"] + big(v))
    rhs = _fn("rhs", box, lambda v: v["x"] + 1e-3 + big(v))
    r = check_identity(lhs, rhs, box)
    assert r.verdict == "refuted" and r.counterexample["x"] <= 0.75


def test_cancellation_noise_beside_huge_values_is_not_a_counterexample():
    """(x + 1e300) − 1e300 ≡ x is true in real arithmetic; 50 and 100 digits both lose x (they read 0), but
    interval arithmetic cannot certify a difference, so nothing is refuted."""
    box = {"x": (0.25, 1.0)}
    lhs = _fn("lhs", box, lambda v: (v["x"] + 1e300) - 1e300)
    rhs = _fn("rhs", box, lambda v: v["x"])
    assert check_identity(lhs, rhs, box).verdict != "refuted"


def test_a_true_identity_with_a_zero_crossing_beside_huge_values_is_not_refuted():
    box = {"x": (0.0, 1.0)}
    big = lambda v: 1 + ca.if_else(v["x"] > 0.9, 1e300, 0)  # noqa: E731
    lhs = _fn("lhs", box, lambda v: (v["x"] - 0.25) * big(v))  # 0.25: exact (1/3 would not be: fl(1/3) ≠ 1/3)
    rhs = _fn("rhs", box, lambda v: v["x"] * big(v) - big(v) * 0.25)
    assert check_identity(lhs, rhs, box).verdict != "refuted"
    assert math.isfinite(float(lhs(0.5)))


# -- C's sign / floor / ceil of NaN and ±inf in the high-precision interpreter ----------------------------------------
@pytest.mark.parametrize(
    "op, arg, v",
    [
        (ca.floor, ca.sqrt, -1.0),  # floor(NaN)
        (ca.ceil, ca.sqrt, -1.0),
        (ca.sign, ca.sqrt, -1.0),  # sign(NaN)
        (ca.floor, ca.log, 0.0),  # floor(-inf)
        (ca.ceil, ca.log, 0.0),
    ],
)
def test_sign_floor_ceil_of_nan_or_inf_are_c_s(op, arg, v):
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [op(arg(x))], ["x"], ["out"])
    want = float(f(v))  # ground truth: CasADi
    with interpreter.hp_context(50):
        rec: list = []
        got = float(interpreter.evaluate_hp(f, [[v]], record=rec)[0][0])
    assert (math.isnan(want) and math.isnan(got)) or got == want
    assert rec == [None]  # no branch outcome for a value that is not a finite number


def test_a_true_inequality_with_floor_and_an_untaken_undefined_branch_is_proved():
    """floor(x) − x − 1e-3 − (√x if x > 0 else 0) ≤ 0 holds everywhere; √ of a negative x only in the untaken branch."""
    box = {"x": (-2.0, 2.0)}
    g = _fn("g", box, lambda v: ca.floor(v["x"]) - v["x"] - 1e-3 - ca.if_else(v["x"] > 0, ca.sqrt(v["x"]), 0))
    assert check_inequality(g, box).verdict == "proved"
