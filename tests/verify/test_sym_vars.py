"""checkers.sym_vars: the sympy reading of a domain's box — a fixed input is its exact number, a free one a real
Symbol whose sign assumption comes from the exact ends.

Session 18 (issue 17): session 17's timeout ``checkers.sym_vars`` 3 read a fixed ExactConstant (π) as a free symbol
and the check it fed did not end; these tests fail at once on such a reading instead of waiting for a check.
"""

from fractions import Fraction

import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers

PI, SQRT2 = interpreter.PI, interpreter.SQRT2
MINUS_PI = interpreter.ExactConstant("-pi", -sympy.pi)


def _vars(*box):
    return checkers.sym_vars(checkers.Domain("D", tuple(box), lambda v: v))


def test_fixed_exact_constants_are_their_exact_numbers():
    assert _vars(("pi", PI, PI), ("sqrt2", SQRT2, SQRT2), ("m", MINUS_PI, MINUS_PI)) == [
        sympy.pi,
        sympy.sqrt(2),
        -sympy.pi,
    ]


def test_a_fixed_double_is_its_binary_value():
    (c,) = _vars(("c", 0.1, 0.1))
    assert c == sympy.Rational(3602879701896397, 2**55)  # 0.1's double, not 1/10
    assert Fraction(int(c.p), int(c.q)) == Fraction(0.1)


@pytest.mark.parametrize(
    ("lo", "hi", "sign"),
    [
        (0.5, 2.0, "positive"),
        (-2.0, -0.5, "negative"),
        (0.0, 1.0, None),
        (-1.0, 0.0, None),
        (MINUS_PI, PI, None),
        (PI, 4.0, "positive"),
        (-4.0, MINUS_PI, "negative"),
    ],
)
def test_a_free_input_is_a_real_symbol_signed_by_its_exact_ends(lo, hi, sign):
    (x,) = _vars(("x", lo, hi))
    assert isinstance(x, sympy.Symbol) and x.name == "x" and x.is_real
    if sign is None:  # no sign known: sympy may not drop a |x| or pick a branch by one
        assert x.is_positive is None and x.is_negative is None
    else:
        assert getattr(x, f"is_{sign}") is True


def test_free_and_fixed_inputs_keep_the_boxs_order():
    x, p, y = _vars(("x", -1.0, 1.0), ("pi", PI, PI), ("y", 2.0, 3.0))
    assert (x.name, p, y.name) == ("x", sympy.pi, "y")
    assert y.is_positive and x.is_positive is None
