#!/bin/bash
# Session 10's driver (= session 9's with the s10 paths): judge the mutants of ORDER (one name a line: the seeded interleaved order) in that order.
# Several drivers may share one order: a mutant is claimed first (mkdir OUT/claim/NAME, atomic), each driver takes
# the next unclaimed one. A verify mutant whose line in COVER (name<TAB>ids|WHOLE|NONE, covering-2026-12-24-s8.py
# --files) has ids is judged on those test files (reduced selection), NONE is recorded as "no covering test" with no
# run, WHOLE or no line: the layer's whole selection. Graph and sim mutants: always the whole selection.
# Stops before the next mutant when OUT/stop exists.  usage: drive-2026-12-24-s10.sh ORDER [COVER] [OUT]
order=$1; cover=${2:-/tmp/mut-s10-judge/cover-verify.tsv}; out=${3:-/tmp/mut-s10-judge}
judge="$(dirname "$(readlink -f "$0")")/judge-2026-12-24-s10.sh"
mkdir -p "$out/claim"
while read -r n; do
  [ -e "$out/stop" ] && break
  grep -q "^$n " "$out/results.txt" 2>/dev/null && continue
  mkdir "$out/claim/$n" 2>/dev/null || continue
  ids=WHOLE
  case $n in wheelbot_cas.verify.*) [ -f "$cover" ] && ids=$(awk -F'\t' -v n="$n" '$1==n{print $2}' "$cover"); ids=${ids:-WHOLE};; esac
  case $ids in
    NONE) echo "$n nocov 0s $(cut -d' ' -f1 /proc/loadavg) none" >> "$out/results.txt";;
    WHOLE) "$judge" "$n" /tmp/mut-s10/mutants "$out";;
    *) TESTS="$ids" "$judge" "$n" /tmp/mut-s10/mutants "$out";;
  esac
done < "$order"
