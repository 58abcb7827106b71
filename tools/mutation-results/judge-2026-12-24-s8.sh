#!/bin/bash
# Session 8's judge: judge-2026-12-24-s7.sh with the selection of branch mut4's last commit (SEL) and the results
# in /tmp/judge-s8; TESTS as there. usage: [TESTS="…"] judge-2026-12-24-s8.sh NAME [TREE] [OUT]
SEL=${SEL:-/tmp/judge-736/pyproject.toml} exec "$(dirname "$0")/judge-2026-12-24-s7.sh" "$1" "${2:-/tmp/mut-mut4/mutants}" "${3:-/tmp/judge-s8}"
