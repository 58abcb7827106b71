"""Session 15 (meas12): the seed-8 verify sample and its judging order (draw-2026-12-24-s14.py with seed 8 and
session 15's paths; run as committed).

usage: cd /tmp/mut-s15 && python draw-2026-12-24-s15.py OUTDIR   (writes OUTDIR/sample-raw.json and the order)
"""

import json
import random
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, "/tmp/mut-s15/tools")
import mutation_sample as ms  # noqa: E402

names = ms._results()
gen = Counter(n.split(".")[1] for n in names)
s = ms.sample(80, 8)
v = s["verify"]
assert len(v) == 80 and all(n.startswith("wheelbot_cas.verify.") for n in v)
order = random.Random(8).sample(sorted(v), 80)
out = Path(sys.argv[1])
json.dump(
    {"generated": dict(gen, total=sum(gen.values())), "sample": {"verify": v}},
    open(out / "sample-raw.json", "w"),
    indent=1,
)
(out / "order-2026-12-24-s15.txt").write_text("\n".join(order) + "\n")
print(dict(gen), len(v))
