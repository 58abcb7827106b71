"""certificates.replay 125.

replay's resolve marks a certificate active while it replays, so a certificate that rests on itself (a box standing
for by a lemma that is the certificate itself, or a longer cycle of lemmas) is refused as "a circular lemma chain";
the mutant marks None active, so the cycle is followed until Python's recursion limit (RecursionError, not a
ReplayError). Still refused either way (no false certificate accepted). Crafted as the tests do: one inequality
certificate whose first box names itself as its lemma, the graph's rebuilt calls replaced by that run's.
Prints the error: clean ReplayError "certificate ineq-0: a circular lemma chain", mutant RecursionError.
"""

import json
import tempfile
from pathlib import Path

import casadi as ca

from wheelbot_cas.verify import certificates, checkers

x = ca.SX.sym("x")
g = ca.Function("g", [x], [x * (1 - x) - 0.3], ["x"], ["g"])
dom = checkers.Domain("toy", (("x", 0.0, 1.0),), lambda v: dict(v), "toy")
with certificates.collect() as log:
    checkers.check_inequality(g, dom)
doc = json.loads(json.dumps(certificates.certificate("ineq", 0, log[0])))
doc["boxes"][0] = {"cell": doc["boxes"][0]["cell"], "lemma": "ineq-0"}
certificates.rebuild = lambda ids, pinning=None: {
    c: [certificates._Rebuilt(r["function"], r["domain"], r.get("chain"), r.get("claim_chain"), True) for r in log]
    for c in ids
}
with tempfile.TemporaryDirectory() as tmp:  # removed afterwards
    folder = Path(tmp)
    (folder / "certificates").mkdir()
    (folder / "certificates" / "ineq-0.json").write_text(json.dumps(doc))
    (folder / "certificates" / "index.json").write_text(json.dumps({"certificates": [{"id": "ineq-0"}]}))
    try:
        certificates.replay(folder)
        print("accepted")
    except (certificates.ReplayError, RecursionError) as exc:
        print(type(exc).__name__, str(exc)[:120])
