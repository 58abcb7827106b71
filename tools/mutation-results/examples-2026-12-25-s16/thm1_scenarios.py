"""claims.positioning.thm1_scenarios 11.

Theorem 1's claims (thm1 and its saturating-plant family) simulate "Fig. 6's five starts plus a grid in
(d, e_ψ(0))"; the mutant's range(2, 6) drops fig06-start1, so the theorem is held on 28 runs, not the 29 it states.
Prints the number of scenarios and the Fig. 6 ones: clean 29 and start1..start5, mutant 28 and start2..start5.
"""

from wheelbot_cas.verify.claims import positioning

out = positioning.thm1_scenarios()
print(len(out), [s.name for s in out if s.name.startswith("fig06")])
