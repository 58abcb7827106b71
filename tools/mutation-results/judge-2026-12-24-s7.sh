#!/bin/bash
# Judge one mutant directly (session 7): MUTANT_UNDER_TEST=<name> pytest -x on its layer's [tool.mutmut] tests,
# inside mutmut's generated (and byte-compiled) mutants/ tree. Exit 1 = killed, 0 = survived, 124 = timeout (1200 s).
# usage: judge-2026-12-24-s7.sh NAME [TREE] [OUT]   (TREE: the mutants/ folder, OUT: the results folder)
# The layer's tests: every [tool.mutmut] selected file that reaches the layer (verify: the selected tests/verify
# files and tests/test_certificates*.py; sim: tests/sim, tests/test_plant.py, tests/test_simulation.py; graph:
# tests/graph), with the selection's --deselects (the comparisons with committed generated text), and two more:
# test_mutation.py's committed-measured-run and check-origin tests FAIL in mutmut's mutants/ tree with no mutant
# active (mutation._origin reads the call stack, and the trampolines add frames), so they cannot judge a mutant
# there (found in session 7: they "killed" 20 of 38 verify mutants in a first pass; 18 of session 6's verify kills
# were by the first of them).
# Session 8 options (unset: session 7's command): SEL, the pyproject.toml whose [tool.mutmut] selection is read
# (session 8: `git show 736b529:pyproject.toml`, branch mut4's last commit, whose tests/ are byte-identical to the
# mutants/ tree's; the default /work/wt/mut4/pyproject.toml is gone); TESTS, the test ids or files to run instead
# of the layer's whole selection (the selected tests that execute the mutated function: covering-2026-12-24-s8.py).
# A results line then ends with the selection run: whole or reduced. Exit 5 = no test collected.
n=$1; tree=${2:-/tmp/mut-mut4/mutants}; out=${3:-/tmp/mut4-judge}
cd "$tree" || exit 3
. /work/wt/mutmut-venv/bin/activate
sel=$(python - <<'P'
import tomllib
import os
sel = tomllib.load(open(os.environ.get("SEL", "/work/wt/mut4/pyproject.toml"), "rb"))["tool"]["mutmut"]
print(" ".join(sel["pytest_add_cli_args_test_selection"]))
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
echo "$n $rc $(( $(date +%s) - s ))s $(cut -d' ' -f1 /proc/loadavg)${SEL:+ $mode}" >> "$out/results.txt"
