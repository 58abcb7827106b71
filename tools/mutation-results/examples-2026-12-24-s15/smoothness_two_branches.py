"""checkers.check_smoothness 228 (judged equivalent).

The mutant renames the key "piece" of the {"piece": …, "why": "more than one branch"} entries of check_smoothness's
open_ list; such an entry is never reached (see judgements-2026-12-24-s15.json): a piece with settled False always has
a non-empty "undecided", whose entry comes first. Here the kink of |x − 1/2| at 1/2 is not among the breakpoints
([0.25]): the piece [0.25, 1] holds two branches, and not_proved is the piece's "undecided" entry ("a switch not among
the breakpoints"), the same with the mutant.
"""

import casadi as ca

from wheelbot_cas.verify import checkers

x = ca.SX.sym("x")
f = ca.Function("f", [x], [ca.fabs(x - 0.5)], ["x"], ["out"])
r = checkers.check_smoothness(f, "x", [0.25], {}, 1, domain=(0.0, 1.0))
print("verdict:", r.verdict, "| not_proved:", r.evidence.get("not_proved"))
