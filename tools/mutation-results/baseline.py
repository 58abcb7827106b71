"""The clean-code check of a judging's kills (session 18; the medium gap of helper-87's review of session 17).

A kill counts only if the test that failed under the mutant passes on the clean code. A test judged in a reduced
selection (judge.sh's MODE "contexts" or "reduced") runs without some tests that precede it in the layer's run, so
an order-dependent test could fail there on the clean code too — a false kill. For every killed mutant of RESULTS
(exit 1, a failed test; exit 2, a test module that failed to collect) this reads the first failing test (or the
module that failed to collect) from its log OUT/NAME.log, and runs each distinct one alone on the clean code with
judge.sh (MUTANT_UNDER_TEST names no mutant, so every trampoline runs the original; the same pytest options and
--deselects). A test that passes alone on the clean code, run after no other test, is not failing for want of an
earlier one. One that fails alone is listed as a suspect: its kills are not counted until its mutant's whole
argument file passes on the clean code. Not ruled out (helper-88's review): an earlier test of the reduced selection
that breaks shared state which, in the whole run, a test in between repairs — replaying each argument file on the
clean code up to its failing entry would, at about the judging's cost again.

usage: TREE=/tmp/mut-sN/mutants python tools/mutation-results/baseline.py RESULTS JUDGE_OUT BASE_OUT
       writes BASE_OUT/results.txt (judge.sh's lines for the clean runs, names wheelbot_cas.verify.clean_K) and
       BASE_OUT/kills.tsv: MUTANT<TAB>FIRST FAILURE<TAB>CLEAN RUN NAME<TAB>CLEAN EXIT
"""

import os
import re
import subprocess
import sys

if len(sys.argv) != 4 or "TREE" not in os.environ:
    sys.exit(__doc__.split("usage: ")[1])
results, judge_out, base_out = sys.argv[1:4]
judge = os.path.join(os.path.dirname(os.path.abspath(__file__)), "judge.sh")
SUMMARY = re.compile(r"^(?:FAILED|ERROR) (.*)$", re.M)


def node_id(rest: str) -> str:
    """The node id of a short-summary line's rest ("ID" or "ID - MESSAGE"; a parameter id may hold spaces): up to
    the first "]" after the "[" that ends the line or is followed by " - ", else up to the first " - "."""
    head = rest.split(" - ", 1)[0]
    if "::" in head and "[" in head.split("::", 1)[1]:
        i = rest.index("[", rest.index("::"))
        for m in re.finditer(r"\](?= - |$)", rest[i:]):
            return rest[: i + m.end()]
    return head


kills, crashes = [], []
for line in open(results):
    name, rc, *_ = line.split()
    if rc in ("134", "139"):
        crashes.append(name)  # a crash has no summary line; not checked here (listed)
        continue
    if rc not in ("1", "2"):
        continue
    log = open(os.path.join(judge_out, name + ".log"), errors="replace").read()
    m = SUMMARY.search(log, log.find("short test summary info"))  # the summary's lines, not a captured output's
    if not m:
        sys.exit(f"baseline.py: {name}: exit {rc} but no FAILED/ERROR line in {judge_out}/{name}.log")
    kills.append((name, node_id(m.group(1).rstrip())))

os.makedirs(base_out, exist_ok=True)
done = {}
base_results = os.path.join(base_out, "results.txt")
if os.path.exists(base_results):
    for line in open(base_results):
        done[line.split()[0]] = line.split()[1]
first = sorted({t for _, t in kills})
# a test keeps the clean run name it had in an earlier call (helper-88's review: numbering the grown sorted list
# afresh gave one test's clean exit to another); new tests get the next numbers
clean_name = {}
tests_tsv = os.path.join(base_out, "tests.tsv")
if os.path.exists(tests_tsv):
    for line in open(tests_tsv):
        n, t = line.rstrip("\n").split("\t")
        clean_name[t] = n
for t in first:
    clean_name.setdefault(t, f"wheelbot_cas.verify.clean_{len(clean_name)}")
with open(tests_tsv, "w") as f:
    f.writelines(f"{n}\t{t}\n" for t, n in clean_name.items())
for i, t in enumerate(first):
    n = clean_name[t]
    if n not in done:
        print(f"[{i + 1}/{len(first)}] {t}", flush=True)
        args = os.path.join(os.path.abspath(base_out), n + ".args")  # an id may hold spaces: pytest's @file
        with open(args, "w") as f:
            f.write(t + "\n")
        subprocess.run([judge, n], env=dict(os.environ, OUT=base_out, TESTS="@" + args), check=False)
        for line in open(base_results):
            if line.split()[0] == n:
                done[n] = line.split()[1]
with open(os.path.join(base_out, "kills.tsv"), "w") as f:
    for name, t in kills:
        f.write(f"{name}\t{t}\t{clean_name[t]}\t{done.get(clean_name[t], '?')}\n")
suspects = sorted({t for _, t in kills if done.get(clean_name[t]) != "0"})
print(f"{len(kills)} kills, {len(first)} distinct first failures, {len(suspects)} failing alone on the clean code")
if crashes:
    print(f"{len(crashes)} crash kills (exit 134/139), not checked:", *crashes)
for t in suspects:
    print("  suspect:", t, "exit", done.get(clean_name[t]))
