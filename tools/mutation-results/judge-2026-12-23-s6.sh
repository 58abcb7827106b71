#!/bin/bash
# Judge one mutant directly (session 6): MUTANT_UNDER_TEST=<name> pytest -x on its layer's [tool.mutmut] tests,
# inside mutmut's generated mutants/ tree. Exit 1 = killed, 0 = survived, 124 = timeout (600 s).
# usage: judge-2026-12-23-s6.sh NAME [TREE] [OUT]   (TREE: the mutants/ folder, OUT: the results folder)
n=$1; tree=${2:-/tmp/mut-mut3/mutants}; out=${3:-/tmp/mut3-judge}
cd "$tree" || exit 3
. /work/wt/mutmut2-venv/bin/activate
case $n in
 wheelbot_cas.graph.*) t="tests/graph";;
 wheelbot_cas.config.*) t="tests/config";;
 wheelbot_cas.sim.*) t="tests/sim";;
 wheelbot_cas.codegen.*) t="tests/codegen/test_equivalence.py tests/codegen/test_clamp.py";;
 wheelbot_cas.verify.*) t="tests/verify/test_checkers.py tests/verify/test_soundness.py tests/verify/test_check_entry_points.py tests/verify/test_mutation.py tests/verify/test_bound_along_evidence.py tests/verify/test_check_runs_evidence.py tests/verify/test_decompose.py tests/verify/test_undefined.py tests/verify/test_closing.py tests/verify/test_search.py tests/verify/test_claims_plant.py tests/verify/test_chain_certificates.py";;
esac
s=$(date +%s)
MUTANT_UNDER_TEST=$n timeout 600 nice -n 10 python -m pytest -x -q -m "not slow" -p no:cacheprovider \
  --deselect tests/graph/test_registry.py::test_readme_law_tables_are_the_registrys \
  --deselect tests/verify/test_chain_certificates.py::test_committed_chains_replay_and_say_what_they_do_not_replay \
  $t > "$out/$n.log" 2>&1
rc=$?
echo "$n $rc $(( $(date +%s) - s ))s $(cut -d' ' -f1 /proc/loadavg)" >> "$out/results.txt"
