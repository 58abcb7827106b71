"""pytest plugin for coverage_contexts.py (session 17): lines run while a test module is collected get the coverage
context ``collect:<module path>``; with pytest-cov's ``--cov-context=test`` alone they get the empty context, the
same as the package's import, and a mutant of them could only be judged on the whole selection.

Session 18 (the gaps of helper-87's review of session 17):

* every module of the measured layer (``MEASURED``) is imported before collection starts, so its import-time lines
  carry the empty context (→ WHOLE: module state every test may read) and not the ``collect:`` context of whichever test
  file happened to import it first;
* the package's ``functools`` caches are cleared in a ``pytest_runtest_setup`` hook that runs first, before any
  fixture of the test is set up: a module- or class-scoped fixture set up for this test then computes what it
  reads itself (recorded in this test's setup phase, which cover_contexts.py widens to the whole file) instead of
  reading a cache an earlier test filled (tests/conftest.py's autouse fixture clears them again, harmlessly);
* memos of the test modules themselves — an empty dict, list or set assigned at a test module's top level, filled
  by the tests (tests/verify/test_soundness.py's ``_RESULTS``) — are reset before each test to what they held when
  the module was imported (a registry filled at import keeps its entries), and the test modules' own ``functools``
  caches are cleared, so every test that reads a memoised result runs the statements that make it;
* with ``CONTEXTS_ORDER`` set, each process that collects writes the collected node ids, in collection order, to
  ``$CONTEXTS_ORDER.<xdist worker>.json`` (cover_contexts.py lists a mutant's tests in that order).
"""

import ast
import copy
import importlib
import json
import os
import pkgutil
import sys

import coverage
import pytest

PACKAGE = "wheelbot_cas"
MEASURED = "wheelbot_cas.verify"  # the measured layer (coverage_contexts.py's --cov)
_memos: dict = {}  # test module name -> {name of a top-level empty container: its contents after the import}


def _empty_container_names(path) -> list:
    """Top-level ``NAME = {}`` / ``NAME: dict = {}`` / ``[]`` / ``set()`` / ``dict()`` / ``list()`` of a test file."""
    out = []
    for node in ast.parse(open(path).read()).body:
        if isinstance(node, ast.Assign):
            targets, value = node.targets, node.value
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            targets, value = [node.target], node.value
        else:
            continue
        empty = (isinstance(value, ast.Dict) and not value.keys) or (
            isinstance(value, ast.List | ast.Set) and not value.elts
        )
        empty = empty or (
            isinstance(value, ast.Call)
            and isinstance(value.func, ast.Name)
            and value.func.id in ("dict", "list", "set")
            and not value.args
            and not value.keywords
        )
        if empty:
            out += [t.id for t in targets if isinstance(t, ast.Name)]
    return out


@pytest.hookimpl(tryfirst=True)
def pytest_collection(session):
    pkg = importlib.import_module(MEASURED)
    for m in pkgutil.walk_packages(pkg.__path__, MEASURED + "."):
        importlib.import_module(m.name)


@pytest.hookimpl(hookwrapper=True)
def pytest_pycollect_makemodule(module_path, parent):
    outcome = yield
    module = outcome.get_result()
    if module is None:
        return
    load = module._getobj
    rel = str(module_path.relative_to(parent.config.rootpath))

    def _getobj():
        cov = coverage.Coverage.current()
        if cov is not None:
            cov.switch_context("collect:" + rel)
        try:
            obj = load()
        finally:
            if cov is not None:
                cov.switch_context("")
        _memos[obj.__name__] = {
            m: copy.copy(getattr(obj, m))
            for m in _empty_container_names(module_path)
            if isinstance(getattr(obj, m, None), dict | list | set)
        }
        return obj

    module._getobj = _getobj


def _clear_caches(mod) -> None:
    """Every ``functools`` cache at the top level of module ``mod``."""
    for obj in list(vars(mod).values()):
        if callable(getattr(obj, "cache_clear", None)):
            obj.cache_clear()


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    for name, mod in list(sys.modules.items()):
        if name.startswith(PACKAGE) and mod is not None:
            _clear_caches(mod)
    for name, snapshots in _memos.items():
        mod = sys.modules.get(name)
        if mod is None:
            continue
        _clear_caches(mod)
        for m, snap in snapshots.items():
            c = getattr(mod, m, None)
            if isinstance(c, dict | list | set) and c != snap:
                c.clear()
                if isinstance(c, list):
                    c.extend(snap)
                else:
                    c.update(snap)


def pytest_collection_finish(session):
    path = os.environ.get("CONTEXTS_ORDER")
    if path and session.items:
        with open(f"{path}.{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.json", "w") as f:
            json.dump([i.nodeid for i in session.items], f)
