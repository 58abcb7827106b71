"""pytest plugin for coverage_contexts.py (session 17): lines run while a test module is collected get the coverage
context ``collect:<module path>``; with pytest-cov's ``--cov-context=test`` alone they get the empty context, the
same as the package's import, and a mutant of them could only be judged on the whole selection."""

import coverage
import pytest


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
            return load()
        finally:
            if cov is not None:
                cov.switch_context("")

    module._getobj = _getobj
