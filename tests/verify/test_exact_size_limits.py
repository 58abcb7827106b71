"""Exact numbers too large to handle are left undecided, quickly (found in review: denial of service, not unsoundness).

``arb_intervals.to_fraction`` built the Fraction of any exact arb number: exp(1e10) in a tape would make the
certificate replay hang building a number of 1.4e10 bits. A floor whose argument's enclosure is wide (exp(1000)
at 128 bits spans about 2^1315 integers) was decided by a loop over every integer of the enclosure.
"""

import math
from fractions import Fraction

import pytest
import sympy
from flint import arb

from wheelbot_cas.tape import arb_intervals
from wheelbot_cas.verify import checkers


def test_to_fraction_is_exact_up_to_the_limit_and_refuses_beyond_it():
    assert arb_intervals.to_fraction(arb(3) / 4) == Fraction(3, 4)
    edge = arb(2) ** arb_intervals.MAX_FRACTION_BITS  # exponent exactly at the limit: still read
    assert arb_intervals.to_fraction(edge) == Fraction(2) ** arb_intervals.MAX_FRACTION_BITS
    assert arb_intervals.to_fraction(1 / edge) == Fraction(1, 2**arb_intervals.MAX_FRACTION_BITS)
    for too_large in (edge * 2, 1 / (edge * 2)):
        with pytest.raises(arb_intervals.TooLargeForFraction, match="too large to read as a fraction"):
            arb_intervals.to_fraction(too_large)


def test_an_enormous_exact_bound_makes_the_box_end_unknown_not_a_hang():
    huge = sympy.exp(sympy.Integer(10**10))
    assert checkers._exact_fraction_bounds(checkers.interpreter.ExactConstant("big", huge)) is None
    # not "certainly ≤": undecided, never taken as an order
    assert not checkers._certainly_le(checkers.interpreter.ExactConstant("big", huge), 2.0)


@pytest.mark.parametrize("arg", [sympy.exp(sympy.Integer(1000)), sympy.exp(sympy.Integer(10**10))])
def test_a_floor_with_a_wide_or_enormous_argument_is_unsettled(arg):
    x = sympy.Symbol("x")
    arith = checkers._OneSidedArithmetic(x, sympy.Integer(0), +1)
    with pytest.raises(checkers.UnsettledBranch, match="floor of"):
        arith._floor(arg + x)


def test_a_floor_with_a_narrow_enclosure_is_still_decided():
    x = sympy.Symbol("x")
    arith = checkers._OneSidedArithmetic(x, sympy.Integer(0), +1)
    # floor(e^5 + x) just right of x = 0: e^5 = 148.41…, so 148 (worked by hand)
    assert arith._floor(sympy.exp(5) + x) == 148
    assert math.floor(math.exp(5)) == 148
