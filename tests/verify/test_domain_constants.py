"""A domain that maps an input to a number: the composed Function must keep the tape's undefined points.

Found in review (session 6): ``Domain.compose`` called the claim's Function on SX arguments, and SX's
simplifying constructors fold ``0 * t`` to 0, ``t / t`` to 1 and ``t - t`` to 0 whatever ``t`` is. With an
input fixed to the number 0 by the domain, ``a * (1 / b)`` became 0 on the whole box, although the tape
gives 0 · inf = NaN at b = 0 — the same identity with ``a`` as a box variable of width 0 is refuted there
(one side undefined, the other a number). The composition is now :func:`interpreter.exact_call` (f's
expression trees, checked), and :meth:`Domain.exact` turns the map's numbers into fixed box variables when
an operation on them would fold to a rounded double; both identities below are refuted.
"""

import casadi as ca

from wheelbot_cas.verify.checkers import Domain, check_identity

a, b = ca.SX.sym("a"), ca.SX.sym("b")
LHS = ca.Function("lhs", [a, b], [a * (1 / b)], ["a", "b"], ["out"])
RHS = ca.Function("rhs", [a, b], [ca.SX(0) * a], ["a", "b"], ["out"])


def test_with_the_input_as_a_box_variable_of_width_zero_the_identity_is_refuted():
    box = Domain("a_is_0", (("x", 0.0, 0.0), ("y", -1.0, 1.0)), lambda v: {"a": v["x"], "b": v["y"]})
    assert check_identity(LHS, RHS, box).verdict == "refuted"


def test_with_the_input_mapped_to_the_number_zero_the_identity_is_not_proved():
    fixed = Domain("a_fixed_0", (("y", -1.0, 1.0),), lambda v: {"a": 0.0, "b": v["y"]})
    r = check_identity(LHS, RHS, fixed)
    assert r.verdict == "refuted"
    assert r.evidence["counterexample"]["point"] == {"y": 0.0}
    assert r.evidence["counterexample"]["lhs"] == ["nan"]
