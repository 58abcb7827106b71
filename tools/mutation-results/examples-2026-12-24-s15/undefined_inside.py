"""checkers.check_identity 711.

lhs = √((x − 0.55)(x − 0.6)) is no real number on (0.55, 0.6), rhs = √|(x − 0.55)(x − 0.6)| is finite there; they
agree elsewhere on [0, 1]. The corners, face centres and centre (0, 0.5, 1) are outside (0.55, 0.6), so only the
sample points inside it show the difference: the clean check refutes the identity at one of them (found_by "a sample
point where one side is undefined and the other defined"); the mutant skips those points and leaves it inconclusive.
"""

import casadi as ca

from wheelbot_cas.verify import checkers

x = ca.SX.sym("x")
q = (x - 0.55) * (x - 0.6)
lhs = ca.Function("lhs", [x], [ca.sqrt(q)], ["x"], ["out"])
rhs = ca.Function("rhs", [x], [ca.sqrt(ca.fabs(q))], ["x"], ["out"])
dom = checkers.Domain("unit", (("x", 0.0, 1.0),), lambda v: {"x": v["x"]}, "x in [0, 1]")
r = checkers.check_identity(lhs, rhs, dom)
print("verdict:", r.verdict)
print("found_by:", r.evidence.get("found_by"), "| point:", r.evidence.get("counterexample", {}).get("point"))
