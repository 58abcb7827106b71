"""pytest plugin for covering-2026-12-24-s8.py: the coverage context of each test is its node id, over its setup,
call and teardown (as pytest-cov's ``--cov-context=test``), so a module fixture counts for the test whose setup
built it. Session 8: ``PYTHONPATH=<this folder> coverage run --rcfile=RC -m pytest -p judge_ctx …`` with RC a
``[run]`` of ``source = wheelbot_cas``, ``parallel = true``, ``concurrency = thread, multiprocessing``,
``patch = subprocess`` and no ``dynamic_context``; then ``coverage combine``.
"""

import coverage
import pytest


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    cov = coverage.Coverage.current()
    if cov is not None:
        cov.switch_context(item.nodeid)
    yield
    if cov is not None:
        cov.switch_context("")
