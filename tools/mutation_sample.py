"""A deterministic random sample of mutmut's mutants per layer, run, and scored with a binomial interval.

Issue 17 item 5: the code's mutation score over graph/, config/, sim/, verify/ and codegen/. A full run
(about 18 000 mutants) does not fit the 2 shared cores, so this draws ``--per-layer`` mutants of each
layer with ``random.Random(seed)`` from the sorted mutant names, runs them with ``mutmut run NAME …``
and reports per layer killed / (killed + survived) with the 95 % Wilson score interval
(``scipy.stats.binomtest(...).proportion_ci(method="wilson")``). Run it in a copy of the tree (mutmut
writes ``mutants/`` there). The first call generates the mutants and collects mutmut's test statistics
(one ``mutmut run`` of a name that matches no mutant: it generates, runs the selection once, then stops
at "nothing matches")::

    python tools/mutation_sample.py --per-layer 40 --seed 0            # (generate,) sample, run, report
    python tools/mutation_sample.py --per-layer 40 --seed 0 --report   # report what has run

Which tests judge a mutant is ``[tool.mutmut]`` in pyproject.toml: the fast selection (``-m "not slow"``)
with the byte-compared generated-file tests left out (tests/codegen/test_files.py, the audit, the README
table and committed-chain comparisons are not selected or are ``--deselect``ed), and per mutant only the
selected tests that reached the mutated function in the statistics run. A mutant no selected test reaches
("no tests") is not killed: the report gives the score of the reached mutants and, beside it, the score
with "no tests" counted as survived.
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


BOOTSTRAP = "wheelbot_cas.__generate_and_collect_stats_only__"


def prepare(max_children: int) -> None:
    """Generate the mutants and collect the test statistics once (a no-op when ``mutants/`` has them)."""
    if any(Path("mutants/wheelbot_cas").rglob("*.meta")) and Path("mutants/mutmut-stats.json").exists():
        return
    # mutmut has no "generate only": a run of a name matching no mutant generates, collects the statistics
    # and then fails its "nothing matches" assertion; that failure is expected
    subprocess.run(["mutmut", "run", "--max-children", str(max_children), BOOTSTRAP], check=False)
    if not any(Path("mutants/wheelbot_cas").rglob("*.meta")):
        sys.exit("mutmut generated no mutants (see its output above)")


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


def _score(killed: int, judged: int) -> tuple[str, str]:
    """``killed / judged`` in per cent and its 95 % Wilson score interval ("–" for an empty denominator)."""
    if not judged:
        return "–", "–"
    ci = binomtest(killed, judged).proportion_ci(0.95, method="wilson")
    return f"{100 * killed / judged:.0f} %", f"[{100 * ci.low:.0f} %, {100 * ci.high:.0f} %]"


def report(picked: dict[str, list[str]]) -> str:
    res = _results()
    head = (
        "| layer | sample (of all) | killed | survived | no tests | not run / timeout / other | score (reached) "
        "| 95 % Wilson | score (no tests = survived) | 95 % Wilson |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|"]
    for layer, names in picked.items():
        total = sum(n.startswith(f"wheelbot_cas.{layer}.") for n in res)
        status = [status_by_exit_code[res[n]] if res.get(n) is not None else "not run" for n in names]
        killed, survived, none = status.count("killed"), status.count("survived"), status.count("no tests")
        other = len(status) - killed - survived - none
        cells = [_score(killed, killed + survived), _score(killed, killed + survived + none)]
        lines.append(
            f"| {layer} | {len(names)} ({total}) | {killed} | {survived} | {none} | {other} | "
            + " | ".join(c for pair in cells for c in pair)
            + " |"
        )
        shown = [(n, s) for n, s in zip(names, status, strict=True) if s not in ("killed", "no tests", "not run")]
        lines += [f"  - {s}: `{n}`" for n, s in shown]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-layer", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--report", action="store_true", help="only report the sample's results so far")
    ap.add_argument("--max-children", type=int, default=2)
    ap.add_argument(
        "--layers",
        nargs="+",
        choices=LAYERS,
        default=list(LAYERS),
        help="run (and report) only these layers; the sample of each is the same as without this option",
    )
    args = ap.parse_args()
    prepare(args.max_children)
    # drawn over all layers first, so a layer's sample does not depend on --layers
    picked = {k: v for k, v in sample(args.per_layer, args.seed).items() if k in args.layers}
    print(f"seed {args.seed}, {args.per_layer} per layer")
    if not args.report:
        names = [n for layer in args.layers for n in picked[layer]]
        subprocess.run(["mutmut", "run", "--max-children", str(args.max_children), *names], check=False)
    print(report(picked))
    return 0


if __name__ == "__main__":
    sys.exit(main())
