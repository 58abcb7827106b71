"""Coverage of the processes the process-starting test files start (session 17), one folder per test file.

Runs each FILE of the layer's selection with plain pytest (the [tool.mutmut] arguments, no pytest-cov) and
``COVERAGE_PROCESS_START`` set, so that every Python process it starts (a ``python -m wheelbot_cas`` subprocess,
a forked pool worker, a Dask worker) records its own data file (coverage's parallel mode; the venv needs
coverage's .pth hook, which coverage ≥ 7.10 installs). OUT/<file stem>/main.json names the pytest process, whose
own data file cover_contexts.py leaves aside (its lines are in the contexts data).

usage: cd SOURCE_ROOT && python tools/mutation-results/child_coverage.py OUT SOURCE_DIR FILE_OR_TEST_ID...
       e.g. /tmp/s17/child wheelbot_cas/verify tests/verify/test_parallel_audit.py \
            tests/test_certificates.py::test_verify_replay_accepts_the_committed_certificates
       (a test id instead of its file where only some of the file's tests start processes: a mutant whose
       statements only ran in those processes is then judged on those tests, not on the whole file)
"""

import json
import os
import re
import subprocess
import sys
import tomllib

if len(sys.argv) < 4:
    sys.exit(__doc__.split("usage: ")[1])
out, source, files = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), sys.argv[3:]
args = tomllib.load(open("pyproject.toml", "rb"))["tool"]["mutmut"]["pytest_add_cli_args"]
for f in files:
    d = os.path.join(out, re.sub(r"[^\w.-]+", "_", f.removeprefix("tests/")))
    os.makedirs(d, exist_ok=True)
    rc = os.path.join(d, "coveragerc")
    with open(rc, "w") as r:
        r.write(f"[run]\nsource = {source}\nparallel = true\nconcurrency = multiprocessing,thread\ndata_file = {d}/c\n")
    env = dict(os.environ, COVERAGE_PROCESS_START=rc)
    p = subprocess.Popen([sys.executable, "-m", "pytest", "-p", "no:cov", *args, f], env=env)
    code = p.wait()
    json.dump({"main_pid": p.pid, "files": [f], "rc": code}, open(os.path.join(d, "main.json"), "w"))
    print(f, "exit", code, flush=True)
    if code not in (0, 5):
        sys.exit(f"child_coverage: {f} failed on the clean code (exit {code})")
