"""The whole evidence dict of check_smoothness on crafted functions (issue 17 item 5, verify/ part A).

c·|x| (a kink: C⁰, not C¹) and fmax(x, 0)² (C¹, not C²) at the breakpoint 0, with and without a domain, and
fmax(x, 0)² + [x > 0.5] (a switch not listed): every key of the evidence, every derivative worked out by hand
(the comments), the scope and method texts built from their parts.
"""

from __future__ import annotations

import casadi as ca
import pytest

from wheelbot_cas.verify import checkers

X, C = ca.SX.sym("x"), ca.SX.sym("c")
SCOPE_NEAR = (
    "C^k across the listed breakpoints, on a neighbourhood of each only (no domain given):"
    " nothing is shown between them"
)
METHOD = (
    "the tape's branch on each side of a breakpoint, every branch condition's sign there settled exactly (tape "
    "constants are their doubles); sympy derivatives at the breakpoint, differences shown 0 by sympy or nonzero by "
    "arb enclosures"
)
METHOD_PIECES = (
    "; each piece: the tape in interval arithmetic (every operation strictly inside its domain, every branch "
    "decided) on boxes covering it, and within a width of a breakpoint the breakpoint's one-sided branch, each "
    "condition's first nonzero derivative there enclosed away from 0 by arb balls on that width"
)


def _scope_on(a, b):
    return (
        f"C^k on [{a}, {b}]: C^k across each listed breakpoint, and on each open piece between the breakpoints and the"
        " domain's ends one branch of the tape (no branch operation changes its outcome) with every operation strictly"
        " inside its domain (analytic)"
    )


def _f(expr):
    return ca.Function("f", [X, C], [expr], ["x", "c"], ["o"])


def _jump(j, left, right, lv, rv):
    return {
        "at": f"derivative {j}: left vs right limit",
        "derivative": j,
        "left": left,
        "right": right,
        "how": "exact rational",
        "left_value": lv,
        "right_value": rv,
    }


# c|x| with c = 5/2: value 0 at 0; left branch −c·x: derivatives 0, −5/2, 0; right c·x: 0, 5/2, 0
KINK_JUMP = _jump(1, "-5/2", "5/2", -2.5, 2.5)


@pytest.mark.parametrize(
    ("order", "verdict", "left", "right"),
    [
        (0, "proved", ["0", "-5/2"], ["0", "5/2"]),  # derivatives 0 … claimed + 1 = 1
        (1, "refuted", ["0", "-5/2", "0"], ["0", "5/2", "0"]),  # 0 … 2
    ],
)
def test_kink_whole_evidence(order, verdict, left, right):
    r = checkers.check_smoothness(_f(C * ca.fabs(X)), "x", [0.0], {"c": 2.5}, order)
    assert r.verdict == verdict and r.counterexample is None
    bp = {"breakpoint": 0.0, "value": "0", "left": left, "right": right, "jump": KINK_JUMP, "continuous_derivatives": 0}
    expected = {
        "variable": "x",
        "params": {"c": 2.5},
        "claimed_order": order,
        "order_found": 0,  # f and the one-sided limits agree (0); the first derivatives differ
        "breakpoints": [bp],
        "scope": SCOPE_NEAR,
        "method": METHOD,
    }
    if verdict == "refuted":
        # the jump at order 1 ≤ claimed 1: the counterexample is the jump with its breakpoint
        expected["counterexample"] = KINK_JUMP | {"breakpoint": 0.0}
    assert r.evidence == expected


def _near(side, conditions):
    # the piece's length is 1: the first width tried is 1/2^3 = 0.125 (GLUE_SHIFTS[0] = 3); fmax's comparison of x
    # with 0 is 0 at the breakpoint, its first derivative 1 is away from 0: highest derivative used 1
    return {
        "breakpoint": 0.0,
        "side": side,
        "width": 0.125,
        "conditions": conditions,
        "highest_derivative_used": 1,
        "operations_in_domain": 0,
    }


# fmax(x, 0)²: left branch 0 (derivatives 0, 0, 0), right x² (0, 0, 2): C¹, the jump at order 2 > claimed 1
SQ_BP = {
    "breakpoint": 0.0,
    "value": "0",
    "left": ["0", "0", "0"],
    "right": ["0", "0", "2"],
    "jump": _jump(2, "0", "2", 0.0, 2.0),
    "continuous_derivatives": 1,
}


def test_c1_on_a_domain_whole_evidence():
    assert checkers.GLUE_SHIFTS[0] == 3
    r = checkers.check_smoothness(_f(ca.fmax(X, 0) ** 2), "x", [0.0], {"c": 2.5}, 1, domain=(-1.0, 1.0))
    assert r.verdict == "proved"
    assert r.evidence == {
        "variable": "x",
        "params": {"c": 2.5},
        "claimed_order": 1,
        "order_found": 1,
        "breakpoints": [SQ_BP],
        "scope": _scope_on(-1.0, 1.0),
        "method": METHOD + METHOD_PIECES,
        "pieces": [
            # the interior: from the domain end to the glued width's half, 0.125 / 2 = 0.0625 from the breakpoint,
            # one analytic box (no branch changes on [−1, −1/16] nor on [1/16, 1])
            {
                "piece": [-1.0, 0.0],
                "near": [_near("left", 1)],
                "interior": {"from": -1.0, "to": -0.0625, "boxes": 1},
                "settled": True,
            },
            {
                "piece": [0.0, 1.0],
                "near": [_near("right", 1)],
                "interior": {"from": 0.0625, "to": 1.0, "boxes": 1},
                "settled": True,
            },
        ],
    }


def test_an_unlisted_switch_leaves_the_piece_open():
    # fmax(x, 0)² + [x > 0.5]: a second condition beside 0 (x − 0.5 < 0 near 0: enclosed away from 0, order 0),
    # and inside (0, 1) the tape switches at 0.5: that piece is not one branch, so nothing is proved
    r = checkers.check_smoothness(_f(ca.fmax(X, 0) ** 2 + (X > 0.5)), "x", [0.0], {"c": 2.5}, 1, domain=(-1.0, 1.0))
    assert r.verdict == "inconclusive"
    ev = r.evidence
    assert set(ev) == {
        "variable",
        "params",
        "claimed_order",
        "order_found",
        "breakpoints",
        "scope",
        "method",
        "pieces",
        "not_proved",
    }
    assert ev["order_found"] is None  # a piece is not settled
    assert (
        ev["breakpoints"] == [SQ_BP] and ev["scope"] == _scope_on(-1.0, 1.0) and ev["method"] == METHOD + METHOD_PIECES
    )
    left, right = ev["pieces"]
    assert left == {
        "piece": [-1.0, 0.0],
        "near": [_near("left", 2)],
        "interior": {"from": -1.0, "to": -0.0625, "boxes": 1},
        "settled": True,
    }
    assert set(right) == {"piece", "near", "undecided", "interior", "settled"}
    assert right["piece"] == [0.0, 1.0] and right["near"] == [_near("right", 2)] and right["settled"] is False
    assert right["interior"]["from"] == 0.0625 and right["interior"]["to"] == 1.0 and right["interior"]["boxes"] > 1
    (und,) = right["undecided"]
    assert set(und) == {"where", "why"}
    u, v = (float(t) for t in und["where"].removeprefix("between ").split(" and "))
    assert 0.0625 <= u < 0.5 < v <= 1.0  # the two branches' sample points lie on either side of the switch
    assert und["why"] == (
        f"the tape takes one branch at {u:g} and another at {v:g}, inside the piece: a switch not among the breakpoints"
    )
    assert ev["not_proved"] == {"piece": [0.0, 1.0], **und}


def test_exact_constant_param_is_shown_by_name():
    from wheelbot_cas.tape import interpreter

    r = checkers.check_smoothness(_f(C * ca.fabs(X)), "x", [0.0], {"c": interpreter.PI}, 0)
    assert r.evidence["params"] == {"c": interpreter.PI.name}
    bp = r.evidence["breakpoints"][0]
    assert bp["left"] == ["0", "-pi"] and bp["right"] == ["0", "pi"]
    assert bp["jump"]["left_value"] == -3.14159 and bp["jump"]["right_value"] == 3.14159  # 6 digits


@pytest.mark.parametrize(
    ("domain", "message"),
    [
        ((1.0,), "check_smoothness: domain must be a pair (a, b), got (1.0,)"),
        ((1.0, -1.0), "check_smoothness: domain (1.0, -1.0): need a < b"),
        ((0.0, 1.0), "check_smoothness: breakpoint 0.0 is not strictly inside (0.0, 1.0)"),
    ],
)
def test_domain_refusals(domain, message):
    with pytest.raises(ValueError) as e:
        checkers.check_smoothness(_f(C * ca.fabs(X)), "x", [0.0], {"c": 2.5}, 0, domain=domain)
    assert str(e.value) == message


def test_a_breakpoint_listed_twice():
    with pytest.raises(ValueError) as e:
        checkers.check_smoothness(_f(C * ca.fabs(X)), "x", [0.0, 0.0], {"c": 2.5}, 0, domain=(-1.0, 1.0))
    assert str(e.value) == "check_smoothness: breakpoint 0.0 is listed twice"
