"""Per-layer report of the session-7 direct judgement (2026-12-24-s7.json); the session-6 report plus, per killed
mutant, the first failing test (read from its judge log in LOGS) so that a kill by a test file added in this
session (NEW, comma-separated file names) is told apart.

usage: report-2026-12-24-s7.py ORDER RESULTS UNCOVERED JUDGEMENTS POP_BEFORE POP_AFTER LOGS NEW [HEADER] > out.json

Session 8 (2026-12-24-s8.json) extends it: RESULTS and LOGS may be comma-separated lists (the session-7 and the
session-8 judge outputs of the same tree, later ones first-class: a later line for a name replaces an earlier
one, a log is read from the last folder that has it); a results line ``NAME nocov …`` (session 8's judge found
no selected test executing the function: no run) counts as no covering test; a run that stopped at collection
(exit 2 or 4) with the mutant's own function in the traceback (the mutant breaks the import) is a kill; a fifth
field of a results line says which selection ran (``whole`` or ``reduced``) and is reported; HEADER (a JSON
object) is written first; and per layer the equivalents, the score without them and the whole sample's bounds
(every mutant not judged counted as survived / as killed) are added.

Session 9 (2026-12-24-s9.json): a tenth argument ``prefix`` counts, per layer, only the longest complete prefix of
the layer's order (every mutant in it judged, or without a covering test): since the order is a seeded random
permutation, that prefix is a uniform random sub-sample of the layer whatever the stop time; mutants judged beyond
it are listed (``judged_beyond_prefix``) and not counted.

ORDER: the judging order (one mutant a line); RESULTS: judge-2026-12-24-s7.sh's results.txt (name, exit code,
seconds, load; a later line for the same name replaces an earlier one, e.g. a timeout judged again with a longer
limit); UNCOVERED: JSON list of the sampled mutants whose function no selected test executes (coverage of the
clean selection); POP_BEFORE/POP_AFTER: uncovered-2026-12-23-s6.py's whole-population counts before and after
the new tests; JUDGEMENTS: JSON {name: "equivalent: ..." | "killed by ... (kill checked)" | "left: ..."}.
The judged part of a layer is its order up to the last mutant run; a mutant with no covering test in it is
judged without a run (it cannot be killed) and is not killed: "score" counts it as survived, "score_reached"
leaves it out.
"""

import json
import re
import sys
from pathlib import Path

from scipy.stats import binomtest

LAYERS = ("graph", "sim", "verify", "config", "codegen")


def ci(a, b):
    if not b:
        return None
    c = binomtest(a, b).proportion_ci(0.95, method="wilson")
    return [round(c.low, 3), round(c.high, 3)]


def find_log(logs, name: str) -> Path | None:
    """The judge log of ``name`` from the last folder of ``logs`` (comma-separated) that has one."""
    found = [Path(d) / f"{name}.log" for d in (logs or "").split(",") if d and (Path(d) / f"{name}.log").exists()]
    return found[-1] if found else None


def breaks_import(log: Path | None, name: str) -> bool:
    """A collection/usage error (exit 2 or 4) raised from the mutant's own function: the mutant breaks the import."""
    if log is None:
        return False
    short = name.rsplit(".", 1)[-1]
    return re.search(rf"in {re.escape(short)}\b", log.read_text(errors="replace")) is not None


def first_failure(log: Path | None) -> str | None:
    """The first ``FAILED tests/...::test`` (or ``ERROR``) line of a pytest -x log, as ``file::test``."""
    if log is None or not log.exists():
        return None
    m = re.search(r"^(?:FAILED|ERROR) (\S+)", log.read_text(errors="replace"), re.M)
    return m.group(1) if m else None


def main(
    order_path, results_path, uncovered_path, judgements_path, pop_before=None, pop_after=None, logs=None, new="",
    header=None, prefix="",
):  # fmt: skip
    order = [ln.strip() for ln in open(order_path) if ln.strip()]
    res, mode = {}, {}
    unc = set(json.load(open(uncovered_path)))
    for path in results_path.split(","):
        for ln in open(path):
            n, rc, t, *rest = ln.split()
            if rc == "nocov":
                unc.add(n)
                continue
            rc = int(rc)
            if rc in (2, 4) and breaks_import(find_log(logs, n), n):
                rc = 1
            res[n] = (rc, int(t[:-1]))
            if len(rest) > 1:
                mode[n] = rest[1]
    extra = json.load(open(judgements_path))
    out = dict(json.load(open(header))) if header else {}
    out["layers"] = {}
    for layer in LAYERS:
        names = [n for n in order if n.startswith(f"wheelbot_cas.{layer}.")]
        # the judged part of the layer's random order: up to its last judged mutant (an uncovered one needs no
        # run and is judged where the order reaches it, so the judged ones stay a uniform random subset)
        last = max((i for i, n in enumerate(names) if n in res), default=-1)
        if all(n in res or n in unc for n in names):  # the whole order was reached
            last = len(names) - 1
        beyond = []
        if prefix:  # the longest complete prefix of the layer's order
            last = next((i for i, n in enumerate(names) if n not in res and n not in unc), len(names)) - 1
            beyond = [n for n in names[last + 1 :] if n in res or n in unc]
        nocov = [n for n in names[: last + 1] if n in unc]
        judged = {n: res[n] for n in names[: last + 1] if n in res and n not in unc}
        # exit 1: a test failed; 128 + signal (139 SIGSEGV, 134 SIGABRT): the test process crashed, also a kill
        k = [n for n, (rc, _) in judged.items() if rc in (1, 134, 139)]
        s = [n for n, (rc, _) in judged.items() if rc == 0]
        to = [n for n, (rc, _) in judged.items() if rc == 124]
        oth = [n for n, (rc, _) in judged.items() if rc not in (0, 1, 124, 134, 139)]
        lost = s + nocov
        eq = [n for n in lost if extra.get(n, "").startswith("equivalent")]
        kt = [n for n in lost if extra.get(n, "").startswith("killed")]
        kt_reached = [n for n in kt if n not in unc]
        eq_reached = [n for n in eq if n not in unc]
        before = [len(k), len(k) + len(s) + len(nocov)]
        after = [len(k) + len(kt), before[1] - len(eq)]
        before_r = [len(k), len(k) + len(s)]
        after_r = [len(k) + len(kt_reached), before_r[1] - len(eq_reached)]
        out["layers"][layer] = {
            "sample": len(names),
            "judged": len(judged) + len(nocov),
            "killed": k,
            "survived": s,
            "no_covering_test": nocov,
            "timeout": to,
            "other": oth,
            "not_judged": [n for n in names if n not in judged and n not in nocov],
            "no_covering_test_in_whole_sample": sum(n in unc for n in names),
            "score_before": before,
            "wilson95_before": ci(*before),
            "score_after_new_tests_excluding_equivalent": after,
            "wilson95_after": ci(*after),
            "score_reached_before": before_r,
            "wilson95_reached_before": ci(*before_r),
            "score_reached_after": after_r,
            "wilson95_reached_after": ci(*after_r),
            "seconds": {n: t for n, (_, t) in judged.items()},
        }
        if mode:
            out["layers"][layer]["selection_run"] = {n: mode.get(n, "whole") for n in judged}
            not_judged = len(names) - len(judged) - len(nocov)
            eq_all = [n for n in names if extra.get(n, "").startswith("equivalent")]
            out["layers"][layer].update({
                "equivalent": eq,
                "score_excluding_equivalent": [len(k), before[1] - len(eq)],
                "wilson95_excluding_equivalent": ci(len(k), before[1] - len(eq)),
                "whole_sample_not_judged_as_survived": [len(k), len(names) - len(eq_all)],
                "wilson95_whole_sample_lower": ci(len(k), len(names) - len(eq_all)),
                "whole_sample_not_judged_as_killed": [len(k) + not_judged, len(names) - len(eq_all)],
                "wilson95_whole_sample_upper": ci(len(k) + not_judged, len(names) - len(eq_all)),
            })  # fmt: skip
        if prefix:
            out["layers"][layer]["judged_beyond_prefix"] = beyond
        if logs:
            first = {n: first_failure(find_log(logs, n)) for n in k}
            new_files = [f for f in new.split(",") if f]
            by_new = [n for n, f in first.items() if f and any(f.startswith(x) for x in new_files)]
            out["layers"][layer]["first_failing_test"] = first
            out["layers"][layer]["killed_first_by_a_new_test_file"] = by_new
    if pop_before:
        before, after = json.load(open(pop_before)), json.load(open(pop_after))
        out["no_covering_test_population"] = {
            layer: {
                "mutants": before[layer]["mutants"],
                "before": before[layer]["no_covering_test"],
                "after_new_tests": after[layer]["no_covering_test"],
                "max_score_before": round(1 - before[layer]["no_covering_test"] / before[layer]["mutants"], 4),
                "max_score_after": round(1 - after[layer]["no_covering_test"] / after[layer]["mutants"], 4),
                "by_file_before": before[layer]["by_file"],
                "by_file_after": after[layer]["by_file"],
            }
            for layer in LAYERS
        }
    out["survivor_judgement"] = extra
    return out


if __name__ == "__main__":
    print(json.dumps(main(*sys.argv[1:11]), indent=1, ensure_ascii=False))
