"""The mpmath reading of a tape (interpreter.evaluate_mp, the checkers' "real" reading with one zero) at a pole or
0/0: IEEE's value at +0 — the one MPFR (evaluate_hp) and C give — not mpmath's ZeroDivisionError.

Session 18: check_identity crashed with ZeroDivisionError on lhs = atan2(y, x) + 1/(x + 1) on x ∈ [−1, 0.5] (the
corner x = −1 lies on atan2's cut, where the samples are read again with mpmath). Ground truth, IEEE 754 at +0:
1/(+0) = +inf, 2/(+0) = +inf, −2/(+0) = −inf, 0/0 = NaN, pow(+0, −1) = pow(+0, −1.5) = +inf, fmod(2, 0) = NaN.
"""

import math

import casadi as ca
import mpmath
import pytest

from wheelbot_cas.tape import interpreter

x, y = ca.SX.sym("x"), ca.SX.sym("y")
CASES = {
    "1/x": (1 / x, math.inf),
    "y/x": (y / x, math.inf),
    "-y/x": (-y / x, -math.inf),
    "(y-2)/x": ((y - 2) / x, math.nan),  # 0/0 at y = 2
    "x**-1": (x**-1, math.inf),
    "x**-1.5": (ca.power(x, -1.5), math.inf),
    "fmod(y, x)": (ca.fmod(y, x), math.nan),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_pole_reads_as_ieee_at_plus_zero_in_mpmath_and_in_mpfr(case):
    expr, want = CASES[case]
    f = ca.Function("f", [x, y], [expr], ["x", "y"], ["o"])
    with mpmath.workdps(30):
        ((mp,),) = interpreter.evaluate_mp(f, [[0.0], [2.0]], dps=30)
    ((hp,),) = interpreter.evaluate_hp(f, [[0.0], [2.0]], dps=30)
    c = float(f(0.0, 2.0))  # C's (CasADi's VM) double
    for got in (float(mp), float(hp), c):
        assert (math.isnan(got) and math.isnan(want)) or got == want, (case, got)


def test_a_finite_quotient_is_unchanged():
    f = ca.Function("f", [x, y], [y / x, ca.fmod(y, x), x**-1], ["x", "y"], ["a", "b", "c"])
    with mpmath.workdps(30):
        out = interpreter.evaluate_mp(f, [[4.0], [2.0]], dps=30)
    assert [float(v[0]) for v in out] == [0.5, 2.0, 0.25]
