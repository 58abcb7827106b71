#!/bin/bash
# writes tools/mutation-results/2026-12-24-s9.json from the session-9 judge outputs
cd /work/wt/mut6/tools/mutation-results && . /work/wt/mutmut-venv/bin/activate
python report-2026-12-24-s7.py order-2026-12-24-s9.txt /tmp/mut-s9-judge/results.txt /tmp/mut-s9-judge/uncovered.json \
  /tmp/mut-s9-judge/judgements.json "" "" /tmp/mut-s9-judge "" /tmp/mut-s9-judge/header.json prefix > 2026-12-24-s9.json
