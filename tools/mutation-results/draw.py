"""A seeded verify sample and its judging order: draw-2026-12-24-s15.py (session 15's, itself session 14's draw with
its seed and paths changed) with the seed and the file tag taken from the command line, so a session needs no dated
copy (session 16; the dated draw-*.py stay as the records of their sessions). Same statements: the sample is
tools/mutation_sample.py's sample(80, SEED)["verify"] over the mutants/ tree of the current folder (one RNG from the
sorted names of mutants/**/*.meta; with only verify generated the other layers are empty and draw nothing), the
order random.Random(SEED).sample(sorted(sample), 80), a uniform random permutation of it. Session 17: an optional
size N (default 80, the sessions' size) in place of both 80s; N = 80 draws exactly what the earlier sessions drew.
Any prefix of the order is a uniform random sub-sample, so judging may stop early and still count a sample.

usage: cd MEASUREMENT_COPY && python tools/mutation-results/draw.py SEED TAG OUTDIR [N]
       (writes OUTDIR/sample-raw.json and OUTDIR/order-TAG.txt, e.g. TAG 2026-12-25-s16)
"""

import json
import random
import sys
from collections import Counter
from pathlib import Path

if len(sys.argv) not in (4, 5):
    sys.exit(__doc__.split("usage: ")[1])
seed, tag, out = int(sys.argv[1]), sys.argv[2], Path(sys.argv[3])
size = int(sys.argv[4]) if len(sys.argv) == 5 else 80
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import mutation_sample as ms  # noqa: E402

names = ms._results()
gen = Counter(n.split(".")[1] for n in names)
s = ms.sample(size, seed)
v = s["verify"]
assert len(v) == size and all(n.startswith("wheelbot_cas.verify.") for n in v)
order = random.Random(seed).sample(sorted(v), size)
json.dump(
    {"generated": dict(gen, total=sum(gen.values())), "sample": {"verify": v}},
    open(out / "sample-raw.json", "w"),
    indent=1,
)
(out / f"order-{tag}.txt").write_text("\n".join(order) + "\n")
print(dict(gen), len(v))
