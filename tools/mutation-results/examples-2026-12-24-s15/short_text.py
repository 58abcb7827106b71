"""checkers._short 9.

An expression named in a reason is cut to 120 characters (119 and "…"); the mutant cuts it to 119 (118 and "…").
Through check_smoothness's unsettled order of the domain's points (as smoothness_order_unsettled.py): the number
-1 + cos(1/10²⁰⁰) printed in the UnsettledBranch is 120 characters long clean, 119 with the mutant.
"""

import casadi as ca
import sympy

from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers

x = ca.SX.sym("x")
f = ca.Function("f", [x], [ca.fabs(x - 1)], ["x"], ["out"])
b = ExactConstant("b", sympy.cos(sympy.Rational(1, 10**200)))
try:
    checkers.check_smoothness(f, "x", [1.0], {}, 0, domain=(0.0, b))
except checkers.UnsettledBranch as exc:
    shown = str(exc).split(": ")[2]
    print("the number as shown:", len(shown), "characters, ends", repr(shown[-5:]))
