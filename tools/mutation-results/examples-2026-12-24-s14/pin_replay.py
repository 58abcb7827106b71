"""certificates._pinned_claims 16 (a soundness survivor of the replay).

usage: python pin_replay.py SYMBOLIC_FOLDER (the repository's symbolic/)

A certificates folder whose claims.json records the branch-pinned identity claim dh_lambda (proved, branch_pinning
settled, no inequality) and whose index has none of its three pinning certificates. The clean replay refuses it
(ReplayError naming dh_lambda); with the mutant it is accepted (replay returns []).
"""

import json
import sys
import tempfile
from pathlib import Path

from wheelbot_cas.verify import certificates as C

src = Path(sys.argv[1])
doc = json.loads((src / "claims.json").read_text())
doc["claims"] = [c for c in doc["claims"] if c["id"] == "dh_lambda"]
d = Path(tempfile.mkdtemp()) / "symbolic"
(d / "certificates").mkdir(parents=True)
(d / "claims.json").write_text(json.dumps(doc))
(d / "certificates" / "index.json").write_text(json.dumps({"certificates": []}))
try:
    print("replay returned (accepted):", C.replay(d))
except C.ReplayError as e:
    print("ReplayError:", e)
