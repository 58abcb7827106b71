"""Adversarial tests of the verifier's soundness (session 13 review ``hunt8``).

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (sympy's exact
atan2, Python's exact double arithmetic), never computed by the code under test.
"""

import casadi as ca
import sympy

from wheelbot_cas.verify import PI, check_identity, check_inequality

x, y = ca.SX.sym("x"), ca.SX.sym("y")
#: y − 0.3 is exactly 0 at the double y = 0.3 (Sterbenz): the cut of atan2(−(y − 0.3), x) meets the box inside it,
#: on the line y = 0.3, which no corner, face centre or centre lies on
INSIDE = {"x": (-1.0, 1.0), "y": (0.0, 1.0)}


def _xy(name, e):
    return ca.Function(name, [x, y], [e], ["x", "y"], ["out"])


def test_the_ground_truth_inside_the_box():
    assert 0.3 - 0.3 == 0.0 and 0.3 not in (0.0, 0.5, 1.0)  # y − 0.3 = 0 at y = 0.3, no structured point
    assert sympy.atan2(0, -1) == sympy.pi  # the real reading of atan2(−(y − 0.3), x) there: −0 is the one zero
    f = ca.Function("f", [x, y], [ca.atan2(-(y - 0.3), x)])
    assert float(f(-0.5, 0.3)) < 0  # C's −0: −π


# -- (a) atan2's cut met only inside the box -----------------------------------------------------------------------
def test_an_identity_false_on_a_cut_inside_the_box_is_refuted_there():
    """atan2(−(y − 0.3), x) ≡ −atan2(y − 0.3, x) fails on the segment y = 0.3, x < 0 (π against −π over the reals);
    the one-zero re-read only saw the sample points, none of which is on that line: *holds-numerically*."""
    r = check_identity(_xy("l", ca.atan2(-(y - 0.3), x)), _xy("r", -ca.atan2(y - 0.3, x)), INSIDE)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["y"] == 0.3 and r.counterexample["x"] < 0


def test_an_inequality_false_on_a_cut_inside_the_box_is_refuted_there():
    """atan2(−(y − 0.3), x) + atan2(y − 0.3, x) − 1 ≤ 0 is 2π − 1 > 0 on y = 0.3, x < 0, −1 elsewhere: the cut was
    re-read at the corners, face centres and centre only (left open by hunt7): *holds-numerically*."""
    r = check_inequality(_xy("g", ca.atan2(-(y - 0.3), x) + ca.atan2(y - 0.3, x) - 1), INSIDE)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["y"] == 0.3 and r.counterexample["x"] < 0


def test_a_true_identity_with_a_cut_inside_the_box_is_still_proved():
    """The companion (README, "Real numbers, not IEEE doubles"): atan2(−(y − 0.3), x) ≡ atan2(0.3 − y, x) is true
    over the reals; at y = 0.3 C gives −π and π, a mismatch interval arithmetic does not certify."""
    r = check_identity(_xy("l", ca.atan2(-(y - 0.3), x)), _xy("r", ca.atan2(0.3 - y, x)), INSIDE)
    assert r.verdict == "proved", r.evidence


def test_a_true_inequality_with_a_cut_inside_the_box_is_not_refuted():
    """atan2(0.3 − y, x) − atan2(−(y − 0.3), x) − 1 ≤ 0 is −1 ≤ 0 over the reals; C's doubles show 2π − 1 at
    y = 0.3, x < 0 — no counterexample (interval arithmetic certifies none)."""
    r = check_inequality(_xy("g", ca.atan2(0.3 - y, x) - ca.atan2(-(y - 0.3), x) - 1), INSIDE)
    assert r.verdict != "refuted", r.evidence


# -- a formula with no real value only inside the box (C's value finite there) ----------------------------------------
#: hunt7 asked the corners, face centres and centre whether a side / g is certainly no real number; a divisor that is
#: 0 only inside the box was never asked: u − 0.3 = 0 at the double u = 0.3, where 1/0 has no real value and C's
#: atan(1/0) = atan(inf) = π/2 is finite, so no sample was non-finite either.
u = ca.SX.sym("u")
UNIT = {"u": (0.0, 1.0)}


def _u(name, e):
    return ca.Function(name, [u], [e], ["u"], ["out"])


def test_the_ground_truth_of_the_inner_singularity():
    assert 0.3 - 0.3 == 0.0 and sympy.Integer(1) / 0 is sympy.zoo
    assert float(_u("g", ca.atan(1 / (u - 0.3)))(0.3)) == 1.5707963267948966  # C: atan(inf)


def test_an_inequality_undefined_only_inside_the_box_is_refuted_there():
    """atan(1/(u − 0.3)) − 1.6 ≤ 0 on [0, 1]: no value at u = 0.3; it held numerically (no branch operation, so no
    branch cover; the undefined point is no structured point)."""
    r = check_inequality(_u("g", ca.atan(1 / (u - 0.3)) - 1.6), UNIT)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["u"] == 0.3 and r.evidence["counterexample"]["g"] == "not a real number"


def test_a_log_of_a_product_is_solved_factor_by_factor():
    """atan(log(((u − 0.3)(u − 0.6))²)) − 1.6 ≤ 0: no value where a factor is 0 (log 0; C: atan(−inf) = −π/2). The
    log's argument is nonlinear in u; its factors are not (0.3 and 0.6 are doubles where a factor is exactly 0)."""
    assert 0.6 - 0.6 == 0.0  # the ground truth: a zero of the log's argument at a double
    r = check_inequality(_u("g", ca.atan(ca.log(((u - 0.3) * (u - 0.6)) ** 2)) - 1.6), UNIT)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["u"] in (0.3, 0.6) and r.evidence["counterexample"]["g"] == "not a real number"


def test_an_identity_with_a_side_undefined_only_inside_the_box_is_refuted_there():
    """atan(1/(u − 0.3)²) ≡ π/2 − atan((u − 0.3)²) holds for u ≠ 0.3 only: at u = 0.3 the left side has no value
    (C: atan(inf) = π/2, the right side's value), the right side is π/2."""
    q = ca.SX.sym("q")
    a = (u - 0.3) ** 2
    lhs = ca.Function("l", [u, q], [ca.atan(1 / a) + 0 * q], ["u", "q"], ["out"])
    rhs = ca.Function("r", [u, q], [q / 2 - ca.atan(a)], ["u", "q"], ["out"])
    r = check_identity(lhs, rhs, {"u": (0.0, 1.0), "q": PI})
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["u"] == 0.3


# -- (b) a guarded singularity: if_else(t == 0, 0, exp(−1/t²)) -------------------------------------------------------
#: Over the reals exp(−1/t²) has no value at t = 0 (−1/0); C's exp(−inf) = 0. CasADi's if_else_zero takes the value
#: 0 when its condition is false whatever its other argument (IntervalArithmetic reads it so: "X may then be
#: undefined, as in CasADi"), so the guarded form is 0 at t = 0. The sound verdict of exp(−1/t²) ≡ the guarded form
#: on a box holding 0 is therefore *refuted* at t = 0 (one side no real number, the other 0), as hunt7's
#: atan(1/t) + atan(t) ≡ π/2; *proved* would be false. It was *holds-numerically*: certify_undefined read
#: if_else_zero(c, no real number) as "may be anything" (if_else_zero is not strict). Since session 13
#: tape/intervals.py's _CertainlyUndefinedArithmetic decides it by the condition: 0 where c is certainly false,
#: no real number where c is certainly true, else "may be".
t = ca.SX.sym("t")
GUARDED = ca.if_else(t == 0, 0, ca.exp(-1 / t**2))


def _t(name, e):
    return ca.Function(name, [t], [e], ["t"], ["out"])


def test_the_ground_truth_of_the_guard():
    assert sympy.Integer(-1) / 0 is sympy.zoo  # −1/0 is no real number
    assert float(_t("g", GUARDED)(0.0)) == 0.0 and float(_t("e", ca.exp(-1 / t**2))(0.0)) == 0.0  # C: both 0


def test_an_identity_with_a_guarded_singularity_is_refuted_at_the_guard():
    r = check_identity(_t("l", ca.exp(-1 / t**2)), _t("r", GUARDED), {"t": (0.0, 1.0)})
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["t"] == 0.0


def test_a_taken_branch_with_no_value_is_refuted_there():
    """if_else(t == 0, exp(−1/t²), 0) ≡ 0: at t = 0 the branch taken has no real value (C: exp(−inf) = 0)."""
    r = check_identity(_t("l", ca.if_else(t == 0, ca.exp(-1 / t**2), 0)), _t("r", 0 * t), {"t": (0.0, 1.0)})
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["t"] == 0.0
