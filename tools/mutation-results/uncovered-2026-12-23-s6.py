"""Mutants whose function no selected test executes ("no covering test"), from coverage of the clean selection.

usage: uncovered-2026-12-23-s6.py COVERAGE_DB TREE ORDER OUT_SAMPLE.json [OUT_POPULATION.json]

COVERAGE_DB: ``coverage run`` (parallel, subprocesses patched, combined) of the [tool.mutmut] selection on the
unmutated copy TREE (``-m "not slow"``, the two --deselects); ORDER: the sampled mutants, one a line. A mutant
lives in one function (mutmut mutates top-level functions and methods); if no line of that function's body ran
in the clean selection, no selected test can reach the mutant, so it survives without a run. With
OUT_POPULATION, the same count over every generated mutant (mutants/**/*.meta in TREE), per layer and file.
"""

import ast
import json
import re
import sys
from collections import Counter, defaultdict
from functools import cache
from pathlib import Path

import coverage


def main(db, tree, order_path, out_sample, out_population=None):
    # several runs (e.g. the selection, then only the new tests in another copy): "db1,db2" and "tree1,tree2";
    # a line counts as run if any run ran it; the sources (and mutants/) are read from the first tree
    runs = []
    for d, t in zip(db.split(","), tree.split(","), strict=True):
        cov = coverage.Coverage(data_file=d)
        cov.load()
        runs.append((cov.get_data(), Path(t)))
    root = runs[0][1]

    def ran(path):
        return set().union(*[set(data.lines(str((t / path).resolve())) or []) for data, t in runs])

    def split(name):
        parts = name.split(".")
        i = next(k for k, p in enumerate(parts) if p.startswith(("x_", "xǁ")))
        f = "/".join(parts[:i]) + ".py"
        f = f if (root / f).exists() else "/".join(parts[:i]) + "/__init__.py"
        fn = re.sub(r"__mutmut_\d+$", "", parts[i])
        if fn.startswith("xǁ"):
            _, cls, meth = fn.split("ǁ")
            return f, cls, meth
        return f, None, fn[2:]

    @cache
    def covered(path, cls, fn):
        tree_ = ast.parse((root / path).read_text())
        scope = tree_.body
        if cls:
            scope = next(n for n in tree_.body if isinstance(n, ast.ClassDef) and n.name == cls).body
        f = next(n for n in scope if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and n.name == fn)
        body = set(range(f.body[0].lineno, f.end_lineno + 1))
        return bool(body & ran(path))

    order = [ln.strip() for ln in open(order_path) if ln.strip()]
    unc = [n for n in order if not covered(*split(n))]
    Path(out_sample).write_text(json.dumps(unc, indent=1, ensure_ascii=False))
    print(len(unc), "of", len(order), "sampled mutants have no covering test")
    if out_population:
        names = []
        for meta in sorted((root / "mutants" / "wheelbot_cas").rglob("*.meta")):
            names += json.loads(meta.read_text())["exit_code_by_key"]
        tot, no = Counter(), Counter()
        by_file = defaultdict(Counter)
        for n in names:
            layer, (path, cls, fn) = n.split(".")[1], split(n)
            tot[layer] += 1
            by_file[layer][path, "all"] += 1
            if not covered(path, cls, fn):
                no[layer] += 1
                by_file[layer][path, "no"] += 1
        out = {
            layer: {
                "mutants": tot[layer],
                "no_covering_test": no[layer],
                "by_file": {
                    f: [by_file[layer][f, "no"], by_file[layer][f, "all"]]
                    for f in sorted({f for f, _ in by_file[layer]})
                    if by_file[layer][f, "no"]
                },
            }
            for layer in sorted(tot)
        }
        Path(out_population).write_text(json.dumps(out, indent=1))
        for layer, v in out.items():
            print(layer, v["no_covering_test"], "of", v["mutants"], "mutants have no covering test")


if __name__ == "__main__":
    main(*sys.argv[1:])
