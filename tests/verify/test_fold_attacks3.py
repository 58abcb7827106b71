"""Third adversarial soundness review of the verifier (helper ``hunt3``): each test is a regression test of a hole
found in review (it failed before its fix), with ground truth independent of the code under test: exact rational
arithmetic on the box's doubles (``fractions.Fraction``) or mpmath at high precision.

Notes: /work/scratch/notes/hunt3.md (the lead's copy: what was wrong, why, and the fix).
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction

import casadi as ca
import pytest
import sympy
from mpmath import libmp

from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import checkers


# -- 1. outward rounding of an enclosure to doubles holds over the whole double range ---------------------------------
def _raw(q: Fraction):
    """An exact mpmath raw float for a dyadic Fraction."""
    num, den = q.numerator, q.denominator
    assert den & (den - 1) == 0
    return libmp.from_man_exp(num, -(den.bit_length() - 1))


@pytest.mark.parametrize(
    "q",
    [
        Fraction(1, 2**2000),  # far below the smallest subnormal: "rounded up" was 0.0
        -Fraction(1, 2**2000),  # … "rounded down" was -0.0
        Fraction(3, 2**1076),  # 0.75 of the smallest subnormal: "rounded down" was 2^-1074 (nearest)
        -Fraction(3, 2**1076),
        Fraction(5, 2**1077),  # 0.625·2^-1074
        Fraction(2**3000),  # beyond the largest double: "rounded down" was inf
        -Fraction(2**3000),
        Fraction(2**60 + 1, 2**60),  # an ordinary number needing more than 53 bits
    ],
)
def test_enclosure_ends_rounded_to_doubles_stay_outside(q):
    lo, hi = intervals.to_floats((_raw(q), _raw(q)))
    # ground truth: exact rationals (an infinite end is outward by definition)
    assert lo == -math.inf or Fraction(lo) <= q, (lo, float(q))
    assert hi == math.inf or q <= Fraction(hi), (hi, float(q))
    assert lo != math.inf and hi != -math.inf  # a finite number is never enclosed from beyond ±inf
    assert lo <= hi


def test_enclose_of_a_tiny_square_contains_it():
    """``intervals.enclose`` promises lo rounded down and hi up from the exact enclosure: x·x at x = 1e-300 is
    1e-600 > 0 (exactly: the square of a nonzero double), which the old rounding enclosed in [0, 0]."""
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [x * x])
    lo, hi = intervals.enclose(f, [(1e-300, 1e-300)])[0][0]
    exact = Fraction(1e-300) ** 2
    assert exact > 0  # ground truth
    assert Fraction(lo) <= exact <= Fraction(hi), (lo, hi)
    assert hi > 0


def test_a_condition_true_on_the_whole_box_is_not_shown_impossible():
    """``checkers._impossible_on`` (what dismisses branch combinations and the sets where sympy's form is undefined)
    says "Sound: True only when the required interval and the enclosure are disjoint". u = −x⁴ < 0 holds at every
    point of x ∈ [1e-200, 2e-200] (−x⁴ is about −1e-800, exactly negative), but its enclosure, rounded to doubles,
    was (−0.0, −0.0), read as disjoint from (−∞, 0): the condition u < 0 was shown impossible where it holds."""
    xs = sympy.Symbol("x")
    u = -(xs**4)
    for p in (Fraction(1e-200), Fraction(2e-200), Fraction(1.5e-200)):
        assert -(p**4) < 0  # ground truth, exact
    cond = [(u, (-sympy.oo, False, sympy.Integer(0), False))]  # u in (−∞, 0)
    assert not checkers._impossible_on(cond, [xs], [(1e-200, 2e-200)], {})


def test_max_double_end_of_an_overflowing_lower_bound():
    assert intervals.to_floats((_raw(Fraction(2**3000)),) * 2) == (sys.float_info.max, math.inf)


# -- 2. an undecided volume fraction in the evidence is rounded up, never to nearest ----------------------------------
@pytest.mark.parametrize(
    "v", [Fraction(1, 3), Fraction(12349, 100000), Fraction(3, 2**20), Fraction(1, 7), Fraction(1, 2**1100)]
)
def test_an_undecided_volume_is_not_understated(v):
    """``checkers._volume`` says "rounded up: an undecided volume is not understated", but rounded to nearest
    (1/3 of the box undecided was reported as 0.333). Ground truth: the exact Fraction, compared with the decimal
    the evidence shows."""
    shown = checkers._volume(v)
    assert Fraction(repr(shown)) >= v, (shown, float(v))
    assert Fraction(repr(shown)) <= v * Fraction(101, 100) or v < Fraction(1, 2**1000)  # still 3 digits, not 1
