"""check_smoothness's rarest paths (issue 17 item 5, session 13: branch coverage of verify/).

A breakpoint where an operation of the tape leaves its domain of analyticity (tan at its pole, acosh at 1), an
fmod, a floor or a branch condition whose argument has no arb enclosure (Γ(1/3): no arb rule), and a condition
that is exactly 0 although arb cannot show it (sin²1 + cos²1 − 1, shown 0 by sympy): branches of
:func:`checkers._require_analytic`, :class:`checkers._OneSidedArithmetic` and :func:`checkers._number_sign` the
mutmut selection did not reach (coverage with ``--cov-branch``). The whole evidence dict is asserted; the scope and
method texts are the ones ``test_evidence_whole_smoothness.py`` builds from their parts.
"""

from __future__ import annotations

import casadi as ca
import pytest
import sympy

from tests.verify.test_evidence_whole_smoothness import METHOD, SCOPE_NEAR
from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers

X, C = ca.SX.sym("x"), ca.SX.sym("c")
GAMMA = interpreter.ExactConstant("g", sympy.gamma(sympy.Rational(1, 3)))  # ≈ 2.679; no arb rule for Γ


def _f(expr):
    return ca.Function("f", [X, C], [expr], ["x", "c"], ["o"])


def _not_proved(b, why, params):
    """The record of a breakpoint left unsettled: no derivative compared, the verdict inconclusive."""
    return {
        "variable": "x",
        "params": params,
        "claimed_order": 0,
        "order_found": None,  # a breakpoint is unsettled
        "breakpoints": [{"breakpoint": b, "continuous_derivatives": None, "unsettled": why}],
        "scope": SCOPE_NEAR,
        "method": METHOD,
        "not_proved": why,
    }


@pytest.mark.parametrize(
    ("expr", "b", "shown", "why"),
    [
        # tan x at x = π/2 exactly (an ExactConstant breakpoint): tan needs cos² > 0 there; cos(π/2)² = 0
        (ca.tan(X), interpreter.ExactConstant("halfpi", sympy.pi / 2), 1.5708, "tan at a pole (x)"),
        # acosh x at x = 1: acosh is analytic only for an argument > 1; 1 − 1 = 0
        (ca.acosh(X), 1.0, 1.0, "acosh of x, not > 1"),
    ],
)
def test_an_operation_at_the_edge_of_its_domain_leaves_the_breakpoint_unsettled(expr, b, shown, why):
    # the value at the breakpoint itself (side 0) is the first branch read: "an operation of the tape at num(b)"
    # (π/2 = 1.5707963… to 6 digits: 1.5708), the condition 0 is exactly rational 0, not > 0
    r = checkers.check_smoothness(_f(expr), "x", [b], {"c": 0.0}, 0)
    assert r.verdict == "inconclusive" and r.counterexample is None
    text = f"an operation of the tape at {shown}: {why} fails at the breakpoint (0 is not > 0)"
    assert r.evidence == _not_proved(shown, text, {"c": 0.0})


def test_fmod_leaves_the_breakpoint_unsettled():
    # fmod's branches are not decided by the smoothness checker at all: the first fmod read raises
    r = checkers.check_smoothness(_f(ca.fmod(X, 2)), "x", [1.0], {"c": 0.0}, 0)
    assert r.verdict == "inconclusive"
    why = "fmod in the tape: its branches are not decided by the smoothness checker"
    assert r.evidence == _not_proved(1.0, why, {"c": 0.0})


def test_a_floor_without_an_enclosure_leaves_the_breakpoint_unsettled():
    # x + floor(c), c = Γ(1/3): the floor's argument has no arb enclosure, so no integer can be chosen
    r = checkers.check_smoothness(_f(X + ca.floor(C)), "x", [1.0], {"c": GAMMA}, 0)
    assert r.verdict == "inconclusive"
    assert r.evidence == _not_proved(1.0, "floor of gamma(1/3): no enclosure at the breakpoint", {"c": "g"})


def test_a_condition_without_an_enclosure_leaves_the_breakpoint_unsettled():
    # fmax(x − c, 0) at 1 with c = Γ(1/3): the sign of the condition 1 − Γ(1/3) at the breakpoint has no arb
    # enclosure (no rule for Γ), and it is not shown 0: unsettled (Γ(1/3) ≈ 2.68, but no exact sign is claimed)
    r = checkers.check_smoothness(_f(ca.fmax(X - C, 0)), "x", [1.0], {"c": GAMMA}, 0)
    assert r.verdict == "inconclusive"
    why = (
        "branch condition (fmax) on x - gamma(1/3) at the breakpoint: 1 - gamma(1/3) has no arb enclosure (not finite"
        " and real, or no arb rule)"
    )
    assert r.evidence == _not_proved(1.0, why, {"c": "g"})


def test_a_condition_arb_cannot_sign_but_sympy_shows_zero():
    """fmax(x − c, 0) at 1 with c = sin²1 + cos²1 (= 1, not written as 1): at the breakpoint the condition
    1 − c is exactly 0, which arb cannot show (its enclosure holds 0) but sympy does (sin² + cos² = 1): the sign is
    0, so fmax takes x − c at b. Left of 1: x − c < 0 (derivative 1 > 0, times side −1), branch 0: derivatives
    [0, 0]. Right: x − c, derivatives [1 − c, 1] = [0, 1] (1 − c shown simplified as 0). f(b) = 1 − c = 0 agrees
    with both limits (0 = 0 by the same sympy zero), the first derivatives 0 and 1 differ (exact rationals): C⁰,
    not C¹, so claimed order 0 is proved with the jump of derivative 1 in the record."""
    one = interpreter.ExactConstant("one", sympy.sin(1) ** 2 + sympy.cos(1) ** 2)
    assert checkers._number_sign(1 - one.exact)[0] == 0  # the premise: the zero path of _number_sign
    r = checkers.check_smoothness(_f(ca.fmax(X - C, 0)), "x", [1.0], {"c": one}, 0)
    assert r.verdict == "proved" and r.counterexample is None
    jump = {
        "at": "derivative 1: left vs right limit",
        "derivative": 1,
        "left": "0",
        "right": "1",
        "how": "exact rational",
        "left_value": 0.0,
        "right_value": 1.0,
    }
    bp = {"breakpoint": 1.0, "value": "0", "left": ["0", "0"], "right": ["0", "1"], "jump": jump}
    assert r.evidence == {
        "variable": "x",
        "params": {"c": "one"},
        "claimed_order": 0,
        "order_found": 0,
        "breakpoints": [bp | {"continuous_derivatives": 0}],
        "scope": SCOPE_NEAR,
        "method": METHOD,
    }


def test_a_condition_that_is_identically_zero_is_settled_by_sympy():
    """x + fmax(g, 0) at 1/2 with g = sin 2x − 2 sin x cos x (≡ 0, written so that neither CasADi nor sympy folds
    it): at the breakpoint g and each of its first 8 derivatives is a hidden zero (arb cannot sign them, sympy shows
    each 0), so the one-sided sign of g is that of no derivative; sympy then shows g ≡ 0 itself, so g's sign is 0 on
    both sides and fmax takes g there: the branch x + g on both sides, f(1/2) = 1/2 + g(1/2) = 1/2, derivatives
    1 + g' = 1 and g'' = 0. Everything agrees up to order claimed + 1 = 2: C² found, C¹ proved."""
    g = ca.sin(2 * X) - 2 * ca.sin(X) * ca.cos(X)
    f = ca.Function("f", [X], [X + ca.fmax(g, 0)], ["x"], ["o"])
    r = checkers.check_smoothness(f, "x", [0.5], {}, 1)
    assert r.verdict == "proved" and r.counterexample is None
    bp = {"breakpoint": 0.5, "value": "1/2", "left": ["1/2", "1", "0"], "right": ["1/2", "1", "0"]}
    assert r.evidence == {
        "variable": "x",
        "params": {},
        "claimed_order": 1,
        "order_found": 2,
        "breakpoints": [bp | {"continuous_derivatives": 2}],
        "scope": SCOPE_NEAR,
        "method": METHOD,
    }


def test_a_piece_beside_an_unsettled_breakpoint_is_not_glued():
    """fmod(x, 2) on [0.5, 1.5] with the breakpoint 1: the breakpoint is unsettled (fmod, above), so neither piece
    can be glued to its one-sided branch; each piece records that, on the glue's narrowest width (half of
    L/2^24, L = 0.5: 2^-26 = 1.49012e-08), and its interior — [0.5, 1 − 2^-26] and [1 + 2^-26, 1.5], shown to
    6 digits as [0.5, 1] and [1, 1.5] — is one branch (x/2 lies in [1/4, 1/2) or (1/2, 3/4]: fmod's floor 0 on the
    first box). Not settled, so no order is found: inconclusive, for the breakpoint's reason."""
    why = "fmod in the tape: its branches are not decided by the smoothness checker"
    r = checkers.check_smoothness(_f(ca.fmod(X, 2)), "x", [1.0], {"c": 0.0}, 0, domain=(0.5, 1.5))
    assert r.verdict == "inconclusive"
    assert r.evidence["order_found"] is None and r.evidence["not_proved"] == why

    def piece(lo, hi, side):
        where = f"{side} of the breakpoint 1.0"
        return {
            "piece": [lo, hi],
            "near": [],
            "undecided": [
                {"where": where, "width": 1.49012e-08, "why": f"the one-sided branch {where} is not settled ({why})"}
            ],
            "interior": {"from": lo, "to": hi, "boxes": 1},
            "settled": False,
        }

    assert r.evidence["pieces"] == [piece(0.5, 1.0, "left"), piece(1.0, 1.5, "right")]
