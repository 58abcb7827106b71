"""claims.common._positioning_inputs 6 (a soundness survivor).

The positioning domains map the box variable x_p (the target's x, in [−1, 1]) onto the claims' inputs x_p and
x = x_p + d cos θ. The mutant reads v.get("XXx_pXX", 0.3): the target's x is always 0.3, so a check on
positioning_domain() is made only at x_p = 0.3 while the domain's text says (x_p, y_p) ∈ [−1, 1]². A statement
false off x_p = 0.3, x_p ≤ 0.5, is refuted by the clean code and proved with the mutant (and the robot's x, which
is x_p + d cos θ, is checked at x ≤ 0.3 + d only).
"""

from wheelbot_cas.verify.claims import common

dom = common.positioning_domain()
for name, fn, g in (("x_p <= 0.5", "xp_le", common.S["x_p"] - 0.5), ("x <= 3.5", "x_le", common.S["x"] - 3.5)):
    r = common.ineq(g, dom, fn)
    print(f"{name}: {r.verdict}", "| counterexample:", r.counterexample)
