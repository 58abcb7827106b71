"""search._search 101.

A search repeats its first sampled runs at dt/2 and reports the largest change of their minimum clearance
("dt_check": "max_abs_change_min_clearance" = max |clearance at dt/2 − clearance at dt|); the mutant adds the two
clearances instead, so the step check reports about twice the largest clearance (no verdict reads it). Prints the
reported value and the one recomputed from the two simulations (spied) for Theorem 2's search at MIN_BUDGET, seed 1:
equal clean; the mutant's is the sum.
"""

import numpy as np

from wheelbot_cas.verify import search

calls = []
simulate = search.simulate_runs


def spy(run, threads=None):
    out = simulate(run, threads)
    calls.append((run.family.dt, out))
    return out


search.simulate_runs = spy
r = search.search_theorem2(search.MIN_BUDGET, 1)
(half,) = [o for step, o in calls if step == search.THM2.dt / 2]
a, b = half.min_clearance, calls[0][1].min_clearance[: len(half.min_clearance)]
ok = np.isfinite(a) & np.isfinite(b)
print("reported", r.evidence["dt_check"]["max_abs_change_min_clearance"], "difference", np.max(np.abs(a[ok] - b[ok])))
