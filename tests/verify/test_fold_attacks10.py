"""Adversarial tests of the verification layer (session 15 review ``hunt10``).

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (Python's exact
double and Fraction arithmetic, sympy), never computed by the code under test.

**Holes** (each test fails on a9b25f5, the commit before its fix; no committed claim has a box end of this kind):

(1) an :class:`interpreter.ExactConstant` box end equal to a double but not written as it ((√2 + 1)(√2 − 1) = 1):
``checkers.in_box`` decided "a ≤ b" by arb enclosures only, which overlap there, so the point x = 1.0 — the box's own
end, where g > 0 — was "not a point of the box" and g ≤ 0 *held numerically* (the identity, for the same reason,
came out inconclusive). Now an overlap is settled by sympy's exact equality (as ``_exact_le`` orders box ends): refuted.
(2) The same beside an end whose order with the point neither arb nor sympy decides (the hidden zero
H = atan ½ + atan ⅓ − π/4, whose ExactConstant double is 2.2e-165, not 0): g > 0 at the best sample, which may lie in
the box, was put aside as "outside" and g ≤ 0 held numerically; false at x = 0. A point not *certainly outside*
(``checkers.certainly_outside``) where g may be > 0 now leaves the verdict inconclusive.
"""

import casadi as ca
import sympy as sp

from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers as C

x = ca.SX.sym("x")


def _fn(name, e, out="g"):
    return ca.Function(name, [x], [e], ["x"], [out])


def test_exact_end_equal_to_a_double_is_in_the_box():
    one = ExactConstant("one", (sp.sqrt(2) + 1) * (sp.sqrt(2) - 1))
    assert sp.expand(one.exact) == 1 and float(one) == 1.0  # the ground truth: the box is [1, 2]
    d = C.Domain("d", (("x", one, 2.0),), lambda v: {"x": v["x"]})
    g = _fn("g", ca.if_else(x == 1, 1, -1))  # g(1) = 1 > 0: false at the box's own end
    r = C.check_inequality(g, d)
    assert r.verdict == "refuted", r.evidence
    assert r.evidence["counterexample"]["point"] == {"x": 1.0}
    lhs, rhs = _fn("L", ca.if_else(x == 1, 1, 0), "y"), _fn("R", 0 * x, "y")
    assert C.check_identity(lhs, rhs, d).verdict == "refuted"


def test_point_that_may_be_in_the_box_is_no_evidence():
    h = sp.atan(sp.Rational(1, 2)) + sp.atan(sp.Rational(1, 3)) - sp.pi / 4  # = 0 (tan of the sum is 1)
    assert sp.simplify(sp.expand_trig(sp.tan(h + sp.pi / 4))) == 1
    z = ExactConstant("z", h)
    assert float(z) != 0.0  # its double is a noisy 2e-165: the box [0, 1] is sampled from there
    d = C.Domain("d", (("x", z, 1.0),), lambda v: {"x": v["x"]})
    g = _fn("g", ca.if_else(x < 1e-100, 1, -1))  # g(0) = 1 > 0
    r = C.check_inequality(g, d)
    assert r.verdict in ("refuted", "inconclusive"), r.evidence
