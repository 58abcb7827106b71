"""search._ideal_base_scenario 104.

The ideal avoidance base scenario's robot, and the chunk-store key of verify --dask (ensemble_key hashes
repr(scenario)) for one block of it: both differ with the mutant.
"""

import numpy as np

from wheelbot_cas.sim.ensembles.runner import Block, ensemble_key
from wheelbot_cas.verify import search

fam = search.THM2
s = search._base_scenario(fam, 1)
print(fam.name, fam.law, "limits", fam.limits, "robot", s.robot)
blk = Block(s, np.zeros((1, 3)), params=np.zeros((1, 19)))
print("key", ensemble_key("search " + fam.name, {}, [blk], 100, None))
