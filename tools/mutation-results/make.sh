#!/bin/bash
# Write tools/mutation-results/NAME.json from a direct judgement's outputs with report-2026-12-24-s7.py (per layer
# the longest complete prefix of the layer's order, killed / (judged - equivalent), 95 % Wilson via scipy's
# binomtest), and copy its inputs beside it as header-NAME.json, judgements-NAME.json, results-NAME.txt (and,
# with RESULTS_AFTER, results-NAME-after.txt). Session 11 (helper meas8): make-2026-12-24-s10.sh with its paths
# taken from the environment.
#
# OUT: the judge outputs (results.txt, header.json, judgements.json, uncovered.json and the NAME.log files);
# RESULTS: the results files counted (comma-separated; a later line for a name replaces an earlier one), by
# default OUT/results.txt; the "after" score counts the survivors that JUDGEMENTS says "killed by …" (e.g. by
# tests added later, each kill checked in RESULTS_AFTER's judgement), so RESULTS_AFTER is only copied, not
# counted; NEW: comma-separated test files whose first failure is reported as "killed first by a new test file".
#
# usage: ORDER=order.txt OUT=/tmp/mut-sN-judge [RESULTS=a,b] [RESULTS_AFTER=file] [NEW=f1,f2]
#        [HEADER=OUT/header.json] [JUDGEMENTS=OUT/judgements.json] [UNCOVERED=OUT/uncovered.json] make.sh NAME
usage() {
  sed -n '/^# usage:/,/make.sh NAME$/p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
[ $# -eq 1 ] || usage
name=$1
[ -n "$ORDER" ] && [ -n "$OUT" ] || usage
here="$(dirname "$(readlink -f "$0")")"
ORDER=$(readlink -f "$ORDER")
RESULTS=${RESULTS:-$OUT/results.txt}
HEADER=${HEADER:-$OUT/header.json}
JUDGEMENTS=${JUDGEMENTS:-$OUT/judgements.json}
UNCOVERED=${UNCOVERED:-$OUT/uncovered.json}
for f in "$ORDER" "$HEADER" "$JUDGEMENTS" "$UNCOVERED" ${RESULTS//,/ } $RESULTS_AFTER; do
  [ -f "$f" ] || { echo "make.sh: $f does not exist" >&2; exit 2; }
done
. "${VENV:-/work/wt/mutmut-venv}/bin/activate" || exit 2
cd "$here" || exit 2
python report-2026-12-24-s7.py "$ORDER" "$RESULTS" "$UNCOVERED" "$JUDGEMENTS" "" "" "$OUT" "$NEW" "$HEADER" prefix \
  > "$name.json.tmp" && mv "$name.json.tmp" "$name.json" || { rm -f "$name.json.tmp"; exit 1; }
cp "$HEADER" "header-$name.json"
cp "$JUDGEMENTS" "judgements-$name.json"
cat ${RESULTS//,/ } > "results-$name.txt"
[ -z "$RESULTS_AFTER" ] || cp "$RESULTS_AFTER" "results-$name-after.txt"
