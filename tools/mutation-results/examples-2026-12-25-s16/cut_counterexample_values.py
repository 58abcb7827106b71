"""checkers.check_identity 252.

A refutation read with one zero (an atan2 on its cut, where C's and MPFR's −0 give −π and the real reading π)
re-reads the counterexample at its shown point at twice the digits; the mutant re-reads it with real=None, i.e. in
MPFR with C's signed zeros, so the counterexample of atan2(y, x) + atan2(−y, x) ≡ 0 on the cut shows lhs 0 and
relative error 0 while the verdict is refuted (the values it was refuted with are lhs 2π, rhs 0, error 1).
Prints the counterexample: clean lhs ['6.28318530718'], rel_error 1.0; mutant lhs ['0.0'] (or '-0.0'), rel_error 0.0.
"""

import casadi as ca

from wheelbot_cas.verify import check_identity

x, y = ca.SX.sym("x"), ca.SX.sym("y")


def fn(name, e):
    return ca.Function(name, [x, y], [e], ["x", "y"], ["out"])


r = check_identity(fn("l", ca.atan2(y, x) + ca.atan2(-y, x)), fn("r", 0 * x), {"x": (-1.0, 1.0), "y": (0.0, 1.0)})
print(r.verdict, r.evidence["counterexample"])
