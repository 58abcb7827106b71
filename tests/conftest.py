import pytest

from wheelbot_cas.reporting.report import run_scenarios


@pytest.fixture(scope="session")
def bundled_results():
    """Every bundled scenario simulated once per test session (vm backend)."""
    return run_scenarios()
