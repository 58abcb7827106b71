#!/bin/bash
# Session 10's judge (seed-3 sample, helper meas7): judge-2026-12-24-s7.sh's command with the selection of the
# measurement copy's own pyproject.toml (SEL = /tmp/mut-s10/pyproject.toml = main a343bd8's [tool.mutmut], whose
# tests/ are the mutants/ tree's), the tree /tmp/mut-s10/mutants and the results in /tmp/mut-s10-judge; TESTS as
# there. One change to the layer's files: sim/ also gets the selected tests/reporting files
# (tests/reporting/test_ensemble_simd_cli.py, added to [tool.mutmut] after session 9 for the sim survivors of
# --simd/--single basins and sweeps), which judge-2026-12-24-s7.sh's fixed sim list (tests/sim, test_plant.py,
# test_simulation.py) would leave out. Graph: tests/graph; verify: the selected tests/verify files and
# tests/test_certificates*.py (as session 9).  usage: [TESTS="…"] judge-2026-12-24-s10.sh NAME [TREE] [OUT]
n=$1; tree=${2:-/tmp/mut-s10/mutants}; out=${3:-/tmp/mut-s10-judge}
cd "$tree" || exit 3
. /work/wt/mutmut-venv/bin/activate
sel=$(SEL=${SEL:-/tmp/mut-s10/pyproject.toml} python - <<'P'
import tomllib
import os
sel = tomllib.load(open(os.environ["SEL"], "rb"))["tool"]["mutmut"]
print(" ".join(sel["pytest_add_cli_args_test_selection"]))
P
)
pick() { for f in $sel; do case $f in $1) echo -n "$f ";; esac; done; }
case $n in
 wheelbot_cas.graph.*) t=$(pick 'tests/graph*');;
 wheelbot_cas.config.*) t=$(pick 'tests/config*');;
 wheelbot_cas.sim.*) t="$(pick 'tests/sim*') $(pick 'tests/reporting/*') tests/test_plant.py tests/test_simulation.py";;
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
