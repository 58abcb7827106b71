#!/bin/bash
# judge one mutant directly: its layer's selected tests, -x; exit 0 = survived
n=$1; cd /tmp/mut-mutmut2/mutants; . /work/wt/mutmut2-venv/bin/activate
case $n in
 wheelbot_cas.graph.*) t="tests/graph";;
 wheelbot_cas.sim.*) t="tests/sim";;
 wheelbot_cas.verify.*) t="tests/verify/test_checkers.py tests/verify/test_soundness.py tests/verify/test_check_entry_points.py tests/verify/test_mutation.py tests/verify/test_bound_along_evidence.py tests/verify/test_check_runs_evidence.py tests/verify/test_decompose.py tests/verify/test_undefined.py tests/verify/test_closing.py tests/verify/test_search.py tests/verify/test_claims_plant.py tests/verify/test_chain_certificates.py";;
esac
s=$(date +%s)
MUTANT_UNDER_TEST=$n timeout 300 nice -n 10 python -m pytest -x -q -m "not slow" -p no:cacheprovider --deselect tests/graph/test_registry.py::test_readme_law_tables_are_the_registrys --deselect tests/verify/test_chain_certificates.py::test_committed_chains_replay_and_say_what_they_do_not_replay $t > /tmp/mutmut2-judge/$n.log 2>&1
rc=$?
echo "$n $rc $(( $(date +%s) - s ))s" >> /tmp/mutmut2-judge/results.txt
