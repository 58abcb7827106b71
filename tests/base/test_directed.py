"""Directed rounding to a few significant digits (wheelbot_cas/base/directed.py).

Ground truth is exact: every result is compared as a Fraction with the exact input, both the double and the
decimal text the files show (``repr``).
"""

import math
from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelbot_cas.base.directed import round_down, round_up


def _sides(x, digits):
    q = Fraction(x)
    lo, hi = round_down(x, digits), round_up(x, digits)
    for r in (lo, hi):
        assert not math.isnan(r)
    if not math.isinf(lo):  # −inf: no decimal of that many digits below x is a double
        assert Fraction(lo) <= q and Fraction(repr(lo)) <= q
    if not math.isinf(hi):
        assert Fraction(hi) >= q and Fraction(repr(hi)) >= q
    return lo, hi


def test_hand_worked_values():
    # 1/3 = 0.333333 333…: down 0.333333, up 0.333334; 2/3 = 0.666666 666…: down 0.666666 (not to nearest 0.666667)
    assert _sides(Fraction(1, 3), 6) == (0.333333, 0.333334)
    assert _sides(Fraction(2, 3), 6) == (0.666666, 0.666667)
    assert _sides(Fraction(2, 3), 3) == (0.666, 0.667)
    # exact decimals stay as they are, in both directions
    assert _sides(Fraction(5, 4), 6) == (1.25, 1.25)
    assert _sides(Fraction(1), 6) == (1.0, 1.0)
    assert _sides(Fraction(0), 6) == (0.0, 0.0)
    assert _sides(Fraction(999_999_9, 10**7), 6) == (0.999999, 1.0)
    assert _sides(Fraction(123_456_789, 10**12), 6) == (0.000123456, 0.000123457)
    # the V̇ map's case of session 9: 0.2568359375 undecided is shown 0.256836, not 0.256835
    assert _sides(Fraction(2568359375, 10**10), 6) == (0.256835, 0.256836)


def test_negative_values_round_towards_their_side():
    # −1/3: up is towards +∞ (−0.333), down towards −∞ (−0.334)
    assert _sides(Fraction(-1, 3), 3) == (-0.334, -0.333)
    assert _sides(-0.5, 1) == (-0.5, -0.5)


def test_just_below_a_power_of_ten_keeps_every_digit():
    # log10 of the nearest double (1.0) would put the exponent one too high: 0.99999 (5 digits) instead of 0.999999
    x = 1 - Fraction(1, 10**20)
    assert _sides(x, 6) == (0.999999, 1.0)
    assert _sides(Fraction(1, 10) - Fraction(1, 10**30), 3) == (0.0999, 0.1)


def test_outside_the_doubles():
    tiny = Fraction(1, 2**1100)  # below the least positive double (2^-1074)
    assert _sides(tiny, 3) == (0.0, math.ulp(0.0))  # a positive value is never shown as 0 when rounded up
    assert _sides(-tiny, 3) == (-math.ulp(0.0), 0.0)
    huge = Fraction(10) ** 400
    assert _sides(huge, 6) == (math.nextafter(math.inf, 0.0), math.inf)
    assert round_up(math.inf, 3) == math.inf and round_down(-math.inf, 3) == -math.inf


def test_subnormal_results_are_stepped_until_the_text_is_a_bound():
    # 1.23456789e-320 is subnormal: its 6-digit decimal does not survive the trip through a double
    x = Fraction(123456789, 10**328)
    lo, hi = _sides(x, 6)
    assert lo < hi


@pytest.mark.parametrize("digits", [0, 16, 2.0])
def test_digits_out_of_range_are_refused(digits):
    with pytest.raises(ValueError, match="digits must be an integer from 1 to 15"):
        round_down(Fraction(1, 3), digits)


def test_nan_and_non_numbers_are_refused():
    with pytest.raises(ValueError, match="NaN"):
        round_up(math.nan, 3)
    with pytest.raises(TypeError, match="rational or float"):
        round_up("0.5", 3)


@given(
    st.fractions(min_value=Fraction(-(10**30)), max_value=Fraction(10**30), max_denominator=10**40),
    st.integers(min_value=1, max_value=15),
)
def test_bounds_within_one_unit_of_the_last_digit(x, digits):
    lo, hi = _sides(x, digits)
    if x == 0:
        return
    a = abs(x)
    e = math.floor(math.log10(a)) if a > Fraction(1, 10**300) else None
    if e is None:
        return
    unit = Fraction(10) ** (e - digits + 2)  # one unit of the last digit, with a decade of slack for the log10
    assert Fraction(repr(hi)) - Fraction(repr(lo)) <= unit


@given(st.floats(allow_nan=False, allow_infinity=False), st.integers(min_value=1, max_value=15))
def test_a_double_input_gives_the_rounded_decimal_itself(x, digits):
    """For a double the decimal's own double is a bound (rounding to nearest is monotone): no outward step, so the
    text has at most ``digits`` significant digits (outside the subnormals)."""
    lo, hi = _sides(x, digits)
    for r in (lo, hi):
        if r != 0 and math.isfinite(r) and abs(r) >= 2.2250738585072014e-308:
            mantissa = repr(abs(r)).split("e")[0].replace(".", "").lstrip("0").rstrip("0")
            assert len(mantissa) <= digits, (x, digits, r)
