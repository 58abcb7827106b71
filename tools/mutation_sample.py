"""A deterministic random sample of mutmut's mutants per layer, run, and scored with a binomial interval.

Issue 17 item 5: the code's mutation score over graph/, config/, sim/, verify/ and codegen/. A full run
(about 18 000 mutants) does not fit the 2 shared cores, so this draws ``--per-layer`` mutants of each
layer with ``random.Random(seed)`` from the sorted mutant names, runs them with ``mutmut run NAME …``
and reports per layer killed / (killed + survived) with the exact (Clopper-Pearson) 95 % interval of
``scipy.stats.binomtest``. Run it in a copy of the tree (mutmut writes ``mutants/`` there), after one
``mutmut run`` has generated the mutants and collected the test statistics::

    python tools/mutation_sample.py --per-layer 20 --seed 0            # sample, run, report
    python tools/mutation_sample.py --per-layer 20 --seed 0 --report   # report what has run
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
from pathlib import Path

from mutmut.stats import status_by_exit_code
from scipy.stats import binomtest

LAYERS = ("graph", "config", "sim", "verify", "codegen")


def _results() -> dict[str, int | None]:
    out: dict[str, int | None] = {}
    for meta in sorted(Path("mutants/wheelbot_cas").rglob("*.meta")):
        out.update(json.loads(meta.read_text())["exit_code_by_key"])
    return out


def sample(per_layer: int, seed: int) -> dict[str, list[str]]:
    """``per_layer`` mutant names of each layer, drawn deterministically (sorted names, one seeded RNG)."""
    names = sorted(_results())
    rng = random.Random(seed)
    out = {}
    for layer in LAYERS:
        own = [n for n in names if n.startswith(f"wheelbot_cas.{layer}.")]
        out[layer] = sorted(rng.sample(own, min(per_layer, len(own))))
    return out


def report(picked: dict[str, list[str]]) -> str:
    res = _results()
    head = "| layer | mutants (of all) | killed | survived | other | score | 95 % interval |"
    lines = [head, "|---|---|---|---|---|---|---|"]
    for layer, names in picked.items():
        total = sum(n.startswith(f"wheelbot_cas.{layer}.") for n in res)
        status = [status_by_exit_code[res[n]] if res.get(n) is not None else "not run" for n in names]
        killed, survived = status.count("killed"), status.count("survived")
        other = len(status) - killed - survived
        if killed + survived:
            ci = binomtest(killed, killed + survived).proportion_ci(0.95, method="exact")
            score = f"{100 * killed / (killed + survived):.0f} %"
            interval = f"[{100 * ci.low:.0f} %, {100 * ci.high:.0f} %]"
        else:
            score = interval = "–"
        lines.append(f"| {layer} | {len(names)} ({total}) | {killed} | {survived} | {other} | {score} | {interval} |")
        lines += [f"  - survived: `{n}`" for n, s in zip(names, status, strict=True) if s == "survived"]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-layer", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--report", action="store_true", help="only report the sample's results so far")
    ap.add_argument("--max-children", type=int, default=2)
    args = ap.parse_args()
    picked = sample(args.per_layer, args.seed)
    if not args.report:
        names = [n for layer in LAYERS for n in picked[layer]]
        subprocess.run(["mutmut", "run", "--max-children", str(args.max_children), *names], check=False)
    print(report(picked))
    return 0


if __name__ == "__main__":
    sys.exit(main())
