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

# test modules that import each other share module state (session 18: the imports read with ast, not a regex)
links = collections.defaultdict(set)
for f in glob.glob(ROOT + "tests/**/test_*.py", recursive=True):
    rel = f[len(ROOT) :]
    for node in ast.walk(ast.parse(open(f).read())):
        if not isinstance(node, ast.ImportFrom | ast.Import):
            continue
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif node.level:  # from .test_x import y / from . import test_x
            base = os.path.dirname(rel)
            for _ in range(node.level - 1):
                base = os.path.dirname(base)
            pre = (base + "/" + node.module.replace(".", "/")) if node.module else base
            mods = [pre.replace("/", ".")] + [pre.replace("/", ".") + "." + a.name for a in node.names]
        else:
            mods = [node.module] + [node.module + "." + a.name for a in node.names]
        for m in mods:
            c = m.replace(".", "/") + ".py"
            if c.startswith("tests/") and os.path.exists(ROOT + c) and os.path.basename(c).startswith("test_"):
                links[rel].add(c)
                links[c].add(rel)


def component(f: str) -> set:
    seen, todo = {f}, [f]
    while todo:
        for g in links[todo.pop()] - seen:
            seen.add(g)
            todo.append(g)
    return seen


# the selection's collection order (coverage_contexts.py writes it beside the data): the argument files list their
# tests in it, so a test judged alone runs after the same tests as in the layer's run (session 18)
order = json.load(open(ctx_file + ".order.json"))
position = {nid: i for i, nid in enumerate(order)}


def spans(tree) -> dict:
    """First line -> the lines of that statement (a compound statement: its header, up to its first body line)."""
    out = {}
    for x in ast.walk(tree):
        if isinstance(x, ast.stmt):
            end = x.end_lineno
            for field in ("body", "orelse", "finalbody", "handlers", "cases"):
                sub = getattr(x, field, None)
                first = getattr(sub[0], "lineno", None) if sub else None  # a match_case has no lineno
                if first is None and sub and field == "cases":
                    first = sub[0].pattern.lineno
                if first is not None:
                    end = min(end, first - 1)
            if isinstance(x, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef) and x.decorator_list:
                out.setdefault(x.decorator_list[0].lineno, set()).update(range(x.decorator_list[0].lineno, x.lineno))
            out.setdefault(x.lineno, set()).update(range(x.lineno, max(end, x.lineno) + 1))
    return out


stmts, funcs, contexts, stmt_lines, excluded = {}, {}, {}, {}, {}
os.makedirs(args_dir, exist_ok=True)
stats = collections.Counter()
with open(out_f, "w") as out:
    for n in names:
        rel, lines = ml[n]
        path = ROOT + rel
        if path not in stmts:
            analysis = cov.analysis2(path)
            stmts[path] = sorted(analysis[1])
            excluded[path] = set(analysis[2])  # "pragma: no cover" statements: not in the statement list
            contexts[path] = data.contexts_by_lineno(path)
            t = ast.parse(open(path).read())
            stmt_lines[path] = spans(t)
            funcs[path] = [
                (x.lineno, x.end_lineno, x.body[0].lineno)
                for x in ast.walk(t)
                if isinstance(x, ast.FunctionDef | ast.AsyncFunctionDef)
            ]
        st = stmts[path]
        lo, hi, body0 = max((r for r in funcs[path] if r[0] <= lines[0] <= r[1]), key=lambda r: r[0])
        targets = set()
        if any(ln in excluded[path] for ln in lines):
            # a line coverage leaves out of its statements would map onto a neighbouring statement's tests
            # (helper-88's review): judged on the whole selection
            out.write(f"{n}\tWHOLE\n")
            stats["WHOLE (an excluded line)"] += 1
            continue
        for ln in lines:
            if ln < body0:
                targets |= {s for s in st if body0 <= s <= hi}
            else:
                targets.add(max(s for s in st if s <= ln))
        ids, files, whole, in_child = set(), set(), False, set()
        for s in targets:
            # a statement's contexts and child lines: those of every line it spans (a continuation line may carry
            # other contexts, and a child's data may record the statement on a later line)
            span = stmt_lines[path].get(s, {s})
            ctxs = set()
            for ln in span:
                ctxs |= set(contexts[path].get(ln, []))
            for x in ctxs:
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
            in_child |= {tf for tf, lines_of in child.items() if span & lines_of.get(path, set())}
        if whole:
            out.write(f"{n}\tWHOLE\n")
            stats["WHOLE"] += 1
            continue
        files |= {tf for tf in in_child if "::" not in tf}
        ids |= {tf for tf in in_child if "::" in tf}  # a process-starting test's id: placed in the order as an id
        files = {f for f in files if f.split("::")[0] in SELECTED}
        # in the collection order: a whole file where its first test runs, an id at its place; files with no
        # collected test (every test deselected) at the end
        chosen, placed = [], set()
        for nid in order:
            f = nid.split("::")[0]
            if f in files:
                if f not in placed:
                    chosen.append(f)
                    placed.add(f)
            elif nid in ids:
                chosen.append(nid)
        unknown = sorted(i for i in ids if i not in position and i.split("::")[0] not in files)
        if unknown:
            sys.exit(f"cover_contexts.py: {n}: ids not in the collection order {ctx_file}.order.json: {unknown[:3]}")
        chosen += sorted(files - placed)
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
