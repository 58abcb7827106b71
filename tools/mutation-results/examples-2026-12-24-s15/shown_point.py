"""checkers._shown_point 5.

A counterexample is shown with each free variable to 8 digits and |v| < 1e-9 as 0 (kept when that shown point is
itself a certified counterexample in the box). On x ∈ [−1e−10, 1e−10] every sample is below 1e-9: the clean check
of g = 1 + x ≤ 0 (false everywhere) shows the counterexample at x = 0.0, the mutant at the sample's 8 digits.
"""

import casadi as ca

from wheelbot_cas.verify import checkers

x = ca.SX.sym("x")
g = ca.Function("g", [x], [1 + x], ["x"], ["out"])
dom = checkers.Domain("tiny", (("x", -1e-10, 1e-10),), lambda v: {"x": v["x"]}, "x in [-1e-10, 1e-10]")
r = checkers.check_inequality(g, dom)
print("verdict:", r.verdict, "| counterexample point:", r.evidence["counterexample"]["point"])
