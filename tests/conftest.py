import pytest

from wheelbot_cas.reporting.report import run_scenarios


@pytest.fixture(scope="session")
def bundled_results():
    """Every bundled scenario simulated once per test session (vm backend)."""
    return run_scenarios()


@pytest.fixture(autouse=True)
def _builders_uncached_for_mutmut_statistics():
    """During mutmut's statistics run only: every ``functools.cache`` of the package cleared before each test.

    mutmut records which tests reach each function and later runs a mutant with only those tests. The graph
    builders are ``@cache``'d, so only the first test that needs a Function calls them; the others would not be
    recorded and would never judge a mutant of that builder (seen: the (18) cut-off boundary test did not run
    against ``_gaussian``'s ``delta0**2`` → ``delta0**3``, which it kills). Inert outside that run.
    """
    import os
    import sys

    if os.environ.get("MUTANT_UNDER_TEST") == "stats":
        for name, mod in list(sys.modules.items()):
            if name.startswith("wheelbot_cas") and mod is not None:
                for obj in list(vars(mod).values()):
                    if callable(getattr(obj, "cache_clear", None)):
                        obj.cache_clear()
    yield


@pytest.fixture
def without_dask(monkeypatch):
    """``import dask`` / ``import distributed`` (and submodules) raise ImportError: a machine without the extra."""
    import builtins

    real = builtins.__import__

    def no_distributed(name, *a, **k):
        if name.split(".")[0] in ("distributed", "dask"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_distributed)
