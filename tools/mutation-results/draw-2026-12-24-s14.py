"""Session 14 (meas11): the seed-7 verify sample and its judging order, as drawn at 20:30 UTC (/tmp/mut-s14-judge/
draw.py, reformatted for ruff afterwards; same statements).

usage: cd /tmp/mut-s14 && python draw-2026-12-24-s14.py OUTDIR   (writes OUTDIR/sample-raw.json and the order)
"""

import json
import random
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, "/tmp/mut-s14/tools")
import mutation_sample as ms  # noqa: E402

names = ms._results()
gen = Counter(n.split(".")[1] for n in names)
s = ms.sample(80, 7)
v = s["verify"]
assert len(v) == 80 and all(n.startswith("wheelbot_cas.verify.") for n in v)
order = random.Random(7).sample(sorted(v), 80)
out = Path(sys.argv[1])
json.dump(
    {"generated": dict(gen, total=sum(gen.values())), "sample": {"verify": v}},
    open(out / "sample-raw.json", "w"),
    indent=1,
)
(out / "order-2026-12-24-s14.txt").write_text("\n".join(order) + "\n")
print(dict(gen), len(v))
