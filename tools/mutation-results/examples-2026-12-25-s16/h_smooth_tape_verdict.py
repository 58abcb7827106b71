"""claims.fields._tape_with_double_pi 29 (no covering test in the selection).

h_smooth_c2's evidence "graph tape with the double ca.pi" states, per n, the verdict of check_smoothness on the
graph's own switch (π the double ca.pi); the mutant names the key "VERDICT". No selected test runs that part of the
claim: the whole-claims recorder (test_claims_whole_registry.py) stops at h_smooth_c2's first read of a stub's
"order_found" (its KeyError is caught). Runs the real claim (the check_smoothness of (19) for n = 1, 2, 3 twice;
seconds) and prints the keys of each n's entry: clean ['first_jump', 'order_found', 'verdict'], mutant 'VERDICT'.
"""

from wheelbot_cas.verify import claims

r = claims.by_id("h_smooth_c2").run(claims.Context())
ev = r.evidence["graph tape with the double ca.pi"]
for n in (1, 2, 3):
    print(f"n={n}", sorted(ev[f"n={n}"]))
