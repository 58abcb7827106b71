#!/bin/bash
# writes tools/mutation-results/2026-12-24-s10.json from the session-10 judge outputs (helper meas7)
cd "$(dirname "$(readlink -f "$0")")" && . /work/wt/mutmut-venv/bin/activate
python report-2026-12-24-s7.py order-2026-12-24-s10.txt /tmp/mut-s10-judge/results.txt /tmp/mut-s10-judge/uncovered.json \
  /tmp/mut-s10-judge/judgements.json "" "" /tmp/mut-s10-judge "" /tmp/mut-s10-judge/header.json prefix > 2026-12-24-s10.json
