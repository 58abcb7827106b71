"""checkers.check_identity 214.

A counterexample is shown rounded to 8 digits only when the rounded point is a counterexample of the same size
(`e_shown > noise and |e_shown − e2| ≤ 1e-3·max(e2, e_shown)`); the mutant's `… and e_shown > noise or |…| ≤ …`
keeps any rounded point above the noise (and raises TypeError when the rounded point's mismatch is None, a side
non-finite there). Both points are certified counterexamples, so the verdict stands; what changes is the point shown.
For sin(1e9·x) + 3 ≡ 3 on [1/4, 1/2] the rounded point's mismatch is about half the full point's. Prints the point
shown and its mismatch: clean the full point (17 digits), 0.333; mutant the 8-digit point and its smaller mismatch.
"""

import casadi as ca

from wheelbot_cas.verify import check_identity

x = ca.SX.sym("x")
r = check_identity(
    ca.Function("l", [x], [ca.sin(1e9 * x) + 3], ["x"], ["out"]),
    ca.Function("r", [x], [0 * x + 3], ["x"], ["out"]),
    {"x": (0.25, 0.5)},
)
print(r.verdict, repr(r.evidence["counterexample"]["point"]["x"]), r.evidence["counterexample"]["rel_error"])
