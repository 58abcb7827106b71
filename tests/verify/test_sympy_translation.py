"""Between the box, sympy and the tape: checkers.sym_vars (the sympy reading of a domain's box — a fixed input is its
exact number, a free one a real Symbol whose sign assumption comes from the exact ends), a box's exact ends
(checkers.Domain refuses an infinite ExactConstant) and checkers.sx_of (sympy back to SX: a general power).

Session 18 (issue 17): session 17's timeout ``checkers.sym_vars`` 3 read a fixed ExactConstant (π) as a free symbol
and the check it fed did not end; these tests fail at once on such a reading instead of waiting for a check. The
Domain and sx_of cases are statements no selected test reached (in-process coverage of the mutmut selection).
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


# -- a box end that is an ExactConstant must be finite (checkers.Domain) -------------------------------------------
@pytest.mark.parametrize(
    ("box", "message"),
    [
        (("x", 0.0, interpreter.ExactConstant("inf", sympy.oo)), "hi = ExactConstant('inf', oo) must be finite"),
        (("x", interpreter.ExactConstant("-inf", -sympy.oo), 1.0), "lo = ExactConstant('-inf', -oo) must be finite"),
    ],
    ids=["upper", "lower"],
)
def test_an_infinite_exact_end_is_refused_naming_the_domain_variable_and_side(box, message):
    with pytest.raises(ValueError) as e:
        checkers.Domain("D", (box,), lambda v: v)
    assert str(e.value) == f"domain 'D': variable 'x': {message}"


# -- checkers.sx_of: a power that is not an integer, ½ or −½ is CasADi's pow of the translated exponent --------------
@pytest.mark.parametrize(
    ("make", "at", "value"),
    [
        (lambda x, y: x ** sympy.Rational(1, 3), {"x": 8.0}, 2.0),  # 8^(1/3) = 2; 1/3 an input fixed to its value
        (lambda x, y: x**y, {"x": 2.0, "y": 3.0}, 8.0),
        (lambda x, y: x ** (y / 2), {"x": 9.0, "y": 3.0}, 27.0),  # 9^(3/2) = 27
    ],
    ids=["cube root", "symbolic exponent", "exponent a product"],
)
def test_a_general_power_is_translated_as_pow(make, at, value):
    import casadi as ca

    x, y = sympy.symbols("x y", real=True)
    sx, sy = ca.SX.sym("x"), ca.SX.sym("y")
    consts: dict = {}
    e = checkers.sx_of(make(x, y), {x: sx, y: sy}, consts)
    qs = list(consts)  # the fixed rationals, as inputs of their own
    f = ca.Function("f", [sx, sy, *consts.values()], [e])
    got = float(f(at.get("x", 0.0), at.get("y", 0.0), *(float(q) for q in qs)))
    assert got == pytest.approx(value, rel=1e-15)
