"""Soundness of checkers.check_smoothness: which branch is read beside a breakpoint, and how it is read.

Each test builds a small CasADi function whose smoothness at a breakpoint is known by hand and
checks the verdict: true joins (with decimal constants, exact breakpoints, touching conditions)
must be proved, false ones refuted with two different values, and joins the checker cannot settle
must end neither proved nor refuted.
"""

import math

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.tape.interpreter import PI
from wheelbot_cas.verify import checkers

x = ca.SX.sym("x")
p = ca.SX.sym("pi")


def _fn(expr, with_pi=False):
    ins, names = ([x, p], ["x", "pi"]) if with_pi else ([x], ["x"])
    return ca.Function("f", ins, [expr], names, ["out"])


@pytest.mark.parametrize("b", [0.1, 0.3, 1e-3, 2.7])
def test_a_true_c2_join_at_a_decimal_breakpoint_is_proved(b):
    # fmax(x - b, 0)^3: C² at b (derivatives 0, 0, 0 on both sides), the third jumps (0 vs 6); x - b is exactly 0
    # at the breakpoint's double, however b reads in decimal
    f = _fn(ca.fmax(x - b, 0) ** 3)
    ok = checkers.check_smoothness(f, "x", [b], {}, 2)
    assert ok.verdict == "proved" and ok.evidence["order_found"] == 2
    bad = checkers.check_smoothness(f, "x", [b], {}, 3)
    assert bad.verdict == "refuted"
    cex = bad.evidence["counterexample"]
    assert cex["derivative"] == 3 and {cex["left_value"], cex["right_value"]} == {0.0, 6.0}


def test_a_kink_at_a_decimal_breakpoint_is_c0_not_c1():
    f = _fn(ca.fabs(x - 0.1))
    assert checkers.check_smoothness(f, "x", [0.1], {}, 0).verdict == "proved"
    bad = checkers.check_smoothness(f, "x", [0.1], {}, 1)
    assert bad.verdict == "refuted"
    assert sorted([bad.evidence["counterexample"]["left_value"], bad.evidence["counterexample"]["right_value"]]) == [
        -1.0,
        1.0,
    ]


def test_a_removable_discontinuity_is_refuted():
    """Both one-sided limits are 0 but f(0) = 1: f is not continuous at 0 (the value at b counts)."""
    f = _fn(ca.if_else(x == 0, 1, 0))
    assert float(f(0.0)) == 1 and float(f(1e-300)) == 0  # ground truth
    r = checkers.check_smoothness(f, "x", [0.0], {}, 0)
    assert r.verdict == "refuted" and r.evidence["order_found"] == -1
    assert r.evidence["counterexample"]["value_at_breakpoint_value"] == 1.0


def test_a_branch_condition_that_touches_zero_is_settled_by_its_derivatives():
    """x³ > 0 vanishes at 0 with its first two derivatives: its sign on each side comes from the third."""
    f = _fn(ca.if_else(x**3 > 0, x**2, 0))  # x² right of 0, 0 left of it: C¹, not C²
    assert checkers.check_smoothness(f, "x", [0.0], {}, 1).verdict == "proved"
    bad = checkers.check_smoothness(f, "x", [0.0], {}, 2)
    assert bad.verdict == "refuted" and bad.evidence["counterexample"]["derivative"] == 2


def test_a_narrow_branch_left_of_the_breakpoint_is_seen():
    """The mirror of a branch narrower than any sampling offset: f = 1 on (-1e-12, 0), 0 elsewhere."""
    f = _fn(ca.if_else(ca.logic_and(x < 0, x > -1e-12), 1, 0))
    assert float(f(-1e-13)) == 1  # ground truth: f jumps at 0 from the left
    r = checkers.check_smoothness(f, "x", [0.0], {}, 0)
    assert r.verdict == "refuted" and r.evidence["counterexample"]["derivative"] == 0


def test_an_exact_breakpoint_is_not_its_double():
    """fmax(sin x, 0) is C⁰, not C¹, at π; at the double fl(π) < π, sin > 0 on both sides: smooth there."""
    f = _fn(ca.fmax(ca.sin(x), 0))
    assert checkers.check_smoothness(f, "x", [PI], {}, 0).verdict == "proved"
    bad = checkers.check_smoothness(f, "x", [PI], {}, 1)
    assert bad.verdict == "refuted" and bad.evidence["counterexample"]["derivative"] == 1
    assert checkers.check_smoothness(f, "x", [math.pi], {}, 3).verdict == "proved"


def test_pi_as_an_exact_input_makes_a_join_exact_that_the_double_breaks():
    """sin(πx/2) meets 1 at x = 1 with π exact (C¹: derivative 0 on both sides); with ca.pi it misses by ~1e-32."""
    exact = _fn(ca.if_else(x <= 1, ca.sin(p * x / 2), 1), with_pi=True)
    r = checkers.check_smoothness(exact, "x", [1.0], {"pi": PI}, 1)
    assert r.verdict == "proved", r.evidence
    double = _fn(ca.if_else(x <= 1, ca.sin(ca.pi * x / 2), 1))
    assert float(double(1.0)) == 1.0  # in doubles the join looks exact
    bad = checkers.check_smoothness(double, "x", [1.0], {}, 0)
    assert bad.verdict == "refuted" and bad.evidence["order_found"] == -1


def test_a_non_analytic_branch_is_never_proved():
    """x^(3/2) right of 0 is C¹ but not C² there; its derivatives at 0 are not limits of a branch analytic at 0."""
    f = _fn(ca.if_else(x <= 0, 0, ca.sqrt(x) ** 3))
    r = checkers.check_smoothness(f, "x", [0.0], {}, 2)
    assert r.verdict == "inconclusive"
    assert "power" in r.evidence["not_proved"]
    with pytest.raises(checkers.UnsettledBranch, match="power"):
        checkers.one_sided_derivatives(f, "x", 0.0, {}, 2, +1)


def test_a_branch_condition_with_an_unprovable_zero_is_inconclusive():
    """atan(x/2) + atan(x/3) − π/4 is exactly 0 at x = 1, which sympy cannot show: the side is not settled."""
    g = ca.atan(x / 2) + ca.atan(x / 3) - p / 4
    f = _fn(ca.if_else(g <= 0, 0, 1), with_pi=True)  # jumps at 1 (g is increasing): neither proved nor refuted
    r = checkers.check_smoothness(f, "x", [1.0], {"pi": PI}, 0)
    assert r.verdict == "inconclusive"
    assert "not settled" in str(r.evidence["not_proved"]) or "holds 0" in str(r.evidence["not_proved"])


def test_one_sided_derivatives_are_exact_limits():
    # e^x right of 0.5 (the double), 0 left: the right limits are e^fl(0.5) exactly, the left ones 0
    f = _fn(ca.if_else(x <= 0.5, 0, ca.exp(x)))
    right = checkers.one_sided_derivatives(f, "x", 0.5, {}, 2, +1)
    assert all(sympy.simplify(v - sympy.exp(sympy.Rational(1, 2))) == 0 for v in right)
    assert checkers.one_sided_derivatives(f, "x", 0.5, {}, 2, -1) == [0, 0, 0]
    assert np.isclose(float(right[0]), math.exp(0.5))


def test_a_missing_input_value_is_a_clear_error():
    f = ca.Function("f", [x, p], [x * p], ["x", "a"], ["out"])
    with pytest.raises(ValueError, match="'a'"):
        checkers.check_smoothness(f, "x", [0.0], {}, 0)
    with pytest.raises(ValueError, match="'z'"):
        checkers.check_smoothness(f, "z", [0.0], {"a": 1.0}, 0)


def test_atan2_across_its_cut_jumps_by_two_pi():
    f = _fn(ca.atan2(x, -1))  # y = x crosses 0 with x = -1 < 0: -π from below, π at and above
    r = checkers.check_smoothness(f, "x", [0.0], {}, 0)
    assert r.verdict == "refuted"
    cex = r.evidence["counterexample"]
    assert sorted([cex["value_at_breakpoint_value"], cex["left_limit_value"]]) == [-3.14159, 3.14159]
    assert checkers.check_smoothness(_fn(ca.atan2(x, 1)), "x", [0.0], {}, 3).verdict == "proved"


def test_floor_is_settled_on_each_side():
    f = _fn(ca.floor(x))
    r = checkers.check_smoothness(f, "x", [1.0], {}, 0)
    assert r.verdict == "refuted" and r.evidence["order_found"] == -1
    assert checkers.check_smoothness(f, "x", [0.5], {}, 3).verdict == "proved"  # constant 0 around 0.5
