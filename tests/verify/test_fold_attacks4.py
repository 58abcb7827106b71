"""Fourth adversarial soundness review of the verifier (helper hunt4): false statements built to be *proved*.

Each test states its ground truth independently of the code under test (CasADi's own evaluation of the tape in
doubles, exact arithmetic) and then asserts that the checker does not say ``proved``. The earlier reviews'
cases are in ``test_fold_attacks.py``, ``test_fold_attacks2.py`` and ``test_fold_attacks3.py``.
"""

import math

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import branches
from wheelbot_cas.tape.interpreter import PI, SQRT2, ExactConstant
from wheelbot_cas.verify import checkers

x = ca.SX.sym("x")


def _fn(expr):
    return ca.Function("f", [x], [expr], ["x"], ["out"])


# -- 1. check_smoothness read the branch through sympy's rewrites --------------------------------------------------
# sympy rewrites as it builds: x²/x is x, sin(asin x) is x, exp(log x) is x, (√(x − 1))² is x − 1. The smoothness
# checker read each branch from that rewritten form, found it analytic and proved f C² across b although the tape's
# value is NaN at b or on a whole side of it (not C⁰ there). Fix: every tape operation that is undefined somewhere
# (division, roots, log, asin, …) and whose value reaches the output must be analytic at b, read off the operation
# before sympy's rewrite; otherwise the breakpoint is unsettled (inconclusive).
NOT_SMOOTH = {
    # f(0) is 0/0 = NaN on the tape, x elsewhere
    "x*x/x at 0": ((x * x) / x, 0.0, [0.0], [-1e-3, 1e-3]),
    # log x is NaN left of 0
    "exp(log x) at 0": (ca.exp(ca.log(x)), 0.0, [-1e-3], [1e-3]),
    # asin x is NaN right of 1
    "sin(asin x) at 1": (ca.sin(ca.asin(x)), 1.0, [1.001], [0.999]),
    # atanh x is NaN right of 1
    "tanh(atanh x) at 1": (ca.tanh(ca.atanh(x)), 1.0, [1.001], [0.999]),
    # x left of 0; right of it √(x − 1)·√(x − 1) + 1 (two nodes: CasADi keeps them), NaN on (0, 1), which sympy
    # writes (x − 1) + 1 = x
    "if_else(x <= 0, x, sqrt(x - 1)*sqrt(x - 1) + 1) at 0": (
        ca.if_else(x <= 0, x, ca.sqrt(x - 1) * ca.sqrt(x - 1) + 1),
        0.0,
        [1e-3],
        [-1e-3],
    ),
}


@pytest.mark.parametrize("name", sorted(NOT_SMOOTH))
def test_a_branch_sympy_rewrites_into_an_analytic_one_is_not_proved_smooth(name):
    expr, b, nan_at, finite_at = NOT_SMOOTH[name]
    f = _fn(expr)
    # ground truth: the tape is NaN at these points of every neighbourhood of b (or at b), a number elsewhere
    assert all(math.isnan(float(f(p))) for p in nan_at)
    assert all(math.isfinite(float(f(p))) for p in finite_at)
    r = checkers.check_smoothness(f, "x", [b], {}, 2)
    assert r.verdict not in ("proved", "holds-numerically"), (name, r.verdict)
    assert r.verdict == "inconclusive"
    assert "not_proved" in r.evidence


def test_an_operation_on_a_side_branch_not_taken_does_not_block_a_proof():
    """A NaN in the operand of an ``if_else`` not taken is C's 0 there (the tape's if_else_zero): still proved."""
    f = _fn(ca.if_else(x > 0, x**3, 0) + ca.if_else(x < -1, ca.sqrt(-x - 2), 0))
    assert float(f(-0.5)) == 0.0 and math.isnan(float(ca.sqrt(-1.5)))  # ground truth: √ of a negative not taken
    assert checkers.check_smoothness(f, "x", [0.0], {}, 2).verdict == "proved"


# -- 2. a box end that is an ExactConstant exactly 0 but not written as 0 --------------------------------------------
# Its double (float(N(c, 30))) is noise, 2e-165 > 0, and sym_vars made the box variable a *positive* symbol from that
# double: sympy then wrote the tape's atan2(x, x) as π/4, its undefined set (the origin) vanished with it, and
# atan2(x, x) ≡ π/4 was proved on [c, 1] = [0, 1], although the tape's atan2(0, 0) is 0. Fix: a variable's sign
# assumption comes from its ends' exact values (arb enclosures), never from their doubles.
def test_a_hidden_zero_end_does_not_make_the_variable_positive():
    a, b = sympy.atan(sympy.Rational(1, 2)), sympy.atan(sympy.Rational(1, 3))
    # ground truth: tan(a + b) = (1/2 + 1/3) / (1 − 1/6) = 1 exactly and 0 < a + b < π/2, so a + b − π/4 = 0
    assert sympy.simplify(sympy.expand_trig(sympy.tan(a + b))) == 1
    c = ExactConstant("c", a + b - sympy.pi / 4)
    assert float(c) != 0.0  # the noisy double the old sign assumption was read from
    p = ca.SX.sym("pi")
    lhs = ca.Function("l", [x, p], [ca.atan2(x, x)], ["x", "pi"], ["o"])
    rhs = ca.Function("r", [x, p], [p / 4 + 0 * x], ["x", "pi"], ["o"])
    assert float(lhs(0.0, 1.0)) == 0.0 and float(lhs(0.5, 1.0)) == pytest.approx(math.pi / 4)  # tape at x = 0 and 0.5
    dom = checkers.Domain("hidden_zero_end", (("x", c, 1.0), ("pi", PI, PI)), lambda v: v)
    assert not checkers.sym_vars(dom)[0].is_positive
    assert checkers.check_identity(lhs, rhs, dom).verdict != "proved"


# -- 3. a pinned slice placed by sympy.nsimplify ---------------------------------------------------------------------
# Where sympy's form is undefined on a linear set (a division by d = x − 0.1·a with a = √2 fixed), the identity is
# checked again on the slice that set pins. The pinned value fl(0.1)·√2 was passed through sympy.nsimplify, which
# returned √2/10 (8e-18 away): the slice checked was not the set, and (d·y)/d ≡ y was proved, although the box holds
# x = fl(0.1)·√2 where the lhs is 0/0. Fix: the slice at the value exactly as solved.
def test_a_pinned_slice_is_where_the_form_is_undefined():
    y, a = ca.SX.sym("y"), ca.SX.sym("a")
    d1, d2 = x - 0.1 * a, x - 0.1 * a  # two nodes: CasADi does not fold their quotient
    lhs = ca.Function("l", [x, y, a], [(d1 * y) / d2], ["x", "y", "a"], ["o"])
    rhs = ca.Function("r", [x, y, a], [y + 0 * x], ["x", "y", "a"], ["o"])
    # ground truth (exact): d = 0 at x0 = fl(0.1)·√2, inside [0, 1], and that is not √2/10
    x0 = sympy.Rational(0.1) * sympy.sqrt(2)
    assert 0 < x0 < 1 and sympy.sqrt(2) / 10 - x0 != 0
    assert sympy.simplify(x0 - sympy.Rational(0.1) * sympy.sqrt(2)) == 0
    assert sympy.nsimplify(x0) != x0  # what the slice used to be placed at
    dom = checkers.Domain("slice_at_sqrt2", (("x", 0.0, 1.0), ("y", -1.0, 1.0), ("a", SQRT2, SQRT2)), lambda v: v)
    assert checkers.check_identity(lhs, rhs, dom).verdict != "proved"


# -- 4. branch pinning compared a pinned value with an exact box end's double ----------------------------------------
# pin_fact dismisses a sub-box ("outside") when the value a combination pins lies outside it; the ends were read with
# sympy.Rational, which takes an ExactConstant end π as its double fl(π) < π, so y = π was "outside" [3, π] and a
# sub-box holding the combination's only point would have been dismissed (the replay of pinning uses the same
# function). Fix: an ExactConstant end is compared as its exact number.
def test_a_pinned_value_at_an_exact_end_is_inside_the_box():
    ys = sympy.Symbol("y", real=True)
    assert 3 <= sympy.pi <= sympy.pi  # ground truth: y = π lies in [3, π]
    names = {ys: 0}
    conds = [(ys - sympy.pi, branches.interval_zero())]
    cache: dict = {}

    def enclose(e, b):
        return checkers._enclosure_of(e, names, b, cache)

    fact, _ = checkers.pin_fact(conds, [sympy.Integer(1)], names, [(3.0, PI), (PI, PI)], enclose, {})
    assert fact != "outside"
    assert fact is None  # not dismissed: 1 ≠ 0 on the slice y = π
