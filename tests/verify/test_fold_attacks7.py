"""Adversarial tests of the verifier's soundness (session 13 review ``hunt7``).

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (sympy's exact
atan2, exact rationals), never computed by the code under test.
"""

import math
from fractions import Fraction

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.verify import PI, SQRT2, check_identity, check_inequality, checkers

# -- atan2's cut: C's signed zero hid a real counterexample from the screens ----------------------------------------
#: The verdicts are about the real numbers (README "Real numbers, not IEEE doubles"): there −y at y = 0 is the one
#: zero, and atan2(0, x) = π for x < 0, so atan2(y, x) + atan2(−y, x) = 2π on the cut y = 0, x < 0 — a segment of
#: the box that holds doubles (the corner (−1, 0)). C and the checkers' MPFR screen compute −y = −0 there and
#: atan2(−0, x) = −π: the sum is 0, and no point was ever seen to fail.
x, y = ca.SX.sym("x"), ca.SX.sym("y")
ON_THE_CUT = {"x": (-1.0, 1.0), "y": (0.0, 1.0)}
SYMMETRIC = {"x": (-1.0, 1.0), "y": (-1.0, 1.0)}


def _xy(name, e):
    return ca.Function(name, [x, y], [e], ["x", "y"], ["out"])


def _both_sides():
    return ca.atan2(y, x) + ca.atan2(-y, x)


def test_the_ground_truth_on_the_cut():
    assert sympy.atan2(0, -1) + sympy.atan2(-0, -1) == 2 * sympy.pi  # the real reading: one zero
    assert float(ca.Function("f", [x, y], [_both_sides()])(-1.0, 0.0)) == 0.0  # C's signed zero: −π + π


@pytest.mark.parametrize("box", [ON_THE_CUT, SYMMETRIC], ids=["corner", "face-centre"])
def test_an_identity_false_on_atan2s_cut_is_refuted_there(box):
    """atan2(y, x) + atan2(−y, x) ≡ 0 is false on the cut (2π there); it came back *holds-numerically*: the 50-digit
    screen (MPFR, C's signed zeros) saw 0 at the corner (−1, 0), so the point never reached interval arithmetic."""
    r = check_identity(_xy("l", _both_sides()), _xy("r", 0 * x), box)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["y"] == 0.0 and r.counterexample["x"] < 0  # a point of the cut
    assert "one zero" in r.evidence["found_by"]


@pytest.mark.parametrize("box", [ON_THE_CUT, SYMMETRIC], ids=["corner", "face-centre"])
def test_an_inequality_false_on_atan2s_cut_is_refuted_there(box):
    """atan2(y, x) + atan2(−y, x) − 1 ≤ 0 is false on the cut (2π − 1 > 0); the samples are doubles (g = −1 there)
    and the prover cannot close the boxes around the cut: it came back *holds-numerically*."""
    r = check_inequality(_xy("g", _both_sides() - 1), box)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["y"] == 0.0 and r.counterexample["x"] < 0


def test_odd_symmetry_of_atan2_is_refuted_on_its_cut():
    """atan2(−y, x) ≡ −atan2(y, x) fails on the cut (π against −π over the reals); C's −0 makes both sides −π."""
    r = check_identity(_xy("l", ca.atan2(-y, x)), _xy("r", -ca.atan2(y, x)), ON_THE_CUT)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["y"] == 0.0 and r.counterexample["x"] < 0


def test_a_true_identity_on_the_cut_is_still_proved():
    """The companion: atan2(y, x) + (x − 1)(x + 1) ≡ atan2(y, x) + x² − 1 is true, with points on the cut — no
    refutation from the reading with one zero (a mismatch there is certified by interval arithmetic, as every one)."""
    lhs = _xy("l", ca.atan2(y, x) + (x - 1) * (x + 1))
    r = check_identity(lhs, _xy("r", ca.atan2(y, x) + x * x - 1), ON_THE_CUT)
    assert r.verdict == "proved", r.evidence


# -- a side undefined over the reals whose C value is finite (1/0 = inf, atan(inf) = π/2) ------------------------------
#: Over the reals 1/x has no value at x = 0. C's 1/0 = inf carries on to a finite value (atan(inf) = π/2,
#: exp(−inf) = 0), so no sample was non-finite and only non-finite samples were asked whether the formula is
#: defined there: the checks held numerically. The rule for a point where a side is certainly no real number
#: (README, "refuted"; an identity's side undefined, an inequality's g undefined) now applies at the box's corners,
#: face centres and centre too.
t, p = ca.SX.sym("t"), ca.SX.sym("p")
UNIT = {"t": (0.0, 1.0), "p": PI}


def _tp(name, e):
    return ca.Function(name, [t, p], [e + 0 * p], ["t", "p"], ["out"])


def test_the_ground_truth_at_zero():
    assert sympy.Integer(1) / 0 is sympy.zoo  # 1/0 is no real number (sympy: complex infinity)
    assert float(ca.Function("f", [t], [ca.atan(1 / t)])(0.0)) == pytest.approx(1.5707963267948966)  # C's π/2


def test_an_inequality_undefined_at_a_corner_is_refuted_there():
    """atan(1/t) − 1.6 ≤ 0 on [0, 1]: at t = 0 the formula has no value (1/0); C gives atan(inf) − 1.6 < 0."""
    r = check_inequality(_tp("g", ca.atan(1 / t) - 1.6), UNIT)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["t"] == 0.0 and r.evidence["counterexample"]["g"] == "not a real number"


def test_an_identity_with_a_side_undefined_at_a_corner_is_refuted_there():
    """atan(1/t) + atan(t) ≡ π/2 holds for t > 0 only: at t = 0 the left side has no value, the right side is π/2."""
    r = check_identity(_tp("l", ca.atan(1 / t) + ca.atan(t)), _tp("r", p / 2), UNIT)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["t"] == 0.0


def test_a_formula_with_no_real_value_on_the_box_does_not_hold_numerically():
    """fmin(√(t − 2), 1) − 1 ≤ 0 on [0, 1]: √ of a negative number everywhere, so no value anywhere; C's fmin drops
    the NaN (g = 0). Not a counterexample either (fmin is no strict operation): the numbers do not settle it."""
    r = check_inequality(_tp("g", ca.fmin(ca.sqrt(t - 2), 1) - 1), UNIT)
    assert r.verdict == "inconclusive", r.evidence
    assert "no real value" in r.evidence["why_inconclusive"]


# -- an exact number as a bound of runs was read as its double ---------------------------------------------------------
def test_an_exact_bound_along_runs_is_a_clear_error():
    """|fl(√2)| ≤ √2 is false (fl(√2) > √2, exact rationals); the ExactConstant √2 as a bound was read as its double
    fl(√2), and the run held numerically. The samples are doubles: a bound is a double too."""
    sample = math.sqrt(2)
    assert sympy.Rational(Fraction(sample)) > sympy.sqrt(2)  # the ground truth: the sample exceeds √2
    assert float(SQRT2) == sample  # … and the double the bound was read as
    with pytest.raises(ValueError, match=r"run 'r': the bound = .*sqrt2.* is not a finite double \(an ExactConstant"):
        checkers.check_bound_along({"r": np.array([sample])}, {"r": SQRT2})


def test_an_exact_clearance_of_runs_is_a_clear_error():
    """A run whose minimum clearance is fl(π) comes closer than π (fl(π) < π); with the clearance PI read as its
    double, fl(π) < fl(π) was False and the claim held numerically."""
    assert sympy.Rational(Fraction(math.pi)) < sympy.pi  # the ground truth: the run is closer than π
    run = checkers.RunOutcome("r", True, False, math.pi, 0.0, {})
    with pytest.raises(ValueError, match=r"the clearance = .*pi.* is not a finite double \(an ExactConstant"):
        checkers.check_runs([run], clearance=PI)


@pytest.mark.parametrize("clearance", [2**53 + 1, np.int64(2**53 + 1)], ids=type)
def test_a_clearance_that_is_no_double_is_a_clear_error(clearance):
    """A minimum clearance 2⁵³ (a numpy double) is below the clearance 2⁵³ + 1 (exact integers), but numpy compares
    np.float64(2⁵³) < 2⁵³ + 1 in doubles (False): the run counted as clear and the claim held numerically."""
    assert 2**53 < int(clearance) and not np.float64(2.0**53) < clearance  # the ground truth, and numpy's reading
    run = checkers.RunOutcome("r", True, False, np.float64(2.0**53), 0.0, {})
    with pytest.raises(ValueError, match=r"check_runs: the clearance = .*9007199254740993.* \(between two doubles"):
        checkers.check_runs([run], clearance=clearance)
    assert checkers.check_runs([run], clearance=2.0**53 + 2).verdict == "refuted"  # a double: compared exactly


# -- free symbols: CasADi's "Initialization failed since variables [...] are free" -------------------------------------
def test_a_free_symbol_in_the_input_map_is_a_clear_error():
    """A map's value with a symbol that is no box variable left no verdict, but CasADi's message named a Function
    the user never built (g_on_d) and not the domain or the input."""
    stray = ca.SX.sym("stray")
    g = ca.Function("g", [x], [x - 1], ["x"], ["out"])
    d = checkers.Domain("d", (("u", 0.0, 1.0),), lambda v: {"x": v["u"] + stray})
    with pytest.raises(
        ValueError, match=r"domain 'd': the map's value of input 'x' has the free symbol\(s\) \['stray'\]"
    ):
        checkers.check_inequality(g, d)


def test_a_function_with_free_variables_is_a_clear_error():
    """A Function built with allow_free: CasADi's message named the composed tape, not the Function."""
    stray = ca.SX.sym("stray")
    f = ca.Function("f", [x], [x + stray], ["x"], ["out"], {"allow_free": True})
    with pytest.raises(ValueError, match=r"f has free variables \['stray'\]"):
        check_inequality(f, {"x": (0.0, 1.0)})
