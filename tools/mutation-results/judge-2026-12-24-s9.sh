#!/bin/bash
# Session 9's judge (seed-2 sample): judge-2026-12-24-s7.sh with the selection of the measurement copy's own
# pyproject.toml (SEL; = branch mut6's [tool.mutmut], whose tests/ are the mutants/ tree's), the tree
# /tmp/mut-s9/mutants and the results in /tmp/mut-s9-judge; TESTS as there.
# usage: [TESTS="…"] judge-2026-12-24-s9.sh NAME [TREE] [OUT]
SEL=${SEL:-/tmp/mut-s9/pyproject.toml} exec "$(dirname "$0")/judge-2026-12-24-s7.sh" "$1" "${2:-/tmp/mut-s9/mutants}" "${3:-/tmp/mut-s9-judge}"
