#!/bin/bash
# Judge one codegen/ or config/ mutant directly (session 7): MUTANT_UNDER_TEST=<name> pytest -x on its layer's
# [tool.mutmut] tests, inside mutmut's generated mutants/ tree (byte-compiled once: python -m compileall).
# The s6 judge (judge-2026-12-23-s6.sh) with the codegen selection of this session (the footprint's units and the
# generated project's own checks added). Exit 1 = killed, 0 = survived, 124 = timeout (600 s); 139/134 (crash) = killed.
# usage: judge-2026-12-24-s7-codegen-config.sh NAME [TREE] [OUT]   (TREE: the mutants/ folder, OUT: results folder)
n=$1; tree=${2:-/tmp/mut-mut5/mutants}; out=${3:-/tmp/mut5-judge}
cd "$tree" || exit 3
. /work/wt/mutmut2-venv/bin/activate
case $n in
 wheelbot_cas.config.*) t="tests/config";;
 wheelbot_cas.codegen.*) t="tests/codegen/test_footprint_units.py tests/codegen/test_generated_project.py tests/codegen/test_params_and_harness.py tests/codegen/test_equivalence.py tests/codegen/test_clamp.py";;  # fast files first: -x stops earlier
 *) echo "not a codegen/config mutant: $n" >&2; exit 3;;
esac
s=$(date +%s)
MUTANT_UNDER_TEST=$n timeout 600 nice -n 10 python -m pytest -x -q -m "not slow" -p no:cacheprovider $t > "$out/$n.log" 2>&1
rc=$?
echo "$n $rc $(( $(date +%s) - s ))s $(cut -d' ' -f1 /proc/loadavg)" >> "$out/results.txt"
exit $rc
