"""checkers._zero_modulo_relations step 1: sin, cos and tan of atan2(Y, X) read as Y/√(X² + Y²), X/√(X² + Y²) and
Y/X (valid off the origin), so identities between an angle's atan2 and its sine, cosine or tangent reduce to 0.

Session 18 (issue 17): the in-process coverage of the mutmut selection showed no selected test reaching this
rewrite (its three statements' mutants had no test that could see them). Ground truth: the definitions of atan2 —
for (X, Y) ≠ 0, atan2(Y, X) is the angle θ with cos θ = X/√(X² + Y²) and sin θ = Y/√(X² + Y²).
"""

import pytest
import sympy

from wheelbot_cas.verify import checkers

x, y = sympy.symbols("x y", real=True)
R = sympy.sqrt(x**2 + y**2)
T = sympy.atan2(y, x)


@pytest.mark.parametrize(
    "expr",
    [sympy.sin(T) - y / R, sympy.cos(T) - x / R, sympy.tan(T) - y / x, sympy.sin(2 * T) - 2 * x * y / R**2],
    ids=["sin", "cos", "tan", "sin of twice"],
)
def test_trig_of_an_atan2_is_the_ratio_of_its_arguments(expr):
    assert checkers._zero_modulo_relations(expr) is True


@pytest.mark.parametrize(
    "expr",
    [sympy.sin(T) - x / R, sympy.cos(T) - y / R, sympy.tan(T) - x / y, sympy.sin(T) + y / R],
    ids=["sin as cos", "cos as sin", "tan inverted", "sin negated"],
)
def test_a_wrong_ratio_is_not_reduced_to_zero(expr):
    assert checkers._zero_modulo_relations(expr) is False
