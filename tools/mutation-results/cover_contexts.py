"""Per-mutant covering tests from coverage contexts (session 17): the tests a mutant can change, not whole files.

Inputs, made by ``coverage_contexts.py`` on the clean code (the same code the mutants were generated from):
the coverage data of the layer's selection run with test contexts (pytest-cov ``--cov-context=test``, every
``functools.cache`` of the package cleared before each test, lines run while a test module is collected under
the context ``collect:<file>``), and the data of the runs of the test files that start other processes
(subprocesses, forked pools, Dask workers), one data file per process.

A mutant's changed lines (``mutant_lines.py``) are mapped to their statements (a line inside a statement to the
statement that holds it; a change on the ``def`` lines — a default, the signature — to every statement of the
function). Its tests are:

* every test whose run phase executed one of those statements (with the caches cleared, a test that would have
  read a cached result executed the statements itself);
* the whole file (and every test file linked to it by imports) where a statement ran while collecting that file,
  or in a fixture's setup / teardown (a fixture's scope may be the module: the state reaches the other tests);
* each process-starting test file or test (child_coverage.py, one folder each) whose other processes ran one of
  the statements;
* ``WHOLE`` (the layer's whole selection) where a statement ran outside any test and any collection (at the
  package's import: module state every test may read);
* ``NONE`` where nothing ran them (no covering test).

A test that never runs a mutated statement, outside these cases, runs exactly as on the clean code, so the
mutant's verdict on its tests is its verdict on the whole selection (a kill found is a kill; a survivor survives
the whole selection too). The files linked and added are intersected with the selection, so no test outside it
judges a mutant.

usage: python tools/mutation-results/cover_contexts.py CONTEXTS_DATA CHILD_DIR MUTANT_LINES.json NAMES.txt \
           OUT.tsv ARGS_DIR [SOURCE_ROOT]
       OUT.tsv lines: NAME<TAB>@ARGS_DIR/NAME.txt | WHOLE | NONE (drive.sh's COVER; judge.sh: MODE contexts)
"""

import ast
import collections
import glob
import json
import os
import re
import sys
import tomllib

import coverage

if len(sys.argv) not in (7, 8):
    sys.exit(__doc__.split("usage: ")[1])
ctx_file, child_dir, mutlines, names_f, out_f, args_dir = sys.argv[1:7]
ROOT = os.path.abspath(sys.argv[7] if len(sys.argv) == 8 else ".") + "/"
ml = json.load(open(mutlines))
names = [n.strip() for n in open(names_f) if n.strip()]
cov = coverage.Coverage(data_file=ctx_file)
cov.load()
data = cov.get_data()

# CHILD_DIR/<stem>/: child_coverage.py's data of one process-starting test file
child = collections.defaultdict(lambda: collections.defaultdict(set))  # test file -> source -> lines
for main_f in glob.glob(os.path.join(child_dir, "*", "main.json")):
    main = json.load(open(main_f))
    (test_file,) = main["files"]  # a test file or one test's id
    for f in glob.glob(os.path.join(os.path.dirname(main_f), "c.*")):
        if f".pid{main['main_pid']}." in os.path.basename(f):
            continue  # the pytest process itself: its lines are in the contexts data
        d = coverage.CoverageData(basename=f)
        d.read()
        for src in d.measured_files():
            child[test_file][src] |= set(d.lines(src) or ())

sel = tomllib.load(open(ROOT + "pyproject.toml", "rb"))["tool"]["mutmut"]["pytest_add_cli_args_test_selection"]
SELECTED = {f for f in sel if f.startswith(("tests/verify/", "tests/test_certificates"))}

# test modules that import each other share module state
links = collections.defaultdict(set)
IMPORT = re.compile(r"^from (tests(?:\.\w+)*) import ([\w, ]+)$|^from \.(test_\w+) import", re.M)
for f in glob.glob(ROOT + "tests/**/test_*.py", recursive=True):
    rel = f[len(ROOT) :]
    for m in IMPORT.finditer(open(f).read()):
        if m.group(1):
            pkg = m.group(1).replace(".", "/")
            cands = [pkg + ".py"] + [pkg + "/" + x.strip().split(" as ")[0] + ".py" for x in m.group(2).split(",")]
        else:
            cands = [os.path.dirname(rel) + "/" + m.group(3) + ".py"]
        for c in cands:
            if os.path.exists(ROOT + c) and os.path.basename(c).startswith("test_"):
                links[rel].add(c)
                links[c].add(rel)


def component(f: str) -> set:
    seen, todo = {f}, [f]
    while todo:
        for g in links[todo.pop()] - seen:
            seen.add(g)
            todo.append(g)
    return seen


stmts, funcs, contexts = {}, {}, {}
os.makedirs(args_dir, exist_ok=True)
stats = collections.Counter()
with open(out_f, "w") as out:
    for n in names:
        rel, lines = ml[n]
        path = ROOT + rel
        if path not in stmts:
            stmts[path] = sorted(cov.analysis2(path)[1])
            contexts[path] = data.contexts_by_lineno(path)
            t = ast.parse(open(path).read())
            funcs[path] = [
                (x.lineno, x.end_lineno, x.body[0].lineno)
                for x in ast.walk(t)
                if isinstance(x, ast.FunctionDef | ast.AsyncFunctionDef)
            ]
        st = stmts[path]
        lo, hi, body0 = max((r for r in funcs[path] if r[0] <= lines[0] <= r[1]), key=lambda r: r[0])
        targets = set()
        for ln in lines:
            if ln < body0:
                targets |= {s for s in st if body0 <= s <= hi}
            else:
                targets.add(max(s for s in st if s <= ln))
        ids, files, whole, in_child = set(), set(), False, set()
        for s in targets:
            for x in contexts[path].get(s, []):
                if x == "":
                    whole = True
                elif x.startswith("collect:"):
                    files |= component(x[len("collect:") :])
                else:
                    nid, phase = x.rsplit("|", 1)
                    if phase == "run":
                        ids.add(nid)
                    else:
                        files |= component(nid.split("::")[0])
            in_child |= {tf for tf, lines_of in child.items() if s in lines_of.get(path, ())}
        if whole:
            out.write(f"{n}\tWHOLE\n")
            stats["WHOLE"] += 1
            continue
        files |= in_child
        files = {f for f in files if f.split("::")[0] in SELECTED}
        chosen = sorted(files) + sorted(i for i in ids if i.split("::")[0] not in files)
        if not chosen:
            out.write(f"{n}\tNONE\n")
            stats["NONE"] += 1
            continue
        af = os.path.join(os.path.abspath(args_dir), n + ".txt")
        with open(af, "w") as a:
            a.write("\n".join(chosen) + "\n")
        out.write(f"{n}\t@{af}\n")
        stats["contexts, another process too" if in_child else "contexts"] += 1
print(dict(stats))
