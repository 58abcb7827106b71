#!/bin/bash
# Judge one mutant directly (session 8): the session-7 judge (judge-2026-12-24-s7.sh) with two changes.
# 1. The selection is read from SEL (default /tmp/judge-736/pyproject.toml = `git show 736b529:pyproject.toml`,
#    branch mut4's last commit, whose tests/ are byte-identical to the mutants/ tree's). The s7 script read
#    /work/wt/mut4/pyproject.toml (gone); /tmp/mut-mut4/pyproject.toml is NOT the same selection (an earlier state:
#    it lacks 7 of mut4's tests/verify files and the two --deselects, which this script passes anyway).
# 2. Optional TESTS: the test node ids to run instead of the layer's whole selection (the selected tests that
#    execute the mutated function, from coverage with per-test contexts of the clean selection; see
#    covering-2026-12-24-s8.py). Unset: the layer's whole selection, as in session 7.
# Exit 1 = killed, 0 = survived, 124 = timeout, 5 = no test collected.
# usage: [TESTS="id ..."] judge-2026-12-24-s8.sh NAME [TREE] [OUT]
n=$1; tree=${2:-/tmp/mut-mut4/mutants}; out=${3:-/tmp/judge-s8}
cd "$tree" || exit 3
. /work/wt/mutmut-venv/bin/activate
sel=$(SEL=${SEL:-/tmp/judge-736/pyproject.toml} python - <<'P'
import os, tomllib
print(" ".join(tomllib.load(open(os.environ["SEL"], "rb"))["tool"]["mutmut"]["pytest_add_cli_args_test_selection"]))
P
)
pick() { for f in $sel; do case $f in $1) echo -n "$f ";; esac; done; }
case $n in
 wheelbot_cas.graph.*) t=$(pick 'tests/graph*');;
 wheelbot_cas.config.*) t=$(pick 'tests/config*');;
 wheelbot_cas.sim.*) t="$(pick 'tests/sim*') tests/test_plant.py tests/test_simulation.py";;
 wheelbot_cas.codegen.*) t=$(pick 'tests/codegen/*');;
 wheelbot_cas.verify.*) t="$(pick 'tests/verify/*') $(pick 'tests/test_certificates*')";;
esac
mode=whole
if [ -n "$TESTS" ]; then t=$TESTS; mode=reduced; fi
s=$(date +%s)
MUTANT_UNDER_TEST=$n timeout ${JUDGE_TIMEOUT:-1200} nice -n 10 python -m pytest -x -q -m "not slow" -p no:cacheprovider \
  --deselect tests/graph/test_registry.py::test_readme_law_tables_are_the_registrys \
  --deselect tests/verify/test_chain_certificates.py::test_committed_chains_replay_and_say_what_they_do_not_replay \
  --deselect tests/test_certificates.py::test_committed_certificates_are_what_the_claims_regenerate \
  --deselect tests/test_certificates_vdot_map.py::test_committed_vdot_map_is_what_the_code_regenerates \
  --deselect tests/verify/test_mutation.py::test_committed_measured_run_is_what_its_rows_say_and_its_rows_are_the_seeded_sample \
  --deselect tests/verify/test_mutation.py::test_check_origin_is_who_called_the_checker \
  $t > "$out/$n.log" 2>&1
rc=$?
echo "$n $rc $(( $(date +%s) - s ))s $(cut -d' ' -f1 /proc/loadavg) $mode" >> "$out/results.txt"
