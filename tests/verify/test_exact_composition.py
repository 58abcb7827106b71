"""A domain's map composed with a claim keeps the claim's tape: no fold hides a point where it is undefined.

``Domain.compose`` goes through :func:`interpreter.exact_call`: SX's simplifying constructors fold
``0 * t``, ``0 / t``, ``t / t`` and ``t - t`` whatever ``t`` is (for a number the map gives, or two inputs the
map gives one expression), and an operation on a number and a tape constant is folded to its rounded
double. Each false identity below was *proved* (or a true one refuted) through such a fold; each true one
must still be proved (no loss where the composition is sound).
"""

import math

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify.checkers import Domain, check_identity, check_inequality

a, b = ca.SX.sym("a"), ca.SX.sym("b")
Y = (("y", -1.0, 1.0),)


def fn(name, expr):
    return ca.Function(name, [a, b], [expr], ["a", "b"], ["out"])


ZERO = fn("zero", ca.SX(0) * a)  # the constant 0, inputs a and b


def on(inputs, box=Y, name="d"):
    return Domain(name, box, inputs)


# --- the folds SX's constructors make: each hid a NaN of the tape ---------------------------------------
def test_two_inputs_mapped_to_one_expression_keep_inf_minus_inf():
    with interpreter._simplification(True):  # what the plain call does: (1/x) - (1/x) is 0
        x = ca.SX.sym("x")
        assert fn("f", 1 / a - 1 / b).call([x, x])[0].is_zero()
    r = check_identity(fn("f", 1 / a - 1 / b), ZERO, on(lambda v: {"a": v["y"], "b": v["y"]}))
    assert r.verdict == "refuted" and r.counterexample == {"y": 0.0}
    assert r.evidence["counterexample"]["lhs"] == ["nan"]


def test_zero_over_t_with_the_number_zero_keeps_zero_over_zero():
    r = check_identity(fn("f", a / b), ZERO, on(lambda v: {"a": 0.0, "b": v["y"]}))
    assert r.verdict == "refuted" and r.counterexample == {"y": 0.0}


def test_t_over_t_with_two_inputs_mapped_to_one_expression_keeps_zero_over_zero():
    one = fn("one", ca.SX(0) * a + 1)
    r = check_identity(fn("f", a / b), one, on(lambda v: {"a": v["y"], "b": v["y"]}))
    assert r.verdict == "refuted" and r.counterexample == {"y": 0.0}


def test_a_number_times_a_tape_constant_is_its_exact_product_not_the_rounded_double():
    # 3 · fl(0.1) = 10808639105689191 / 2**55, one unit of 2**-55 below fl(0.30000000000000004): not equal
    rounded = 3.0 * 0.1
    assert sympy.Rational(3) * interpreter.exact_constant(0.1) != interpreter.exact_constant(rounded)
    lhs = fn("lhs", a * 0.1 + 0 * b)
    rhs = fn("rhs", ca.SX(rounded) + 0 * b)
    dom = on(lambda v: {"a": 3.0, "b": v["y"]})
    r = check_identity(lhs, rhs, dom)
    assert r.verdict == "refuted"
    assert r.evidence["domain"]["box"]["a"] == [3.0, 3.0]  # the number became a fixed variable
    with pytest.raises(RuntimeError, match="exact result"):
        dom.compose(lhs)  # as a tape constant it would fold to the rounded double


def test_a_numeric_input_of_an_inequality_keeps_its_undefined_point():
    g = ca.Function("g", [a, b], [a * (1 / b)], ["a", "b"], ["g"])
    assert check_inequality(g, on(lambda v: {"a": 0.0, "b": v["y"]})).verdict != "proved"


# --- no loss: what holds on the tape is still proved ---------------------------------------------------
def test_a_true_identity_with_the_number_zero_is_proved():
    r = check_identity(fn("lhs", a * b + b), fn("rhs", b + 0 * a), on(lambda v: {"a": 0.0, "b": v["y"]}))
    assert r.verdict == "proved"
    assert r.evidence["domain"]["box"] == {"y": [-1.0, 1.0]}  # nothing folds inexactly: the domain as given


def test_two_inputs_mapped_to_one_expression_true_identity_is_proved():
    r = check_identity(fn("lhs", a - b), ZERO, on(lambda v: {"a": v["y"] * v["y"], "b": v["y"] * v["y"]}))
    assert r.verdict == "proved"


def test_an_exact_fold_keeps_the_domain_and_proves():
    dom = on(lambda v: {"a": 4.0, "b": v["y"]})
    lhs = fn("lhs", (a * 0.5) * b)
    assert dom.exact(lhs) is dom  # 4 · 0.5 = 2 exactly: the fold is the exact number
    assert check_identity(lhs, fn("rhs", 2 * b + 0 * a), dom).verdict == "proved"


def test_an_inexact_fold_no_longer_refutes_a_true_identity():
    # (3 · 0.1) · y = (3 · y) · 0.1 in the exact reading; folding 3 · 0.1 to its double made them differ
    lhs, rhs = fn("lhs", (a * 0.1) * b), fn("rhs", (a * b) * 0.1)
    r = check_identity(lhs, rhs, on(lambda v: {"a": 3.0, "b": v["y"]}))
    assert r.verdict == "proved"


def test_an_exact_constant_in_the_map_is_read_exactly():
    # sin(π) = 0 exactly; sin of π's double is 1.2e-16
    lhs = fn("lhs", ca.sin(a) + 0 * b)
    dom = on(lambda v: {"a": interpreter.PI, "b": v["y"]})
    assert dom.exact(lhs).box[-1] == ("a", interpreter.PI, interpreter.PI)
    assert check_identity(lhs, ZERO, dom).verdict == "proved"


# --- the pieces -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("op", "operands", "expected"),
    [
        (ca.OP_MUL, (4.0, 0.5), 2.0),
        (ca.OP_MUL, (3.0, 0.1), None),  # rounded
        (ca.OP_MUL, (0.0, -3.0), None),  # IEEE gives −0, SX stores +0
        (ca.OP_ADD, (1.0, 2.0**-60), None),
        (ca.OP_DIV, (1.0, 0.0), None),
        (ca.OP_SQRT, (4.0,), 2.0),
        (ca.OP_SQRT, (2.0,), None),
        (ca.OP_SIN, (0.5,), None),
        (ca.OP_LE, (0.1, 0.2), 1.0),
        (ca.OP_POW, (3.0, 2.0), 9.0),
        (ca.OP_MUL, (math.inf, 0.0), None),
    ],
)
def test_exact_fold(op, operands, expected):
    assert interpreter.exact_fold(op, operands) == expected


def test_exact_call_gives_the_trees_of_the_tape_and_restores_the_option():
    x = ca.SX.sym("x")
    f = fn("f", a * (1 / b))
    before = ca.GlobalOptions.getSimplificationOnTheFly()
    out = interpreter.exact_call(f, [0.0, x])[0]
    assert ca.GlobalOptions.getSimplificationOnTheFly() == before
    assert not out.is_zero() and ca.depends_on(out, x)
    # distinct symbols: CasADi's plain call, unchanged; one symbol twice: x * x is not folded to sq(x)
    y = ca.SX.sym("y")
    g = fn("g", a * b + 1)
    assert str(interpreter.exact_call(g, [x, y])[0]) == str(g.call([x, y])[0]) == "((x*y)+1)"
    assert str(interpreter.exact_call(g, [x, x])[0]) == "((x*x)+1)"
