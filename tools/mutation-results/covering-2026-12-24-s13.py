"""Session 13 (meas10): covering-2026-12-24-s8.py plus ``--split``: for a mutant whose function also ran outside
any test (context ``""``) print ``WHOLE:`` followed by the covering files of the tests that did execute it (session
13 judged such a mutant on those files: a kill there is a kill, a survivor is counted as survived, the conservative
side, since a reduced run can only miss kills).

The selected tests that execute a mutant's function (session 8): what mutmut itself runs per mutant.

usage: covering-2026-12-24-s8.py [--files] COVERAGE_DB SRC_ROOT NODEIDS NAME...   (prints ``NAME<TAB>ids`` a line)

COVERAGE_DB: a combined coverage data file of the clean (unmutated) selection run with per-test contexts: either
coverage's ``dynamic_context = test_function`` (contexts ``tests.verify.test_x.test_f``: a test's own frames
only, its fixtures run under ``""``) or the node id of each test for its setup, call and teardown (the pytest
plugin judge_ctx.py of this folder, as pytest-cov's ``--cov-context=test``: a module fixture counts for the test
that built it); SRC_ROOT: the clean copy holding ``wheelbot_cas/``; NODEIDS: the
selection's ``pytest --collect-only -q`` output (node ids, one a line). NAME: a mutmut mutant name,
``wheelbot_cas.<module>.x_<func>__mutmut_<N>`` or, for a method, ``…xǁ<Class>ǁ<method>__mutmut_<N>``.

The function's lines are found with ast in the clean source (the body without its docstring); a test is
selected when its context executed one of them, as ``file::function`` (every parametrisation). Prints
``WHOLE`` instead of ids when a body line was executed outside any test (context ``""``: at import or
collection, or in a worker process that is not a fork of the test) — the reduced selection could then miss
the kill — and ``NONE`` when no test executes the function (no covering test). ``--files``: the whole test files
holding a covering test instead of the tests (a module fixture built by one test and used by the next ones keeps
its users in the run).
"""

import ast
import re
import sys
from pathlib import Path

from coverage import CoverageData


def locate(name: str, root: Path):
    """(source file, first body line, last line) of the mutant's function in the clean source."""
    m = re.match(r"(wheelbot_cas(?:\.\w+)*)\.(x_|xǁ)(.+)__mutmut_\d+$", name)
    module, kind, rest = m.groups()
    path = root / Path(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    tree = ast.parse(path.read_text())
    if kind == "x_":
        cls, func = None, rest
        scope = tree.body
    else:
        cls, func = rest.split("ǁ")
        scope = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == cls).body
    node = next(n for n in scope if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.name == func)
    body = node.body
    if (
        len(body) > 1
        and isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
        and isinstance(body[0].value.value, str)
    ):
        body = body[1:]
    return path, body[0].lineno, node.end_lineno


def main(db, root, nodeids_path, *names, files=False, split=False):
    root = Path(root)
    data = CoverageData(basename=db)
    data.read()
    measured = {Path(f).resolve(): f for f in data.measured_files()}
    # a context "tests.verify.test_x.test_f" (or with a class: "...test_x.TestC.test_f") -> node ids "file::test_f"
    ids = [ln.strip() for ln in open(nodeids_path) if "::" in ln]
    by_context = {}
    for i in ids:
        file, _, rest = i.partition("::")
        func = re.sub(r"\[.*$", "", rest).replace("::", ".")
        key = file[: -len(".py")].replace("/", ".") + "." + func
        by_context.setdefault(key, set()).add(f"{file}::{rest.split('[')[0]}")
    for name in names:
        path, lo, hi = locate(name, root)
        f = measured.get(path.resolve())
        ctx = set()
        if f is not None:
            for line, cs in data.contexts_by_lineno(f).items():
                if lo <= line <= hi:
                    ctx.update(cs)
        if not ctx:
            print(f"{name}\tNONE")
            continue
        outside = "" in ctx
        ctx.discard("")
        if outside and not (split and ctx):
            print(f"{name}\tWHOLE")
            continue
        sel = set()
        for c in ctx:
            if "::" in c:  # a node id context
                sel.add(c.split("[")[0])
                continue
            hit = [v for k, v in by_context.items() if k == c or k.endswith("." + c) or c.endswith("." + k)]
            if not hit:
                sys.exit(f"context {c!r} of {name} matches no collected test")
            for v in hit:
                sel |= v
        if files:
            sel = {i.split("::")[0] for i in sel}
        print(f"{name}\t{'WHOLE:' if outside else ''}{' '.join(sorted(sel))}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(*[a for a in args if a not in ("--files", "--split")], files="--files" in args, split="--split" in args)
