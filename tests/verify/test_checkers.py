"""The checkers on toy claims whose truth is known."""

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.tape import interpreter, intervals
from wheelbot_cas.verify import checkers

x, y = ca.SX.sym("x"), ca.SX.sym("y")
BOX = checkers.Domain("box", (("x", -2.0, 2.0), ("y", -1.0, 3.0)), lambda v: v)


def fn(expr, name="f"):
    return ca.Function(name, [x, y], [expr], ["x", "y"], ["out"])


def test_exact_constant_is_the_doubles_binary_value():
    from fractions import Fraction

    assert interpreter.exact_constant(np.pi) == sympy.Rational(Fraction(np.pi)) != sympy.pi
    assert interpreter.exact_constant(0.2) == sympy.Rational(Fraction(0.2)) != sympy.Rational(1, 5)
    assert interpreter.exact_constant(0.375) == sympy.Rational(3, 8)
    # the readable guess survives for printing only
    assert interpreter.display_constant(np.pi) == sympy.pi
    assert interpreter.display_constant(np.pi**2 / 2) == sympy.pi**2 / 2
    assert interpreter.display_constant(7e-05) == sympy.Rational(7, 100000)


def test_a_constant_one_ulp_from_pi_is_not_pi():
    f = fn(x * 3.1415926535897936)
    g = fn(x * ca.pi)
    r = checkers.check_identity(f, g, BOX, n_points=100)
    assert r.verdict == "refuted" and r.counterexample is not None


def test_exact_pi_as_an_input():
    from wheelbot_cas.verify import PI, check_identity

    p = ca.SX.sym("pi")
    f = ca.Function("f", [x, p], [ca.sin(p * x) ** 2 + ca.cos(p * x) ** 2], ["x", "pi"], ["out"])
    one = ca.Function("one", [x, p], [ca.SX(1)], ["x", "pi"], ["out"])
    assert check_identity(f, one, {"x": (0.0, 1.0), "pi": PI}).verdict == "proved"
    s = ca.Function("s", [p], [ca.sin(p)], ["pi"], ["out"])
    z = ca.Function("z", [p], [ca.SX(0)], ["pi"], ["out"])
    assert check_identity(s, z, {"pi": PI}).verdict == "proved"  # sin(π) = 0 exactly
    sf = ca.Function("sf", [x], [ca.sin(x * ca.pi)], ["x"], ["out"])
    zf = ca.Function("zf", [x], [ca.SX(0)], ["x"], ["out"])
    assert check_identity(sf, zf, {"x": (1.0, 1.0)}).verdict == "refuted"  # sin(fl(π)) ≈ 1.2e-16


def test_tape_mp_matches_casadi():
    f = fn(ca.if_else(x > y, ca.sin(x) * ca.atan2(y, x), ca.tanh(y) / (1 + x**2)) + ca.fmax(x, y) ** 3)
    for p in [(0.3, -0.7), (-1.2, 2.5)]:
        mp = interpreter.evaluate_mp(f, [[p[0]], [p[1]]])[0][0]
        assert abs(float(mp) - float(f(*p))) < 1e-14


def test_identity_true_is_proved():
    r = checkers.check_identity(fn(ca.sin(x) ** 2 + ca.cos(x) ** 2), fn(1 + 0 * x), BOX, n_points=200)
    assert r.verdict == "proved"
    r = checkers.check_identity(fn((x + y) ** 2), fn(x**2 + 2 * x * y + y**2), BOX, n_points=200)
    assert r.verdict == "proved"


def test_identity_false_is_refuted_with_point():
    r = checkers.check_identity(fn(ca.sin(2 * x)), fn(2 * ca.sin(x)), BOX, n_points=200)
    assert r.verdict == "refuted"
    p = r.evidence["counterexample"]["point"]
    assert abs(np.sin(2 * p["x"]) - 2 * np.sin(p["x"])) > 1e-6


def test_identity_tiny_difference_is_caught():
    # differs by 1e-12 relative: double precision would call it equal, 50 digits does not
    r = checkers.check_identity(fn(x**2 + 1), fn((x**2 + 1) * (1 + 1e-12)), BOX, n_points=100)
    assert r.verdict == "refuted"


def test_identity_branchwise_proof():
    box = checkers.Domain("box", (("x", -2.0, 3.0), ("y", -1.0, 3.0)), lambda v: v)  # no sample at the kink x = 0
    r = checkers.check_identity(fn(ca.if_else(x > 0, x, -x) * ca.fabs(x)), fn(x**2), box, n_points=200)
    assert r.verdict == "proved"
    assert r.evidence["branch_groups"] >= 2 and r.evidence["branch_cover"]["uncovered_volume_fraction"] == 0


def test_inequality_true_holds_false_refuted():
    r = checkers.check_inequality(fn(-(x**2) - y**2), BOX, n_samples=300, prover=None)
    assert r.verdict == "holds-numerically" and "proof" not in r.evidence
    assert 0 <= r.evidence["margin"] < 1e-9  # IPOPT finds the maximum 0 at the origin
    unit = checkers.Domain("unit", (("x", 0.0, 1.0), ("y", 0.0, 0.0)), lambda v: v)
    r = checkers.check_inequality(fn(x - x**2 - 0.2), unit, n_samples=50)  # max 0.05 at x = 1/2
    assert r.verdict == "refuted"
    assert abs(r.evidence["counterexample"]["point"]["x"] - 0.5) < 1e-3


def test_inequality_prover_hook_needs_evidence_and_a_hold():
    """A prover's proof turns a hold into `proved`; it is never asked once a counterexample exists."""
    asked = []

    def corner_prover(g, domain):  # toy: g = x - 2 is increasing in x, so its max is at the upper corner
        asked.append(domain.name)
        top = float(g(*domain.hi))
        return {"proved": top <= 0, "method": "monotone in x: max at the upper corner", "max": top}

    unit = checkers.Domain("unit", (("x", 0.0, 1.0), ("y", 0.0, 0.0)), lambda v: v)
    r = checkers.check_inequality(fn(x - 2), unit, n_samples=50, prover=corner_prover)
    assert r.verdict == "proved" and r.evidence["proof"]["max"] == -1.0
    r = checkers.check_inequality(fn(x - 2), unit, n_samples=50, prover=lambda g, d: None)
    assert r.verdict == "holds-numerically"
    r = checkers.check_inequality(fn(x - 2), unit, n_samples=50, prover=lambda g, d: {"proved": False, "boxes": 3})
    assert r.verdict == "holds-numerically" and r.evidence["proof"]["boxes"] == 3
    asked.clear()
    r = checkers.check_inequality(fn(x - 0.5), unit, n_samples=50, prover=corner_prover)
    assert r.verdict == "refuted" and asked == []
    with pytest.raises(TypeError, match="evidence"):
        checkers.check_inequality(fn(x - 2), unit, n_samples=50, prover=lambda g, d: True)
    with pytest.raises(TypeError, match="proved"):
        checkers.check_inequality(fn(x - 2), unit, n_samples=50, prover=lambda g, d: {"max": -1.0})


def _smoothstep(poly):
    f = ca.if_else(x < 0, 0, ca.if_else(x > 1, 1, poly))
    return ca.Function("s", [x, y], [f], ["x", "y"], ["s"])


@pytest.mark.parametrize(
    "poly, order",
    [(3 * x**2 - 2 * x**3, 1), (6 * x**5 - 15 * x**4 + 10 * x**3, 2), (x, 0)],
)
def test_smoothness_of_smoothsteps(poly, order):
    f = _smoothstep(poly)
    ok = checkers.check_smoothness(f, "x", [0.0, 1.0], {"y": 0.0}, order)
    assert ok.verdict == "proved" and ok.evidence["order_found"] == order
    bad = checkers.check_smoothness(f, "x", [0.0, 1.0], {"y": 0.0}, order + 1)
    assert bad.verdict == "refuted"
    assert bad.evidence["counterexample"]["derivative"] == order + 1


def test_smoothness_of_a_jump():
    f = ca.Function("j", [x, y], [ca.if_else(x < 0, 0, 1 + x)], ["x", "y"], ["j"])
    r = checkers.check_smoothness(f, "x", [0.0], {"y": 0.0}, 0)
    assert r.verdict == "refuted" and r.evidence["order_found"] == -1


def test_runs_and_relations():
    ok = checkers.RunOutcome("a", True, False, 2.0, 0.0, {})
    stuck = checkers.RunOutcome("b", False, True, 2.0, 3.0, {})
    moving = checkers.RunOutcome("c", False, False, 2.0, 3.0, {})
    close = checkers.RunOutcome("d", True, False, 0.5, 0.0, {})
    assert checkers.check_runs([ok]).verdict == "holds-numerically"
    assert checkers.check_runs([ok, stuck]).verdict == "refuted"
    assert checkers.check_runs([ok, moving]).verdict == "inconclusive"
    assert checkers.check_runs([ok, close], clearance=1.0).verdict == "refuted"
    assert checkers.check_runs([ok, close], clearance=0.1).verdict == "holds-numerically"
    rel = [("a < b", lambda v: v["a"] < v["b"])]
    assert checkers.check_relations({"a": 1.0, "b": 2.0}, rel).verdict == "holds-numerically"
    assert checkers.check_relations({"a": 3.0, "b": 2.0}, rel).verdict == "refuted"


def test_combine():
    p, h, r = checkers.Result("proved"), checkers.Result("holds-numerically"), checkers.Result("refuted")
    assert checkers.combine({"a": p, "b": p}).verdict == "proved"
    assert checkers.combine({"a": p, "b": h}).verdict == "holds-numerically"
    assert checkers.combine({"a": p, "b": r}).verdict == "refuted"


def test_bound_along_runs():
    ok = checkers.check_bound_along({"a": np.array([0.1, -0.5]), "b": np.array([0.2])}, {"a": 0.6, "b": 0.3})
    assert ok.verdict == "holds-numerically" and abs(ok.evidence["margin"] - 0.1) < 1e-12
    bad = checkers.check_bound_along({"a": np.array([0.1, -0.7])}, {"a": 0.6})
    assert bad.verdict == "refuted" and bad.evidence["counterexample"]["sample"] == 1


def test_is_zero_in_transcendental_atoms():
    a, b = sympy.symbols("a b", real=True)
    e = sympy.exp(sympy.sin(a)) * (1 + b) / sympy.sqrt(a**2 + 1)
    ok, how = checkers.is_zero(
        e - sympy.exp(sympy.sin(a)) / sympy.sqrt(a**2 + 1) - b * sympy.exp(sympy.sin(a)) / sympy.sqrt(1 + a**2)
    )
    assert ok and how == "rational in its transcendental atoms"
    ok, _ = checkers.is_zero(sympy.exp(a) - sympy.exp(b))
    assert not ok


def test_identity_counterexample_is_the_worst_point_when_some_points_are_not_finite():
    # sqrt(x) is NaN for x < 0 (about half the box); the mismatch 1e-12 is below the double screen,
    # so the counterexample comes from the high-precision pass, which must skip the NaN points
    # without losing track of which error belongs to which point
    lhs, rhs = fn(ca.sqrt(x) * (1 + 1e-12) + y), fn(ca.sqrt(x) + y)
    r = checkers.check_identity(lhs, rhs, BOX, n_points=200)
    assert r.verdict == "refuted" and r.evidence["non_finite_points"] > 0
    cex = r.evidence["counterexample"]
    assert cex["rel_error"] == pytest.approx(r.evidence["max_rel_error"], rel=1e-2)
    assert cex["point"]["x"] >= 0


def test_sign_is_part_of_the_branch_signature():
    # a proof on the branch of one point must not cover points where sign(x) differs
    box = checkers.Domain("box", (("x", -2.0, 3.0), ("y", -1.0, 3.0)), lambda v: v)
    r = checkers.check_identity(fn(ca.sign(x) * x), fn(ca.sqrt(x**2)), box, n_points=100)
    assert r.verdict == "proved"  # sign(x)·x = |x| = √(x²) on every branch, sign(0) = 0 included
    assert r.evidence["branch_groups"] >= 2
    f = fn(ca.sign(x))
    rec_pos, rec_neg = [], []
    with interpreter.hp_context(50):
        interpreter.evaluate_hp(f, [[1.0], [0.0]], record=rec_pos)
        interpreter.evaluate_hp(f, [[-1.0], [0.0]], record=rec_neg)
    assert rec_pos != rec_neg


@pytest.mark.parametrize(
    "samples, bound, word",
    [({}, {}, "no runs"), ({"a": np.array([0.1])}, {}, "'a' has no bound"), ({"a": np.array([])}, {"a": 1.0}, "'a'")],
)
def test_bound_along_rejects_missing_data(samples, bound, word):
    with pytest.raises(ValueError, match=word):
        checkers.check_bound_along(samples, bound)


@pytest.mark.parametrize(
    "call",
    [lambda: checkers.combine({}), lambda: checkers.check_runs([]), lambda: checkers.check_relations({"a": 1.0}, [])],
)
def test_no_verdict_without_anything_checked(call):
    with pytest.raises(ValueError, match="a verdict needs at least one"):
        call()


def test_is_zero_modulo_the_relations_between_atoms():
    """sin² + cos² = 1, sin/cos of atan2 and (√A)² = A prove true identities and no false ones."""
    a, b = sympy.Symbol("a", real=True), sympy.Symbol("b", real=True)
    d = sympy.Symbol("d", positive=True)
    r = sympy.sqrt(a**2 + b**2)
    true = [
        sympy.sin(sympy.atan2(b, a) + a) * r - b * sympy.cos(a) - a * sympy.sin(a),
        sympy.cos(sympy.atan2(-d * sympy.sin(b), -d * sympy.cos(b)) - b + a) + sympy.cos(a),  # atan2 = b + π
        sympy.sin(a) ** 4 + 2 * sympy.sin(a) ** 2 * sympy.cos(a) ** 2 + sympy.cos(a) ** 4 - 1,
        sympy.exp(a * (sympy.sin(b) ** 2 + sympy.cos(b) ** 2)) - sympy.exp(a),
        sympy.sqrt(d**2 * sympy.sin(b) ** 2 + d**2 * sympy.cos(b) ** 2) - d,
        sympy.cos(sympy.atan2(b, a)) / sympy.sqrt(sympy.sin(sympy.atan2(b, a)) ** 2 + sympy.cos(sympy.atan2(b, a)) ** 2)
        - a / r,
    ]
    for e in true:
        assert e != 0 and checkers._zero_modulo_relations(e), e
        assert checkers.is_zero(e)[0], e
    assert "modulo" in checkers.is_zero(true[1])[1]  # the cheaper rational-in-atoms step does not see it
    false = [
        sympy.sin(a) ** 2 - sympy.cos(a) ** 2,
        sympy.cos(sympy.atan2(b, a)) * r - b,
        sympy.sqrt(a**2) - a,  # |a| - a
        sympy.sqrt(a**2 + b**2) - a - b,
        sympy.exp(sympy.sin(b) ** 2) - sympy.exp(sympy.cos(b) ** 2),
        sympy.sin(sympy.atan2(b, a)) - b,
    ]
    for e in false:
        assert not checkers._zero_modulo_relations(e), e
        assert not checkers.is_zero(e)[0], e


def test_identity_with_one_side_undefined_where_the_other_is_defined_is_refuted():
    # the mutation survivor dsdot#0: sqrt of a negative number on the whole box, no point with both sides finite
    lhs, rhs = fn(ca.sqrt(-(x**2 + y**2 + 0.5))), fn(ca.sqrt(x**2 + y**2 + 0.5))
    r = checkers.check_identity(lhs, rhs, BOX, n_points=100)
    assert r.verdict == "refuted" and r.evidence["non_finite_points"] == 100
    p = r.counterexample
    assert BOX.lo[0] <= p["x"] <= BOX.hi[0] and BOX.lo[1] <= p["y"] <= BOX.hi[1]
    assert np.isnan(float(lhs(p["x"], p["y"]))) and np.isfinite(float(rhs(p["x"], p["y"])))
    # the audit's words for it name the count, the point and both sides' values (audit.evidence_text)
    from wheelbot_cas.verify import audit

    c = r.evidence["counterexample"]
    line = audit.evidence_text(r.evidence, r.verdict)[-1]
    assert line.startswith("- 100 of 100 points not finite; at ")
    for part in (f"x = {p['x']:.6g}, y = {p['y']:.6g}", "printed = nan", f"derived = {c['rhs'][0]}", c["certified"]):
        assert part in line, part
    # the same, the undefined side on the right: the rule is symmetric
    assert checkers.check_identity(rhs, lhs, BOX, n_points=100).verdict == "refuted"


def test_both_sides_undefined_or_an_undefined_value_that_does_not_reach_the_output_is_no_refutation():
    # both sides NaN on x < 0 and equal elsewhere: not refuted (proved or left open, never refuted)
    r = checkers.check_identity(fn(ca.sqrt(x) + y), fn(y + ca.sqrt(x)), BOX, n_points=100)
    assert r.verdict != "refuted"
    # fmin(NaN, v) is v in C: a NaN argument of fmin is no proof that the output is undefined
    g = ca.Function("g", [x, y], [ca.fmin(ca.sqrt(-1 - x**2), y), y], ["x", "y"], ["l", "r"])
    assert intervals.certify_undefined(g, [0.5, 1.0]) is None
    # if_else picks the defined branch at x = 0.5: no certificate there; at x = 3 the undefined one is taken
    h = ca.Function("h", [x, y], [ca.if_else(x > 2, ca.sqrt(-1 - x**2), y), y], ["x", "y"], ["l", "r"])
    assert intervals.certify_undefined(h, [0.5, 1.0]) is None
    # at x = 3 the branch taken (x > 2 certainly true) is √(−10): certainly no real value (since session 13; until
    # then "may be", as for a condition the enclosures do not decide)
    assert intervals.certify_undefined(h, [3.0, 1.0]) == 0
    # a condition that is itself no real number (if_else(√(−1 − x²), …)): may be, not certain, and no crash
    c = ca.sqrt(-1 - x**2)
    hc = ca.Function("hc", [x, y], [ca.if_else(c, c, y), y], ["x", "y"], ["l", "r"])
    assert intervals.certify_undefined(hc, [3.0, 1.0]) is None
    k = ca.Function("k", [x, y], [ca.sqrt(-1 - x**2) * (y - 1) + y, y], ["x", "y"], ["l", "r"])
    assert intervals.certify_undefined(k, [0.5, 1.0]) == 0  # NaN · 0 is NaN: × and + are strict


def test_point_dict_rounds_to_8_digits_and_zeroes_only_below_1e_9():
    """A shown point: 8 significant digits, |v| < 1e-9 as 0 (optimiser noise), 1e-9 itself kept."""
    dom = checkers.Domain("four", (("a", -1.0, 1.0), ("b", -1.0, 1.0), ("c", -1.0, 1.0), ("d", -1.0, 1.0)), dict)
    shown = checkers._point_dict(dom, [1e-9, -1e-9, 9.99e-10, 0.123456789])
    assert shown == {"a": 1e-9, "b": -1e-9, "c": 0.0, "d": 0.12345679}
