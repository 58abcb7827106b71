#!/bin/bash
# Judge the mutants of ORDER (one name a line, e.g. the committed seeded order) in that order with judge.sh of
# this folder. Session 11 (helper meas8): drive-2026-12-24-s10.sh with its paths taken from the environment.
#
# Several drivers may share one ORDER and OUT: a mutant is claimed first (mkdir OUT/claim/NAME, atomic), each
# driver takes the next unclaimed one; a name that already has a line in OUT/results.txt is skipped. A verify
# mutant whose line in COVER (NAME<TAB>files|WHOLE|NONE, from covering-2026-12-24-s8.py --files) names files is
# judged on those test files (reduced selection); NONE is recorded as "nocov" (no covering test) with no run; WHOLE
# or no line (or no COVER file): the layer's whole selection. Graph, sim, config and codegen mutants: always the whole
# selection. TESTS set in the environment overrides all of that (every mutant judged on exactly those tests).
# Session 17: a COVER line may also be NAME<TAB>@FILE (cover_contexts.py: the tests whose coverage contexts ran the
# mutated statements, as a pytest argument file), judged on those tests (judge.sh's MODE "contexts").
# Stops before the next mutant when OUT/stop exists.
#
# usage: ORDER=order.txt TREE=/tmp/mut-sN/mutants OUT=/tmp/mut-sN-judge [COVER=cover-verify.tsv]
#        [SEL=…] [TESTS="…"] [JUDGE_TIMEOUT=1200] [NICE=10] drive.sh
usage() {
  sed -n '/^# usage:/,/^#        \[SEL/p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
}
[ $# -eq 0 ] || usage
[ -n "$ORDER" ] && [ -n "$TREE" ] && [ -n "$OUT" ] || usage
[ -f "$ORDER" ] || { echo "drive.sh: ORDER=$ORDER does not exist" >&2; exit 2; }
# COVER is read afresh for every verify mutant: a driver may start before the coverage run has written it (its
# verify mutants are then judged on the whole selection until it exists)
[ -z "$COVER" ] || [ -f "$COVER" ] || echo "drive.sh: COVER=$COVER does not exist yet: whole selections until it does" >&2
judge="$(dirname "$(readlink -f "$0")")/judge.sh"
export TREE OUT SEL JUDGE_TIMEOUT VENV NICE
mkdir -p "$OUT/claim" || exit 2
fixed=$TESTS
while read -r n; do
  [ -z "$n" ] && continue
  [ -e "$OUT/stop" ] && break
  grep -q "^$n " "$OUT/results.txt" 2>/dev/null && continue
  mkdir "$OUT/claim/$n" 2>/dev/null || continue
  ids=WHOLE
  case $n in wheelbot_cas.verify.*) [ -f "$COVER" ] && ids=$(awk -F'\t' -v n="$n" '$1==n{print $2}' "$COVER"); ids=${ids:-WHOLE};; esac
  [ -n "$fixed" ] && ids=$fixed
  case $ids in
    NONE) echo "$n nocov 0s $(cut -d' ' -f1 /proc/loadavg) none" >> "$OUT/results.txt";;
    WHOLE) TESTS="" "$judge" "$n";;
    *) TESTS="$ids" "$judge" "$n";;
  esac
done < "$ORDER"
