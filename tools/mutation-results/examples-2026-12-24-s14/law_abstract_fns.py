"""claims.avoidance._law_abstract_fns 104.

The (30) abstract identity's verdict and whole evidence (written to OUT_JSON; compare the clean and the mutant's
file), and the Functions' output names (the only difference).

usage: python law_abstract_fns.py OUT_JSON
"""

import json
import sys

from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims import avoidance as A

lhs, rhs = A._law_abstract_fns()
r = checkers.check_identity(lhs, rhs, A._law_abstract_domain())
print(lhs.name_out(), rhs.name_out(), r.verdict)
with open(sys.argv[1], "w") as f:
    f.write(json.dumps(r.evidence, sort_keys=True, default=str))
