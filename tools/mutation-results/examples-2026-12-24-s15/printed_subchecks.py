"""claims.avoidance._xs1_with_printed_hdot 17 and 27, claims.avoidance._vdot_final_printed 20.

Each is one side of an explanatory sub-check of a refuted claim: xs1_ys1's "vs the print's own (23) differentiated
with the print's ḣ (26)" (proved in symbolic/claims.json: the erratum's reading of where (29)'s error comes from) and
eq_vdot_final's "Vdot = -tanh[K1 d_s p] d_s u_max cos e" (holds-numerically there). The claims stay refuted with the
mutants (their other sub-checks), so only these sub-verdicts tell them apart. Run with the real checker, float and
high-precision stages only (symbolic=False, for time): the clean code gives holds-numerically for both, each mutant
refuted with a certified counterexample.

usage: python printed_subchecks.py xs1|vdot
"""

import sys

from wheelbot_cas.verify.claims import avoidance, common

if sys.argv[1] == "xs1":
    r = common.ident2(
        avoidance.xs1_ys1_printed(avoidance.TABLE1_N),
        avoidance._xs1_with_printed_hdot(),
        common.obstacle_domain(),
        "xs1_own_hdot",
        symbolic=False,
    )
else:
    r = common.ident2(
        avoidance._vdot_final_printed(), avoidance.vdot_law(), common.obstacle_domain(), "vdot_final_id", symbolic=False
    )
print(sys.argv[1], "verdict:", r.verdict, "| counterexample:", r.evidence.get("counterexample", {}).get("point"))
