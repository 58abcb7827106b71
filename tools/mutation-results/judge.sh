#!/bin/bash
# Judge one mutmut mutant directly: MUTANT_UNDER_TEST=NAME pytest -x -m "not slow" in the mutants tree, nice NICE,
# a time limit, the [tool.mutmut] --deselects; one line "NAME EXIT SECONDSs LOAD MODE" appended to OUT/results.txt
# and pytest's output in OUT/NAME.log. Session 11 (helper meas8): the dated copies judge-2026-12-24-s10.sh and
# earlier, with their session's paths written in, made into one script whose paths come from the environment
# (the dated copies stay as the records of their sessions). Session 14: the nice level from NICE (default 10), as
# session 13's judge-2026-12-24-s13.sh had it, so no dated copy is needed for it.
#
# Which tests judge the mutant is its layer's part of the selection SEL (a pyproject.toml whose [tool.mutmut]
# pytest_add_cli_args_test_selection lists the test files/folders; the mutants tree's tests/ are that tree's):
#   graph: tests/graph*; config: tests/config*; codegen: tests/codegen/*;
#   sim: tests/sim* + the selected tests/reporting/* + tests/test_plant.py + tests/test_simulation.py;
#   verify: the selected tests/verify/* + tests/test_certificates*.
# TESTS (space-separated test files or node ids) replaces the layer's part: a reduced selection, recorded as
# MODE "reduced" (e.g. the covering files of covering-2026-12-24-s8.py --files); without it MODE is "whole";
# TESTS="@FILE" (pytest's argument file, from cover_contexts.py) is recorded as MODE "contexts".
# Exit 1 (a test failed or collection failed), 134/139 (crash) = killed, 0 = survived, 124 = timeout.
# The --deselects are the tests that compare with byte-compared generated files (issue 17 does not count their
# kills); session 16 added session 16's preamble test, which compares the sheet's preamble with symbolic/README.md.
#
# usage: TREE=/tmp/mut-sN/mutants OUT=/tmp/mut-sN-judge [SEL=/tmp/mut-sN/pyproject.toml] [TESTS="…"]
#        [JUDGE_TIMEOUT=1200] [VENV=/work/wt/mutmut-venv] [NICE=10] judge.sh NAME
#   SEL defaults to TREE/../pyproject.toml (the measurement copy's own selection).
usage() {
  sed -n '/^# usage:/,/^#   SEL/p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
[ $# -eq 1 ] || usage
n=$1
[ -n "$TREE" ] && [ -n "$OUT" ] || usage
[ -d "$TREE" ] || { echo "judge.sh: TREE=$TREE is not a folder" >&2; exit 2; }
mkdir -p "$OUT" || exit 2
SEL=${SEL:-$(dirname "$(readlink -f "$TREE")")/pyproject.toml}
[ -f "$SEL" ] || { echo "judge.sh: SEL=$SEL does not exist" >&2; exit 2; }
. "${VENV:-/work/wt/mutmut-venv}/bin/activate" || exit 2
cd "$TREE" || exit 2
sel=$(SEL=$SEL python - <<'P'
import os
import tomllib

sel = tomllib.load(open(os.environ["SEL"], "rb"))["tool"]["mutmut"]
print(" ".join(sel["pytest_add_cli_args_test_selection"]))
P
) || { echo "judge.sh: no [tool.mutmut] pytest_add_cli_args_test_selection in $SEL" >&2; exit 2; }
pick() { for f in $sel; do case $f in $1) echo -n "$f ";; esac; done; }
case $n in
 wheelbot_cas.graph.*) t=$(pick 'tests/graph*');;
 wheelbot_cas.config.*) t=$(pick 'tests/config*');;
 wheelbot_cas.sim.*) t="$(pick 'tests/sim*') $(pick 'tests/reporting/*') tests/test_plant.py tests/test_simulation.py";;
 wheelbot_cas.codegen.*) t=$(pick 'tests/codegen/*');;
 wheelbot_cas.verify.*) t="$(pick 'tests/verify/*') $(pick 'tests/test_certificates*')";;
 *) echo "judge.sh: $n is not a mutant of graph, config, sim, codegen or verify" >&2; exit 2;;
esac
mode=whole
case $TESTS in
  "") ;;
  @*) t=$TESTS; mode=contexts;;
  *) t=$TESTS; mode=reduced;;
esac
s=$(date +%s)
MUTANT_UNDER_TEST=$n timeout "${JUDGE_TIMEOUT:-1200}" nice -n "${NICE:-10}" python -m pytest -x -q -m "not slow" -p no:cacheprovider \
  --deselect tests/graph/test_registry.py::test_readme_law_tables_are_the_registrys \
  --deselect tests/verify/test_chain_certificates.py::test_committed_chains_replay_and_say_what_they_do_not_replay \
  --deselect tests/test_certificates.py::test_committed_certificates_are_what_the_claims_regenerate \
  --deselect tests/test_certificates_vdot_map.py::test_committed_vdot_map_is_what_the_code_regenerates \
  --deselect tests/verify/test_mutation.py::test_committed_measured_run_is_what_its_rows_say_and_its_rows_are_the_seeded_sample \
  --deselect tests/verify/test_mutation.py::test_check_origin_is_who_called_the_checker \
  --deselect tests/verify/test_mutation_classes_s16.py::test_the_sheets_preamble_and_verdict_meanings_are_the_committed_sheets \
  $t > "$OUT/$n.log" 2>&1
rc=$?
echo "$n $rc $(( $(date +%s) - s ))s $(cut -d' ' -f1 /proc/loadavg) $mode" >> "$OUT/results.txt"
