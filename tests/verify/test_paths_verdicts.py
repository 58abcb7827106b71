"""Verdict paths of check_identity and check_inequality the mutmut selection did not pin (issue 17 item 5,
session 13: branch coverage of verify/).

* An identity refuted on the slice of the box where sympy's form is undefined but the tape is not (session 12's
  seed-5 survivor check_identity 716 renamed that evidence's key "counterexample": no test looked at it).
* An inequality whose best point is g > 0 at 50 digits only — rounding noise, not a violation (the "unstable"
  screen, and the note it leaves).

The whole evidence dict is asserted, every value worked out in the comments.
"""

from __future__ import annotations

import casadi as ca

from wheelbot_cas.verify import checkers

Y, X = ca.SX.sym("y"), ca.SX.sym("x")
CERTIFIED = "lhs and rhs enclosures disjoint at the point (interval arithmetic)"


def test_identity_refuted_on_the_slice_where_sympys_form_is_undefined():
    """cos(atan2(y, x)) ≡ −cos(atan2(−y, −x)) on [−1, 2]², −y and −x written (1 − y) − 1, (1 − x) − 1 (+0.0 at 0).

    Off the origin both sides are x/√(x² + y²): the samples (corners, face centres, centre (0.5, 0.5), random: none
    at the origin) agree to the digits (max error below NOISE). The only branch operations are the two atan2s'
    sides of their cut: the shortcut proves the difference 0 symbolically on every side at once (the cover is
    skipped, one group). sympy's atan2 is undefined at Y = X = 0: the condition pins y = x = 0, inside the box, so
    that slice is checked as its own domain (x, y fixed at 0; min(50, 200) = 50 points). There the tape gives
    cos(atan2(0, 0)) = cos 0 = 1 and −cos(atan2(+0, +0)) = −1: refuted with relative error |1 − (−1)| / 1 = 2,
    before any symbolic stage (the slice's 'symbolic' is None). The slice's counterexample is the claim's."""
    sq = checkers.Domain("sq", (("y", -1.0, 2.0), ("x", -1.0, 2.0)), lambda v: dict(v), "x, y in [-1, 2]")
    yn, xn = (1 - Y) - 1, (1 - X) - 1
    lhs = ca.Function("L", [Y, X], [ca.cos(ca.atan2(Y, X))], ["y", "x"], ["o"])
    rhs = ca.Function("R", [Y, X], [-ca.cos(ca.atan2(yn, xn))], ["y", "x"], ["o"])
    r = checkers.check_identity(lhs, rhs, sq, n_points=50)
    assert r.verdict == "refuted"
    assert r.counterexample == {"y": 0.0, "x": 0.0}
    ev = r.evidence
    cex = ev["counterexample"]
    assert set(cex) == {"point", "lhs", "rhs", "rel_error", "digits", "certified"}
    assert cex["point"] == {"y": 0.0, "x": 0.0}
    assert [float(v) for v in cex["lhs"]] == [1.0] and [float(v) for v in cex["rhs"]] == [-1.0]
    assert cex["rel_error"] == 2.0 and cex["digits"] == [50, 100] and cex["certified"] == CERTIFIED
    assert {k: v for k, v in ev.items() if k != "counterexample"} == {
        "points": 50,
        "digits": 50,
        "domain": {"name": "sq", "box": {"y": [-1.0, 2.0], "x": [-1.0, 2.0]}, "description": "x, y in [-1, 2]"},
        "max_rel_error": f"< {checkers.NOISE:g}",
        "branch_cover": {"branch_operations": 2, "skipped": checkers.SIDES_ONLY},
        "branch_groups": 1,
        "undefined_in_sympy_slices": [
            {"slice": {"y": [0.0, 0.0], "x": [0.0, 0.0]}, "verdict": "refuted", "symbolic": None}
        ],
        "found_by": "the slice of the box where sympy's form is undefined but the tape is not",
    }


def test_inequality_positive_at_one_precision_only_is_noise():
    """g = t·x − (1 − (1 − t·x)), t = 1e-55, on [1, 2] (g ≡ 0 over the reals; CasADi keeps the nested subtraction).

    Doubles: 1 − t·x rounds to 1, so g = t·x, largest at the corner x = 2 (2e-55 < 1e-12: max_g shown as 0, margin
    0); IPOPT cannot do better than that sample (g increases with x), so the sample is the best point. At 50 digits
    (about 166 bits) 1 − 2e-55 (2e-55 ≈ 2^-181) still rounds to 1: g = 2e-55 > 0, but |g| < NOISE = 1e-30 is shown
    as a bound only. At 100 digits 1 − t·x is exact (t·x has 53 bits at exponent −181: 235 bits < 332), g = 0: not
    stable under twice the digits ("unstable"), so no counterexample, the note says rounding; no branch operation,
    nothing undefined, no prover asked: holds-numerically."""
    t = 1e-55
    g = ca.Function("g", [X], [t * X - (1 - (1 - t * X))], ["x"], ["g"])
    dom = checkers.Domain("Crafted Box", (("x", 1.0, 2.0),), lambda v: v, "x in [1.0, 2.0]")
    r = checkers.check_inequality(g, dom, n_samples=50, n_starts=2, prover=None)
    assert r.verdict == "holds-numerically" and r.counterexample is None
    assert r.evidence == {
        "samples": 50,
        "starts": 2,
        "max_g": 0.0,
        "max_g_hp": f"|g| < {checkers.NOISE:g}",
        "argmax": {"x": 2.0},
        "domain": {"name": "Crafted Box", "box": {"x": [1.0, 2.0]}, "description": "x in [1.0, 2.0]"},
        "note": "max g = 0 within rounding (g > 0 at one precision only: not stable under twice the digits)",
        "margin": 0.0,
    }


def test_smoothness_left_open_by_a_bounded_or_an_unbounded_difference():
    """fmax(x, 0)·c at 0, claimed C¹, c = h = atan ½ + atan ⅓ − π/4 (= 0, hidden from sympy and arb) or c = h·e^100000.

    Left of 0 the branch is 0 (derivatives 0, 0, 0), right of it x·c (0, c, 0), f(0) = 0: derivative 1 compares 0
    with c, whose sign is not settled (its 1024-bit enclosure holds 0, sympy does not show it 0): undecided, so
    C⁰ shown and C¹ open. For c = h the enclosure bounds |c| by about 2^-1024 (< 1e-300): holds-numerically, the
    bound in the record. For c = h·e^100000 the enclosure's ends are about 2^(144 000 − 1024), beyond the 2^16-bit
    Fractions: no bound, so nothing says the difference is small: inconclusive."""
    import sympy

    from wheelbot_cas.tape import interpreter

    h = sympy.atan(sympy.Rational(1, 2)) + sympy.atan(sympy.Rational(1, 3)) - sympy.pi / 4
    f = ca.Function("f", [X, Y], [ca.fmax(X, 0) * Y], ["x", "c"], ["o"])
    for c, verdict in ((h, "holds-numerically"), (h * sympy.exp(10**5), "inconclusive")):
        r = checkers.check_smoothness(f, "x", [0.0], {"c": interpreter.ExactConstant("k", c)}, 1)
        assert r.verdict == verdict
        ev = r.evidence
        assert set(ev) == {"variable", "params", "claimed_order", "order_found", "breakpoints", "scope", "method"} | {
            "not_proved"
        }
        assert ev["order_found"] == 0 and ev["claimed_order"] == 1 and ev["params"] == {"c": "k"}
        (bp,) = ev["breakpoints"]
        assert set(bp) == {"breakpoint", "value", "left", "right", "continuous_derivatives", "undecided"}
        assert bp["value"] == "0" and bp["left"] == ["0", "0", "0"] and bp["continuous_derivatives"] == 0
        und = bp["undecided"]
        assert ev["not_proved"] == und
        assert und["at"] == "derivative 1: left vs right limit" and und["derivative"] == 1 and und["left"] == "0"
        if verdict == "inconclusive":
            assert und["difference_bound"] is None
        else:
            assert float(und["difference_bound"]) < 1e-300
