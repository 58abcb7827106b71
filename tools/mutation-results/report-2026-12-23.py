"""Per-layer report of the direct judgement (2026-12-23.json); argv[1]: survivor judgements as JSON."""

import json
import sys

from scipy.stats import binomtest

order = [ln.strip() for ln in open("/tmp/mutmut2-order.txt") if ln.strip()]
res = {}
for ln in open("/tmp/mutmut2-judge/results.txt"):
    n, rc, t = ln.split()
    res[n] = (int(rc), int(t[:-1]))
extra = json.loads(sys.argv[1]) if len(sys.argv) > 1 else {}
out = {"layers": {}}
rows = []
for layer in ("graph", "sim", "verify"):
    names = [n for n in order if n.startswith(f"wheelbot_cas.{layer}.")]
    judged = {n: res[n] for n in names if n in res}
    k = [n for n, (rc, _) in judged.items() if rc == 1]
    s = [n for n, (rc, _) in judged.items() if rc == 0]
    to = [n for n, (rc, _) in judged.items() if rc == 124]
    oth = [n for n, (rc, _) in judged.items() if rc not in (0, 1, 124)]

    def ci(a, b):
        if not b:
            return None
        c = binomtest(a, b).proportion_ci(0.95, method="wilson")
        return [round(c.low, 3), round(c.high, 3)]

    eq = [n for n in s if extra.get(n, "").startswith("equivalent")]
    kt = [n for n in s if extra.get(n, "").startswith("killed")]
    out["layers"][layer] = {
        "sample": len(names),
        "judged": len(judged),
        "killed": k,
        "survived": s,
        "timeout": to,
        "other": oth,
        "not_judged": [n for n in names if n not in res],
        "score_before": [len(k), len(k) + len(s)],
        "wilson95_before": ci(len(k), len(k) + len(s)),
        "score_after_new_tests_excluding_equivalent": [len(k) + len(kt), len(k) + len(s) - len(eq)],
        "wilson95_after": ci(len(k) + len(kt), len(k) + len(s) - len(eq)),
        "seconds": {n: t for n, (_, t) in judged.items()},
    }
out["survivor_judgement"] = extra
print(json.dumps(out, indent=1))
