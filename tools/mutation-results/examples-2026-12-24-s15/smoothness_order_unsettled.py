"""checkers._domain_points 25.

check_smoothness orders the domain's ends and breakpoints exactly; when a difference cannot be settled it raises
UnsettledBranch naming that step. Here the domain end b = cos(10⁻²⁰⁰) (an ExactConstant) lies within 10⁻⁴⁰⁰ of the
breakpoint 1: its arb enclosure at 1 024 bits holds 0 and sympy does not show b − 1 = 0. The clean message starts
"check_smoothness: the order of the domain's ends and breakpoints: …", the mutant's "XXcheck_smoothness: … XX: …".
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
    print("no error")
except checkers.UnsettledBranch as exc:
    print("UnsettledBranch:", str(exc)[:120])
