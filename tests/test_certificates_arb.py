"""The arb interval arithmetic of the replay (tape/arb_intervals.py): sound enclosures, exact constants."""

import math
import random
from fractions import Fraction

import casadi as ca
import mpmath
import pytest

from wheelbot_cas.tape import arb_intervals, interpreter, intervals

X, Y = ca.SX.sym("x"), ca.SX.sym("y")
#: one expression per family of tape operations (arithmetic, transcendental, branch operations)
EXPRS = {
    "poly": X * X * Y - 3 * X + Y / (2 + X * X) - X**3,
    "trig": ca.sin(3 * X) * ca.cos(Y) + ca.tan(0.3 * X) - ca.sin(X + Y) ** 2,
    "exp": ca.exp(X) * ca.tanh(Y) + ca.log(2 + X) - ca.sqrt(1 + Y * Y) + ca.atan(X * Y),
    "hyp": ca.sinh(0.5 * X) + ca.cosh(Y) + ca.asinh(X) + ca.atan2(Y, X - 3),
    "branch": ca.fabs(X - Y) + ca.fmin(X, Y) * ca.fmax(X, 0.2) + ca.if_else(X < Y, X * Y, -X) + ca.sign(Y),
    "pow": (2 + X) ** Y + (1 + Y * Y) ** 0.5 + ca.fmod(X + 3, 1.5) + ca.floor(2 * Y),
    "inverse": ca.asin(0.4 * X) + ca.acos(0.3 * Y) + ca.atanh(0.4 * Y),
}
BOX = [(-1.0, 1.0), (-1.0, 1.0)]


def _fraction(v) -> Fraction:
    return Fraction(*mpmath.libmp.to_rational(mpmath.mpf(v)._mpf_))


def _cases(name, seed, n):
    """The expression's Function and ``n`` random sub-boxes of BOX with its arb enclosure on each."""
    f = ca.Function(name, [X, Y], [EXPRS[name]], ["x", "y"], ["out"])
    rng = random.Random(seed)
    for box in _sub_boxes(rng, n):
        yield f, rng, box, arb_intervals.enclose_arb(f, box)[0][0]


def _sub_boxes(rng, n):
    for _ in range(n):
        out = []
        for lo, hi in BOX:
            a, b = sorted(rng.uniform(lo, hi) for _ in range(2))
            out.append((a, b))
        yield out


@pytest.mark.parametrize("name", sorted(EXPRS))
def test_arb_enclosures_contain_the_values_at_points_of_the_box(name):
    for f, rng, box, enc in _cases(name, 1, 30):
        if enc is None:
            continue
        for _ in range(20):
            p = [rng.uniform(a, b) for a, b in box]
            v = _fraction(interpreter.evaluate_mp(f, [[p[0]], [p[1]]], dps=40)[0][0])
            slack = Fraction(1, 10**30) * (1 + abs(v))  # the 40-digit value's own rounding
            assert enc[0] - slack <= v <= enc[1] + slack, (name, box, p)


@pytest.mark.parametrize("name", sorted(EXPRS))
def test_arb_and_mpmath_intervals_agree_to_rounding(name):
    """The two arithmetics implement the same endpoint rules: their enclosures overlap and are about as wide."""
    for f, _, box, a in _cases(name, 2, 20):
        m = intervals.enclose(f, box)[0][0]
        assert (a is None) == (m is None), (name, box)
        if a is None:
            continue
        assert a[0] <= Fraction(m[1]) and Fraction(m[0]) <= a[1]
        wa, wm = a[1] - a[0], Fraction(m[1]) - Fraction(m[0])
        assert wa <= wm * (1 + Fraction(1, 10**6)) + Fraction(1, 2**60), (name, box, float(wa), float(wm))


def test_exact_pi_is_enclosed_rigorously_and_a_tape_double_is_not_pi():
    p = ca.SX.sym("p")
    f = ca.Function("s", [X, p], [ca.sin(p * X)], ["x", "p"], ["out"])
    enc = arb_intervals.enclose_arb(f, [(1.0, 1.0), (interpreter.PI, interpreter.PI)])[0][0]
    assert enc[0] <= 0 <= enc[1] and enc[1] - enc[0] < Fraction(1, 2**100)
    enc = arb_intervals.enclose_arb(f, [(1.0, 1.0), (math.pi, math.pi)])[0][0]
    assert enc[0] > 0  # sin(fl(π)) = 1.22e-16 > 0: the double is its exact binary value
    lo, hi = arb_intervals.arb_enclosure(interpreter.PI.exact)
    with mpmath.workdps(60):
        pi = _fraction(+mpmath.pi)
    assert arb_intervals.to_fraction(lo) < pi - Fraction(1, 10**55) and pi + Fraction(
        1, 10**55
    ) < arb_intervals.to_fraction(hi)
    assert arb_intervals.to_fraction(hi) - arb_intervals.to_fraction(lo) < Fraction(1, 2**120)


def test_undefined_where_the_function_leaves_the_reals():
    f = ca.Function("r", [X, Y], [ca.sqrt(X) + ca.log(Y) + 1 / X], ["x", "y"], ["out"])
    assert arb_intervals.enclose_arb(f, [(-0.1, 1.0), (1.0, 2.0)])[0][0] is None
    assert arb_intervals.enclose_arb(f, [(0.5, 1.0), (-1.0, 2.0)])[0][0] is None
    assert arb_intervals.enclose_arb(f, [(0.5, 1.0), (1.0, 2.0)])[0][0] is not None
