"""Adversarial tests of the verifier's soundness (session 13 review ``hunt8``).

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (sympy's exact
atan2, Python's exact double arithmetic), never computed by the code under test.
"""

import casadi as ca
import sympy

from wheelbot_cas.verify import check_identity, check_inequality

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
