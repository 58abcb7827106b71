"""checkers.check_smoothness 267.

"holds-numerically" needs every breakpoint's open differences numerically zero; a breakpoint with no open
difference (no "undecided": shown exactly) counts as such (default True). With the default False a shown
breakpoint makes the whole verdict inconclusive. f = |x − 2| + (c if x > 1 else 0), c = cos(10⁻²⁰⁰) − 1 an exact
input (≈ −5e−401: its arb enclosure holds 0, within 2⁻⁵¹²), on [0, 3], breakpoints 1 and 2, C⁰: at 2 the join is
shown exactly, at 1 the jump c is numerically zero. Clean: holds-numerically; mutant: inconclusive.
"""

import casadi as ca
import sympy

from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers

x, c = ca.SX.sym("x"), ca.SX.sym("c")
f = ca.Function("f", [x, c], [ca.fabs(x - 2) + ca.if_else(x > 1, c, 0)], ["x", "c"], ["out"])
cv = ExactConstant("c", sympy.cos(sympy.Rational(1, 10**200)) - 1)
r = checkers.check_smoothness(f, "x", [1.0, 2.0], {"c": cv}, 0, domain=(0.0, 3.0))
print("verdict:", r.verdict, "| not_proved:", r.evidence.get("not_proved"))
