"""The contexts coverage run of cover_contexts.py (session 17): the layer's selection on the clean code, pytest-xdist
over the cores, pytest-cov with test contexts and branches, every ``functools.cache`` of the package cleared before
each test (tests/conftest.py does it when MUTANT_UNDER_TEST is "stats", as in mutmut's statistics run) and the
collection contexts of collect_contexts.py. About 5 min on 2 cores for verify (1 679 tests).

Session 18: the collection order is written to OUT_DATA.order.json (every worker's order must agree).

usage: cd SOURCE_ROOT && python tools/mutation-results/coverage_contexts.py OUT_DATA [WORKERS]
       e.g. /tmp/s17/contexts.coverage 2   (needs pytest-cov and pytest-xdist in the venv)
"""

import glob
import json
import os
import subprocess
import sys
import tomllib

if len(sys.argv) not in (2, 3):
    sys.exit(__doc__.split("usage: ")[1])
data, workers = os.path.abspath(sys.argv[1]), sys.argv[2] if len(sys.argv) == 3 else "2"
sel = tomllib.load(open("pyproject.toml", "rb"))["tool"]["mutmut"]
layer = ("tests/verify/", "tests/test_certificates")
files = [f for f in sel["pytest_add_cli_args_test_selection"] if f.startswith(layer)]
here = os.path.dirname(os.path.abspath(__file__))
env = dict(
    os.environ,
    MUTANT_UNDER_TEST="stats",
    COVERAGE_FILE=data,
    # not "<data>.*": coverage's combine step reads and removes the files of that pattern (a worker's order was lost)
    CONTEXTS_ORDER=data + "-order",
    PYTHONPATH=os.pathsep.join(p for p in (here, os.environ.get("PYTHONPATH")) if p),
)
cmd = [
    sys.executable,
    "-m",
    "pytest",
    "-n",
    workers,
    "-p",
    "collect_contexts",
    "--cov=wheelbot_cas/verify",
    "--cov-branch",
    "--cov-context=test",
    "--cov-report=",
    *sel["pytest_add_cli_args"],
    *files,
]
for f in glob.glob(data + "-order.*.json"):
    os.remove(f)
rc = subprocess.call(cmd, env=env)
orders = {f: json.load(open(f)) for f in sorted(glob.glob(data + "-order.*.json"))}
if len(orders) != int(workers) or any(o != next(iter(orders.values())) for o in orders.values()):
    sys.exit(f"coverage_contexts.py: not one collection order per worker, or they differ: {sorted(orders)}")
with open(data + ".order.json", "w") as f:
    json.dump(next(iter(orders.values())), f)
sys.exit(rc)
