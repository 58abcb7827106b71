"""claims.plant._family_on_the_saturating_plant 180.

The runs within the limits keep their ideal-plant (batch) outcome as RunOutcome("sample-<i>", …); a run that has
not reached is an open run of the check, named by its label. With the batch's first within-limits run made "ran
all steps" (status 0; a spy on search.simulate_runs, the smallest budget), the clean claim's open run is
"sample-<i>", the mutant's None.
"""

import numpy as np

from wheelbot_cas.verify import claims, search
from wheelbot_cas.verify.claims import plant

real = search.simulate_runs
calls = []


def spy(run, threads=None):
    o = real(run, threads)
    if not calls:  # the ideal-plant sample of the family
        within = np.flatnonzero(~(o.max_abs_omega > run.values["omega_max"]))
        o.status[within[0]] = 0
        calls.append(int(within[0]))
    return o


search.simulate_runs = spy
checks = plant._family_on_the_saturating_plant(claims.Context(search_budget=2000))
r = checks["family: within the limits, ideal-plant outcome (batch)"]
print("verdict:", r.verdict, "| open runs:", [o["run"] for o in r.evidence["open_runs"]], "| made open:", calls)
