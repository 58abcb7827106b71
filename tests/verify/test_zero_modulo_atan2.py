"""checkers._zero_modulo_relations and the trigonometry of an atan2: sin, cos and tan of atan2(Y, X) are Y/√(X² + Y²),
X/√(X² + Y²) and Y/X (valid off the origin), so identities between an angle's atan2 and its sine, cosine or
tangent reduce to 0, and wrong ratios do not.

Session 18 (issue 17): the reduction had a rewrite of its own for these, which no test reached — sympy (1.14)
already writes them so when the expression is built or expanded (``expand_trig``), so the rewrite never fired and
was removed. These tests pin that the reduction still proves them (with a sympy that stopped doing so they would
fail, and the rewrite would be needed again), including from an unevaluated sin(atan2(…)). Ground truth: for
(X, Y) ≠ 0, atan2(Y, X) is the angle θ with cos θ = X/√(X² + Y²) and sin θ = Y/√(X² + Y²).
"""

import pytest
import sympy

from wheelbot_cas.verify import checkers

x, y = sympy.symbols("x y", real=True)
R = sympy.sqrt(x**2 + y**2)
T = sympy.atan2(y, x)


def _unevaluated(f, arg):
    return f(arg, evaluate=False)


@pytest.mark.parametrize(
    ("lhs", "rhs"),
    [
        (_unevaluated(sympy.sin, T), y / R),
        (_unevaluated(sympy.cos, T), x / R),
        (_unevaluated(sympy.tan, T), y / x),
        (_unevaluated(sympy.sin, 2 * T), 2 * x * y / R**2),
        (_unevaluated(sympy.cos, T + x), (x * sympy.cos(x) - y * sympy.sin(x)) / R),
    ],
    ids=["sin", "cos", "tan", "sin of twice", "cos of a sum"],
)
def test_trig_of_an_atan2_is_the_ratio_of_its_arguments(lhs, rhs):
    assert isinstance(lhs.args[0], sympy.atan2) or lhs.args[0].has(sympy.atan2)  # not evaluated on construction
    assert checkers._zero_modulo_relations(lhs - rhs) is True


@pytest.mark.parametrize(
    ("lhs", "rhs"),
    [
        (_unevaluated(sympy.sin, T), x / R),
        (_unevaluated(sympy.cos, T), y / R),
        (_unevaluated(sympy.tan, T), x / y),
        (_unevaluated(sympy.sin, T), -y / R),
    ],
    ids=["sin as cos", "cos as sin", "tan inverted", "sin negated"],
)
def test_a_wrong_ratio_is_not_reduced_to_zero(lhs, rhs):
    assert checkers._zero_modulo_relations(lhs - rhs) is False


# -- the circle relation is sin² + cos² = 1, nothing else ------------------------------------------------------------
@pytest.mark.parametrize(
    "expr",
    [
        sympy.sin(x) ** 3 + sympy.cos(x) ** 2 - 1,  # false: at x = −π/2 it is −1 + 0 − 1 = −2
        sympy.sin(x) ** 2 + sympy.cos(x) ** 3 - 1,  # false at x = π: 0 − 1 − 1
        sympy.sin(x) + sympy.cos(x) - 1,  # false at x = π/4: √2 − 1
    ],
)
def test_a_false_trigonometric_identity_is_not_reduced_to_zero(expr):
    """Ground truth at the stated point (sympy, exact): none of these is 0, so none may reduce to 0."""
    assert expr.subs(x, -sympy.pi / 2) != 0 or expr.subs(x, sympy.pi) != 0 or expr.subs(x, sympy.pi / 4) != 0
    assert checkers._zero_modulo_relations(expr) is False


def test_the_circle_relation_itself_is_reduced_to_zero():
    assert checkers._zero_modulo_relations(sympy.sin(x) ** 2 + sympy.cos(x) ** 2 - 1) is True
    s, c = sympy.sin(x), sympy.cos(x)
    assert checkers._zero_modulo_relations(s**4 - c**4 - s**2 + c**2) is True  # (s² − c²)(s² + c² − 1)
