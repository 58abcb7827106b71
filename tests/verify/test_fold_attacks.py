"""Adversarial tests of the verifier's soundness (session 7 review ``hunt``): special values, rebuilt tapes, bad input.

Each test states an attack and asserts the *sound* outcome: never ``proved`` for a statement the tape violates at a
point of the box, ``refuted`` only with a real counterexample, and a clear error for a malformed box. A test that
finds a hole is added as a strict xfail whose reason says what is wrong and where, until the hole is fixed; the
holes the review found are fixed (session 7), so every test here is a regression test, and the others document
attacks the verifier withstood (so that a regression is seen). Ground truth is the Function itself evaluated by
CasADi in double precision at a double of the box (and, where it matters, the checkers' own 50/100-digit MPFR
evaluation).
"""

import copy
import json
import math

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import certificates, check_identity, check_inequality, checkers


def _fn(name, box, build):
    """A Function of the box's variables (named like them) with the one output ``build(v)``."""
    v = {n: ca.SX.sym(n) for n in box}
    return ca.Function(name, [v[n] for n in box], [ca.SX(build(v))], list(box), ["out"])


def _at(f, box, point) -> float:
    return float(f(*[point[n] for n in box]))


def _hp(f, box, point, dps=50) -> float:
    """``f`` at ``point`` in the checkers' own high-precision arithmetic (MPFR through gmpy2, or mpmath)."""
    with interpreter.hp_context(dps):
        return float(interpreter.evaluate_hp(f, [[point[n]] for n in box], dps=dps)[0][0])


# -- signed zero on atan2's cut ------------------------------------------------------------------------------------
#: C's atan2(±0, x < 0) is ±π: the side of the cut depends on the sign of a zero. CasADi's doubles and the checkers'
#: MPFR (gmpy2 has signed zeros) follow C; the interval arithmetic (mpmath: one zero) and sympy read the tape in real
#: arithmetic, where -(y − 0.3) and 0.3 − y are the same number 0 at y = 0.3 and atan2(0, x < 0) = π.
CUT = {"x": (-2.0, -1.0), "y": (-1.0, 1.0)}
#: The verdicts are about the formulas over the real numbers (README, "Real numbers, not IEEE doubles"): there
#: −(y − 0.3) and 0.3 − y are the same 0 at y = 0.3, and atan2(0, x < 0) = π. The review (session 7) found that the
#: tape's doubles differ on the cut; the decision is to keep the real reading, to say so in the README, and to say in
#: an inequality's evidence when the high-precision screen sees a violation that interval arithmetic (real numbers)
#: does not certify. These tests pin that documented behaviour (they would catch a change of semantics either way).


def test_atan2_of_a_negated_zero_is_identical_over_the_reals_though_not_in_doubles():
    lhs = _fn("lhs", CUT, lambda v: ca.atan2(-(v["y"] - 0.3), v["x"]))
    rhs = _fn("rhs", CUT, lambda v: ca.atan2(0.3 - v["y"], v["x"]))
    p = {"x": -1.5, "y": 0.3}
    assert _at(lhs, CUT, p) == -math.pi and _at(rhs, CUT, p) == math.pi  # the doubles differ (IEEE −0) …
    assert _hp(lhs, CUT, p) < 0 < _hp(rhs, CUT, p)  # … and so does the checkers' own MPFR screen
    assert check_identity(lhs, rhs, CUT).verdict == "proved"  # over the reals the two sides are one formula


def test_a_violation_only_at_a_negated_zero_is_noted_and_the_real_reading_proved():
    box = {"x": (-2.0, -1.0), "y": (-1.0, 0.0)}
    g = _fn("g", box, lambda v: -ca.atan2(-v["y"], v["x"]))
    corner = {"x": -1.5, "y": 0.0}
    assert _at(g, box, corner) == math.pi and _hp(g, box, corner, 100) > 3  # doubles: g = π > 0 at y = −0 …
    r = check_inequality(g, box)
    assert r.verdict == "proved", r.evidence  # … over the reals g = −π there, and g ≤ 0 on the box
    assert "interval arithmetic does not certify" in r.evidence["note"] and "signed zero" in r.evidence["note"]


def test_atan2_on_the_cut_with_a_positive_zero_is_proved():
    """The companion: 0.3 − y on both sides (the same zero) is a true identity, and proved."""
    lhs = _fn("lhs", CUT, lambda v: ca.atan2(0.3 - v["y"], v["x"]))
    rhs = _fn("rhs", CUT, lambda v: ca.atan2((0.3 - v["y"]) * 1.0, v["x"]))
    assert check_identity(lhs, rhs, CUT).verdict in ("proved", "holds-numerically")


def test_atan2_at_the_origin_with_signed_zeros_is_not_proved():
    """atan2(y, −x) vs atan2(y, (1 − x) − 1) on the quadrant: C gives atan2(+0, −0) = π against atan2(+0, +0) = 0 at
    the origin; the checker reads both as 0 there (its convention), but must not prove the slice it cannot certify."""
    box = {"x": (0.0, 1.0), "y": (0.0, 1.0)}
    lhs = _fn("lhs", box, lambda v: ca.atan2(v["y"], -v["x"]))
    rhs = _fn("rhs", box, lambda v: ca.atan2(v["y"], (1 - v["x"]) - 1))
    assert _at(lhs, box, {"x": 0.0, "y": 0.0}) != _at(rhs, box, {"x": 0.0, "y": 0.0})
    assert check_identity(lhs, rhs, box).verdict != "proved"


# -- certificate replay: a box resting on a lemma ---------------------------------------------------------------------
#: found by this review (certificates._replay compared a lemma's domain on the free variables only); fixed on main
#: in 2f2f80b: this is its regression test
def test_replay_rejects_a_lemma_about_another_value_of_a_fixed_input():
    """A box may rest on a lemma certificate "about the same tape whose domain contains the box"; the containment
    must hold for every input, the fixed ones included. Here the lemma proves x − a ≤ 0 with a = 2 and the doctored
    certificate claims x − a ≤ 0 with a = 0.5 (false at x = 1) from it."""
    x, a = ca.SX.sym("x"), ca.SX.sym("a")
    g = ca.Function("g", [x, a], [x - a], ["x", "a"], ["out"])
    true_dom = checkers.Domain("d", (("x", 0.0, 1.0), ("a", 2.0, 2.0)), lambda v: dict(v))
    false_dom = checkers.Domain("d", (("x", 0.0, 1.0), ("a", 0.5, 0.5)), lambda v: dict(v))
    with certificates.collect() as log:
        assert checkers.check_inequality(g, true_dom).verdict == "proved"
    lemma = json.loads(json.dumps(certificates.documents({"toy": log})["toy-0"]))
    assert checkers.check_inequality(g, false_dom).verdict == "refuted"  # ground truth: the claim is false
    G = false_dom.compose(g)
    assert certificates.tape_hash(G) == lemma["tape_sha256"]  # the same tape: a is an input, its value the domain's
    fake = copy.deepcopy(lemma)
    fake.update(
        id="toy-1", index=1, domain=certificates._domain_text(false_dom), boxes=[{"cell": {}, "lemma": "toy-0"}]
    )
    with pytest.raises(certificates.ReplayError):
        certificates.replay_certificate(fake, G, false_dom, resolve=lambda cid: lemma)


# -- a box with an exact end: the samples must stay inside it -------------------------------------------------------
#: x ∈ [π, 4] with π exact (README, "Check your own formula": a box end may be an ExactConstant). Its double
#: fl(π) = 3.141592653589793 is *below* π, outside the box; Domain.points puts the box corners and face centres at
#: the doubles of the ends, and the counterexample is certified at that double.
OUTSIDE = (
    "a box end that is an ExactConstant is sampled at its double: fl(pi) < pi lies outside x in [pi, 4], and the "
    "checker certifies a 'counterexample' there (Domain.points uses float(lo); exact_point keeps the exact number "
    "only for a fixed input; refute_at / violation never check that the point lies in the exact box)"
)


def test_a_true_inequality_on_a_box_with_an_exact_lower_end_is_not_refuted():
    from wheelbot_cas.verify import PI

    x, p = ca.SX.sym("x"), ca.SX.sym("pi")
    g = ca.Function("g", [x, p], [p - x], ["x", "pi"], ["out"])  # π − x ≤ 0 for every x ≥ π: true
    r = check_inequality(g, {"x": (PI, 4.0), "pi": PI})
    assert r.verdict != "refuted", r.evidence.get("counterexample")


def test_a_true_identity_on_a_box_with_an_exact_lower_end_is_not_refuted():
    from wheelbot_cas.verify import PI

    x, p = ca.SX.sym("x"), ca.SX.sym("pi")
    lhs = ca.Function("lhs", [x, p], [ca.if_else(x >= p, 1, 0)], ["x", "pi"], ["out"])  # 1 on all of [π, 4]
    rhs = ca.Function("rhs", [x, p], [ca.SX(1)], ["x", "pi"], ["out"])
    r = check_identity(lhs, rhs, {"x": (PI, 4.0), "pi": PI})
    assert r.verdict != "refuted", r.evidence.get("counterexample")


def test_a_false_inequality_on_a_box_with_an_exact_end_is_refuted_inside():
    """The companion: x − π − 0.5 ≤ 0 on [π, 4] is false at x = 4; the counterexample lies in the box."""
    from wheelbot_cas.verify import PI

    x, p = ca.SX.sym("x"), ca.SX.sym("pi")
    g = ca.Function("g", [x, p], [x - p - 0.5], ["x", "pi"], ["out"])
    r = check_inequality(g, {"x": (PI, 4.0), "pi": PI})
    assert r.verdict == "refuted" and r.counterexample["x"] > math.pi


# -- bad boxes: a clear error, never a verdict ----------------------------------------------------------------------
def test_an_infinite_box_end_is_a_clear_error():
    g = _fn("g", {"x": 0}, lambda v: v["x"])
    with pytest.raises(ValueError, match="x"):
        check_inequality(g, {"x": (-math.inf, math.inf)})


@pytest.mark.parametrize("lo, hi", [(1.0, -1.0), (math.nan, 1.0)])
def test_a_domain_with_a_reversed_or_nan_range_is_a_clear_error(lo, hi):
    f = _fn("f", {"x": 0}, lambda v: v["x"])
    g = _fn("g", {"x": 0}, lambda v: v["x"] * v["x"])
    with pytest.raises(ValueError, match="x"):
        checkers.check_identity(f, g, checkers.Domain("bad", (("x", lo, hi),), lambda v: dict(v)))


def test_public_box_with_a_reversed_or_nan_range_is_a_clear_error():
    f = _fn("f", {"x": 0}, lambda v: v["x"])
    for r in ((1.0, -1.0), (math.nan, 1.0), (0.0, math.nan)):
        with pytest.raises(ValueError, match="x"):
            check_identity(f, f, {"x": r})


# -- the replay's arb arithmetic: sin/cos of a large argument --------------------------------------------------------
#: ArbIntervalArithmetic._periodic looks for the extrema of sin/cos in [lo, hi] at π·phase + 2πk for k between
#: floor(float(lo.mid()) / (2·math.pi)) − 1 and ceil(float(hi.mid()) / (2·math.pi)) + 1: in doubles. At lo = 1e22 the
#: double quotient is off by ~1e5 periods, so no candidate lies in [lo, hi] and the enclosure is the hull of the two
#: endpoint values: sin on [1e22, 1e22 + 6] is "enclosed" in [−0.96, −0.85] although it reaches 0.9999995.
#: Found by this review; fixed on main in 2f2f80b (the period indices are computed in arb): regression tests.
LARGE_ARG = (
    "arb_intervals.ArbIntervalArithmetic._periodic computes the period index k of the extrema in double "
    "precision (float(x.mid()) / (2*math.pi)): for an argument near 1e22 it is off by ~1e5 periods and the "
    "maximum of sin inside the interval is missed"
)


def _sin_far():
    x = ca.SX.sym("x")
    g = ca.Function("g", [x], [ca.sin(x + 1e22) - 0.9], ["x"], ["out"])  # max ≈ +0.1 on [0, 6]: false
    dom = checkers.Domain("d", (("x", 0.0, 6.0),), lambda v: dict(v))
    return g, dom, dom.compose(g)


def _hp_max(G, lo, hi, n=600):
    with interpreter.hp_context(50):
        return max(float(interpreter.evaluate_hp(G, [[lo + (hi - lo) * k / n]], dps=50)[0][0]) for k in range(n + 1))


def test_arb_encloses_sin_of_a_large_argument():
    from wheelbot_cas.tape import arb_intervals

    _, _, G = _sin_far()
    assert _hp_max(G, 0.0, 6.0) > 0.09  # ground truth at 50 digits (1e22 + x is exact there)
    hi = arb_intervals.enclose_arb(G, [(0.0, 6.0)])[0][0][1]
    assert hi >= 0.09


def test_replay_rejects_a_certificate_of_a_false_inequality_with_a_large_sine_argument():
    g, dom, G = _sin_far()
    assert _hp_max(G, 0.0, 6.0) > 0.09  # ground truth: g ≤ 0 is false
    cert = {
        "format": certificates.FORMAT,
        "id": "toy-0",
        "claim": "toy",
        "index": 0,
        "function": G.name(),
        "statement": "g <= 0",
        "tape_sha256": certificates.tape_hash(G),
        "domain": certificates._domain_text(dom),
        "prover": {"arithmetic": "doctored", "prec": 100},
        "boxes": [{"cell": {}, "upper": certificates.dyadic_text(-1)}],
    }
    with pytest.raises(certificates.ReplayError):
        certificates.replay_certificate(cert, G, dom)


def test_the_prover_does_not_prove_the_false_inequality_with_a_large_sine_argument():
    """mpmath's interval sine reduces the argument exactly: the prover itself is not fooled."""
    g, dom, _ = _sin_far()
    assert checkers.check_inequality(g, dom).verdict != "proved"


# -- two exact ends within one double -------------------------------------------------------------------------------
def test_a_box_between_two_exact_ends_within_one_double_is_not_read_as_a_point():
    import sympy

    from wheelbot_cas.verify import PI, ExactConstant

    x, p = ca.SX.sym("x"), ca.SX.sym("pi")
    hi = ExactConstant("pi_plus", sympy.pi + sympy.Rational(1, 10**20))
    assert float(hi) == float(PI) and hi.exact > PI.exact  # a box of positive width holding no double
    lhs = ca.Function("lhs", [x, p], [ca.if_else(x > p, 1, 0)], ["x", "pi"], ["out"])  # 1 on (π, π + 1e-20]
    rhs = ca.Function("rhs", [x, p], [ca.SX(0)], ["x", "pi"], ["out"])
    with pytest.raises(ValueError, match="holds at most one double"):  # a clear error, never a verdict
        check_identity(lhs, rhs, {"x": (PI, hi), "pi": PI})


# -- smoothness: the branch beside a breakpoint ----------------------------------------------------------------------
def test_a_jump_next_to_the_breakpoint_is_not_proved_continuous():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.if_else(x <= 0, 0, ca.if_else(x < 5e-7, 1, 0))], ["x"], ["out"])
    assert float(f(-1e-9)) == 0 and float(f(1e-9)) == 1  # ground truth: f jumps at 0
    assert checkers.check_smoothness(f, "x", [0.0], {}, 0).verdict == "refuted"


def test_a_jump_at_the_breakpoint_is_refuted():
    """The companion: the same jump with the right-hand branch wider than the offset is refuted."""
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.if_else(x <= 0, 0, 1)], ["x"], ["out"])
    assert checkers.check_smoothness(f, "x", [0.0], {}, 0).verdict == "refuted"


def test_a_continuous_join_that_sympy_cannot_simplify_is_not_refuted():
    x = ca.SX.sym("x")
    # atan(x/2) + atan(x/3) = atan(x) at x = 1 (both π/4): f is continuous at 1
    f = ca.Function("f", [x], [ca.if_else(x <= 1, ca.atan(x / 2) + ca.atan(x / 3), ca.atan(x))], ["x"], ["out"])
    assert abs(float(f(1.0)) - float(f(np.nextafter(1.0, 2.0)))) < 1e-15  # ground truth
    assert checkers.check_smoothness(f, "x", [1.0], {}, 0).verdict != "refuted"


# -- NaN inside fmin: C's fmin(NaN, y) = y ---------------------------------------------------------------------------
def test_fmin_dropping_a_nan_is_not_holds_numerically():
    box = {"x": (-1.0, -0.5)}
    g = _fn("g", box, lambda v: ca.fmin(ca.sqrt(v["x"]), 1))
    assert _at(g, box, {"x": -0.7}) == 1.0 and _hp(g, box, {"x": -0.7}) == 1.0  # ground truth
    assert check_inequality(g, box).verdict in ("refuted", "inconclusive")


def test_fmin_argument_order_with_a_nan_is_c_s():
    """C's fmin(1, NaN) is 1, like fmin(NaN, 1); the checkers' high-precision interpreter must agree with CasADi
    whichever side the NaN is on."""
    box = {"x": (-1.0, -0.5)}
    first = _fn("g", box, lambda v: ca.fmin(ca.sqrt(v["x"]), 1))
    second = _fn("g", box, lambda v: ca.fmin(1, ca.sqrt(v["x"])))
    p = {"x": -0.7}
    assert _at(first, box, p) == _at(second, box, p) == 1.0  # ground truth (CasADi)
    assert _hp(first, box, p) == 1.0
    assert _hp(second, box, p) == 1.0


# -- the reported counterexample must lie in the box ------------------------------------------------------------------
@pytest.mark.parametrize("lo", [0.123456781, 1e-10])
def test_a_refutation_reports_a_point_of_the_box(lo):
    box = {"x": (lo, 0.2)}
    g = _fn("g", box, lambda v: 0.5 - v["x"])  # false everywhere on the box
    r = check_inequality(g, box)
    assert r.verdict == "refuted"
    assert lo <= r.counterexample["x"] <= 0.2, r.counterexample
    lhs, rhs = _fn("lhs", box, lambda v: v["x"]), _fn("rhs", box, lambda v: v["x"] + 1)
    r = check_identity(lhs, rhs, box)
    assert r.verdict == "refuted"
    assert lo <= r.counterexample["x"] <= 0.2, r.counterexample


# -- an ExactConstant that is exactly 0 but not recognised as 0 by sympy -----------------------------------------------
def test_a_hidden_zero_exact_constant_is_enclosed_with_its_value():
    import sympy

    from wheelbot_cas.verify import ExactConstant

    zero = ExactConstant("c", sympy.atan(sympy.Rational(1, 2)) + sympy.atan(sympy.Rational(1, 3)) - sympy.pi / 4)
    half, third = sympy.atan(sympy.Rational(1, 2)), sympy.atan(sympy.Rational(1, 3))
    assert sympy.expand_trig(sympy.tan(half + third)) == 1  # ground truth: the two angles (in (0, π/4)) sum to π/4
    x, c = ca.SX.sym("x"), ca.SX.sym("c")
    # with c = 0, g = 0.5 > 0 everywhere: g ≤ 0 is false (the factor exp(1290) only magnifies a wrong enclosure)
    g = ca.Function("g", [x, c], [0.5 - ca.fmin(ca.fabs(c) * ca.exp(1290 + x * x), 1)], ["x", "c"], ["out"])
    r = check_inequality(g, {"x": (0.0, 1.0), "c": zero})
    assert r.verdict != "proved", r.evidence


# -- huge boxes: the samples overflow ---------------------------------------------------------------------------------
@pytest.mark.parametrize("lo, hi", [(1e308, 1.7e308), (-1e308, 1e308)])
def test_domain_points_lie_in_a_huge_box(lo, hi):
    pts = checkers.Domain("huge", (("x", lo, hi),), lambda v: dict(v)).points(50)
    assert np.all((pts >= lo) & (pts <= hi)), pts[~((pts >= lo) & (pts <= hi))][:3]


def test_a_true_identity_on_a_huge_box_is_never_refuted():
    box = {"x": (1e308, 1.7e308)}
    lhs, rhs = _fn("lhs", box, lambda v: v["x"]), _fn("rhs", box, lambda v: (3 * v["x"] - v["x"]) / 2)
    assert check_identity(lhs, rhs, box).verdict != "refuted"


# -- a battery of identities with a known truth at kinks, integer boundaries and domain ends ---------------------------
def _battery():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    xy = {"y": (0.0, 1.0)}
    trunc = ca.if_else(x / y >= 0, ca.floor(x / y), ca.ceil(x / y))
    return (
        x,
        y,
        [
            # (name, lhs, rhs, box, true?)
            ("floor = x - fmod(x, 1) for x >= 0", ca.floor(x), x - ca.fmod(x, 1), {"x": (0.0, 2.0), **xy}, True),
            ("floor = x - fmod(x, 1) fails for x < 0", ca.floor(x), x - ca.fmod(x, 1), {"x": (-2.0, 2.0), **xy}, False),
            ("ceil(x) = -floor(-x)", ca.ceil(x), -ca.floor(-x), {"x": (-2.0, 2.0), **xy}, True),
            ("C's fmod is x - trunc(x/y) y", ca.fmod(x, y), x - y * trunc, {"x": (-3.0, 3.0), "y": (0.5, 2.0)}, True),
            ("fmod(x, -y) = fmod(x, y)", ca.fmod(x, -y), ca.fmod(x, y), {"x": (-3.0, 3.0), "y": (0.5, 2.0)}, True),
            ("pow(x, y) with y = 3 on negative x", ca.power(x, y), x * x * x, {"x": (-2.0, 2.0), "y": 3.0}, True),
            ("pow(x, y) with y = 0.5 is sqrt", ca.power(x, y), ca.sqrt(x), {"x": (0.0, 2.0), "y": 0.5}, True),
            ("sign(x) x = |x|", ca.sign(x) * x, ca.fabs(x), {"x": (-2.0, 2.0), **xy}, True),
            ("sign(x)^2 = 1 fails at 0", ca.sign(x) ** 2, ca.SX(1), {"x": (-2.0, 2.0), **xy}, False),
            (
                "atan2 is odd in y off the cut",
                ca.atan2(y, x) + ca.atan2(-y, x),
                ca.SX(0),
                {"x": (0.5, 2.0), "y": (-1.0, 1.0)},
                True,
            ),
            ("sqrt(x^2) = |x|", ca.sqrt(x * x), ca.fabs(x), {"x": (-2.0, 2.0), **xy}, True),
            ("fmin + fmax = x + y", ca.fmin(x, y) + ca.fmax(x, y), x + y, {"x": (-2.0, 2.0), "y": (-1.0, 1.0)}, True),
            ("exp(log x) = x fails for x <= 0", ca.exp(ca.log(x)), x, {"x": (-1.0, 1.0), **xy}, False),
            ("log(exp x) = x", ca.log(ca.exp(x)), x, {"x": (-1.0, 1.0), **xy}, True),
            ("tanh(atanh x) = x", ca.tanh(ca.atanh(x)), x, {"x": (-0.9, 0.9), **xy}, True),
            ("asin(sin x) = x fails beyond pi/2", ca.asin(ca.sin(x)), x, {"x": (-2.0, 2.0), **xy}, False),
        ],
    )


@pytest.mark.parametrize("k", range(16))
def test_battery_of_identities_at_kinks_and_integer_boundaries(k):
    """Never proved when false, never refuted when true (these all get the right verdict: attacks that failed)."""
    x, y, cases = _battery()
    name, lhs, rhs, box, true = cases[k]
    L = ca.Function("lhs", [x, y], [lhs], ["x", "y"], ["out"])
    R = ca.Function("rhs", [x, y], [rhs], ["x", "y"], ["out"])
    r = check_identity(L, R, box)
    assert r.verdict != ("refuted" if true else "proved"), (name, r.verdict)
    if not true:
        assert r.verdict == "refuted", (name, r.verdict)


def _inequalities():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    u = {"y": (0.0, 1.0)}
    return (
        x,
        y,
        [
            # (name, g, box, g <= 0 true?): jumps that a monotone face could step over, ties at a corner, tight maxima
            ("fmod(x, 1) reaches 0.99 below 1", ca.fmod(x, 1) - 0.99, {"x": (0.0, 1.5), **u}, False),
            ("fmod(x, 1) < 1", ca.fmod(x, 1) - 1, {"x": (0.0, 1.5), **u}, True),
            ("x - floor(x) reaches 0.999", x - ca.floor(x) - 0.999, {"x": (-3.0, 3.0), **u}, False),
            ("ceil(x) - x reaches 0.99", ca.ceil(x) - x - 0.99, {"x": (-2.0, 2.0), **u}, False),
            ("sign(x) y reaches 1", ca.sign(x) * y - 0.5, {"x": (-1.0, 1.0), **u}, False),
            ("a step at x = 0.3", ca.if_else(x > 0.3, 1, -1) + 0.1 * x, {"x": (-1.0, 1.0), **u}, False),
            ("a product tight at its corner", x * y - 0.9999, {"x": (0.0, 1.0), **u}, False),
            ("sqrt near its end", ca.sqrt(x) - 0.999, {"x": (0.0, 1.0), **u}, False),
            ("x(1 - x) just above its max", x * (1 - x) - 0.2499999, {"x": (0.0, 1.0), **u}, False),
            ("atan2 just below pi near the cut", ca.atan2(y, x) - 3.14, {"x": (-1.0, -0.5), **u}, False),
            ("atan2 <= 3.2", ca.atan2(y, x) - 3.2, {"x": (-1.0, 1.0), "y": (-1.0, 1.0)}, True),
            ("-|x - y| <= 0", -ca.fabs(x - y), {"x": (-1.0, 1.0), "y": (-1.0, 1.0)}, True),
            ("x(1 - x) <= 1/4 + 1e-12", x * (1 - x) - 0.25 - 1e-12, {"x": (0.0, 1.0), **u}, True),
        ],
    )


@pytest.mark.parametrize("k", range(13))
def test_battery_of_inequalities_across_jumps_and_tight_maxima(k):
    """Never proved when false, never refuted when true; the false ones are refuted (attacks that failed)."""
    x, y, cases = _inequalities()
    name, g, box, true = cases[k]
    r = check_inequality(ca.Function("g", [x, y], [g], ["x", "y"], ["out"]), box)
    assert r.verdict != ("refuted" if true else "proved"), (name, r.verdict)
    if not true:
        assert r.verdict == "refuted", (name, r.verdict)


# -- the mismatch threshold is relative to the largest value on the whole box ----------------------------------------
def test_a_difference_of_one_beside_huge_values_is_refuted():
    box = {"x": (0.0, 1.0)}
    big = lambda v: ca.if_else(v["x"] > 0.5, 1e300, 0)  # noqa: E731
    lhs = _fn("lhs", box, lambda v: v["x"] + big(v))
    rhs = _fn("rhs", box, lambda v: v["x"] + 1 + big(v))
    assert _at(lhs, box, {"x": 0.25}) == 0.25 and _at(rhs, box, {"x": 0.25}) == 1.25  # ground truth
    assert check_identity(lhs, rhs, box).verdict == "refuted"


def test_a_difference_of_one_beside_large_values_is_refuted():
    """The companion: with values up to 1e27 (the floor 1e15) the same difference is refuted."""
    box = {"x": (0.0, 1.0)}
    lhs = _fn("lhs", box, lambda v: v["x"] + 1e14 * ca.exp(30 * v["x"]))
    rhs = _fn("rhs", box, lambda v: v["x"] + 1 + 1e14 * ca.exp(30 * v["x"]))
    assert check_identity(lhs, rhs, box).verdict == "refuted"


DISPLAY = (
    "checkers.one_sided_derivatives reads the branches with interpreter.to_sympy(f, values, reference=ref), whose "
    "default constants='display' reads 0.1 as 1/10 and 3.1415926535897936 as pi (README: display constants are "
    "for printing only); constants='exact' is what a proof needs"
)


def test_a_continuous_clamp_at_a_decimal_breakpoint_is_not_refuted():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.if_else(x <= 0.1, x, 0.1)], ["x"], ["out"])  # x up to 0.1, then the same 0.1
    assert float(f(0.1)) == float(f(np.nextafter(0.1, 1.0))) == 0.1  # ground truth: no jump at the breakpoint
    assert checkers.check_smoothness(f, "x", [0.1], {}, 0).verdict != "refuted"


def test_a_jump_of_one_ulp_is_not_proved_continuous():
    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.if_else(x <= 1, x * ca.pi, 3.1415926535897936)], ["x"], ["out"])
    assert float(f(1.0)) != float(f(np.nextafter(1.0, 2.0)))  # ground truth: fl(π) on the left, one ulp more right
    assert checkers.check_smoothness(f, "x", [1.0], {}, 0).verdict == "refuted"


@pytest.mark.slow
def test_the_switch_h_smoothness_proof_does_not_rest_on_display_constants():
    import functools

    from wheelbot_cas.graph.fields import switch_h

    params = {"chi_a": 2.0, "chi_b": 1.0}
    shown = checkers.check_smoothness(switch_h(2), "chi", [1.0, 2.0], params, 2).verdict
    exact_read = functools.partial(interpreter.to_sympy, constants="exact")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(interpreter, "to_sympy", exact_read)
        exact = checkers.check_smoothness(switch_h(2), "chi", [1.0, 2.0], params, 2).verdict
    assert shown == exact, (shown, exact)


def test_a_true_tight_inequality_up_to_an_exact_end_is_not_refuted():
    import sympy

    from wheelbot_cas.verify import PI, ExactConstant

    x, q = ca.SX.sym("x"), ca.SX.sym("p16")
    g = ca.Function("g", [x, q], [x**16 - q], ["x", "p16"], ["out"])  # max 0 at x = π: true
    r = check_inequality(g, {"x": (3.0, PI), "p16": ExactConstant("p16", sympy.pi**16)})
    assert r.verdict != "refuted", r.evidence.get("counterexample")


def test_outputs_of_different_shapes_are_a_clear_error():
    """check_identity compared the outputs nonzero by nonzero (column-major) and never their shapes: a 4x1 vector was
    'proved' identical to the 2x2 matrix of the same entries (found in review; now a ValueError naming the shapes)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    entries = ca.vertcat(x, y, x * y, y)
    lhs = ca.Function("lhs", [x, y], [entries], ["x", "y"], ["out"])
    rhs = ca.Function("rhs", [x, y], [ca.reshape(entries, 2, 2)], ["x", "y"], ["out"])
    assert lhs.size_out(0) != rhs.size_out(0)  # ground truth: a 4x1 vector is not a 2x2 matrix
    with pytest.raises(ValueError):
        check_identity(lhs, rhs, {"x": (0.0, 1.0), "y": (0.0, 1.0)})


# -- floor/ceil of NaN or inf in the high-precision arithmetic --------------------------------------------------------
@pytest.mark.parametrize("which", ["floor_sqrt_identity", "ceil_log_inequality"])
def test_floor_or_ceil_of_an_undefined_value_gives_a_verdict(which):
    box = {"x": (-1.0, 1.0)}
    if which == "floor_sqrt_identity":
        lhs = _fn("lhs", box, lambda v: ca.floor(ca.sqrt(v["x"])))
        r = check_identity(lhs, _fn("rhs", box, lambda v: ca.SX(0)), box)
    else:
        r = check_inequality(_fn("g", box, lambda v: ca.ceil(ca.log(v["x"]))), box)
    assert r.verdict != "proved"


def test_a_true_inequality_is_not_refuted_by_a_box_outside_the_domain():
    import sympy

    from wheelbot_cas.verify import PI, ExactConstant

    x, q = ca.SX.sym("x"), ca.SX.sym("q")
    g = ca.Function("g", [x, q], [ca.fmin(x**8 - q, q + 1e-13 - x**8)], ["x", "q"], ["out"])  # x⁸ ≤ π⁸ on [3, π]
    r = check_inequality(g, {"x": (3.0, PI), "q": ExactConstant("q", sympy.pi**8)})
    assert r.verdict != "refuted", r.evidence.get("counterexample")


# -- the Domain.compose class beyond the known reproducer (helper dom's fix: interpreter.exact_call) -----------------
#: Domain.compose called the Function through SX's simplifying constructors, which fold 0 * log(b), 0 - b and a / b
#: for a number or two inputs mapped to one variable; since session 7 it is interpreter.exact_call (a composition
#: checked tree by tree), and these attacks are regression tests.


def _ab(name, e):
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    return ca.Function(name, [a, b], [e(a, b)], ["a", "b"], ["out"])


A_ZERO = checkers.Domain("a_is_0", (("y", -1.0, 1.0),), lambda v: {"a": 0.0, "b": v["y"]})
A_IS_B = checkers.Domain("a_is_b", (("x", -1.0, 1.0),), lambda v: {"a": v["x"], "b": v["x"]})


def test_compose_keeps_zero_times_log_of_a_negative_number():
    lhs, rhs = _ab("lhs", lambda a, b: a * ca.log(b)), _ab("rhs", lambda a, b: 0 * a)
    assert math.isnan(float(lhs(0.0, -0.5)))  # ground truth: 0 · log(−0.5) is NaN on the tape
    assert checkers.check_identity(lhs, rhs, A_ZERO).verdict != "proved"
    g = _ab("g", lambda a, b: a * ca.log(b) - 1)
    assert checkers.check_inequality(g, A_ZERO).verdict != "proved"


def test_compose_keeps_the_sign_of_zero_of_zero_minus_b():
    lhs = _ab("lhs", lambda a, b: ca.atan2(a - b, -1.5))
    rhs = _ab("rhs", lambda a, b: ca.atan2(-b, -1.5) + 0 * a)
    assert float(lhs(0.0, 0.0)) == math.pi and float(rhs(0.0, 0.0)) == -math.pi  # ground truth
    assert checkers.check_identity(lhs, rhs, A_ZERO).verdict != "proved"


def test_compose_keeps_x_over_x_when_two_inputs_are_one_variable():
    lhs, rhs = _ab("lhs", lambda a, b: a / b), _ab("rhs", lambda a, b: ca.SX(1))
    assert math.isnan(float(lhs(0.0, 0.0)))  # ground truth: 0/0 at x = 0
    assert checkers.check_identity(lhs, rhs, A_IS_B).verdict != "proved"


def test_sqrt_of_a_square_that_rounds_below_zero_is_never_refuted():
    """√((x − y)⁴ expanded) ≡ (x − y)²: at x = y the expanded quartic needs more bits than the samples carry, so it
    may round below 0 (√ of a tiny negative); the true identity and −√q ≤ 0 must never be refuted for it."""
    box = {"x": (0.1, 0.3), "y": (0.1, 0.3)}

    def q(v):
        x, y = v["x"], v["y"]
        return x**4 - 4 * x**3 * y + 6 * x**2 * y**2 - 4 * x * y**3 + y**4

    lhs = _fn("lhs", box, lambda v: ca.sqrt(q(v)))
    rhs = _fn("rhs", box, lambda v: (v["x"] - v["y"]) ** 2)
    assert check_identity(lhs, rhs, box).verdict != "refuted"
    assert check_inequality(_fn("g", box, lambda v: -ca.sqrt(q(v))), box).verdict != "refuted"
