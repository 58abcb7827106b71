"""Edges of the ensemble commands the sim tests did not reach (issue 17 item 5, session-8 mutation survivors).

Survivors of the session-8 mutation sample: ``run_sweep`` returning ``outcome_fractions = None`` (no sim test
read them; reporting/sweep.py writes them to the CSV and JSON), ``check_simd``'s message for a machine
without AVX2 (this machine has it, so no test reached the refusal), ``parse_param``'s refusal of non-finite
bounds naming no option (tests/sim/test_ensembles.py's bad ranges have no non-finite one), and ``--dask local``'s
worker count where ``os.cpu_count()`` is None.
"""

import numpy as np
import pytest

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.ensembles import runner
from wheelbot_cas.sim.ensembles.basin import OUTCOMES
from wheelbot_cas.sim.ensembles.runner import EnsembleError, check_simd
from wheelbot_cas.sim.ensembles.sweep import SweepSettings, parse_param, run_sweep


@pytest.fixture(scope="module")
def fig12():
    return load_scenario("fig12-two-obstacles")


def test_sweep_outcome_fractions_count_each_points_runs(fig12):
    """Per outcome, per point: the fraction of that point's starts that ended with the outcome's status code."""
    st = SweepSettings(params=(parse_param("K1=1:7:3", "avoidance"), parse_param("Ks=0.5:2:2")), starts=(2, 2, 1),
                       dt=0.25)  # fmt: skip
    r = run_sweep(fig12, st)
    fr = r.outcome_fractions
    assert set(fr) == set(OUTCOMES.values())
    status = r.runs["status"]  # (points, starts), points in the order of the grid
    n_starts = status.shape[1]
    total = np.zeros(r.shape)
    for code, name in OUTCOMES.items():
        assert fr[name].shape == r.shape
        want = (status == code).sum(axis=1).reshape(r.shape) / n_starts
        np.testing.assert_array_equal(fr[name], want)
        total += fr[name]
    np.testing.assert_allclose(total, 1.0, rtol=0, atol=1e-15)  # every run has exactly one outcome


def test_simd_is_refused_naming_the_missing_instruction_sets(monkeypatch, fig12):
    """No SIMD lanes (``simd_isa()`` is None): ``--simd`` is refused, naming AVX2 / AVX-512 and the way out."""
    monkeypatch.setattr(batch, "simd_isa", lambda: None)
    with pytest.raises(EnsembleError) as err:
        check_simd([fig12], True)
    text = str(err.value)
    assert "--simd" in text and "AVX2" in text and "AVX-512" in text and "run without it" in text
    check_simd([fig12], False)  # without --simd nothing is checked


@pytest.mark.parametrize("text", ["K1=inf:2:3", "K1=1:nan:3", "K1=-inf:inf:2"])
def test_non_finite_sweep_bounds_are_refused_naming_the_option(text):
    """``float()`` parses inf / nan, so the finiteness check must refuse them, as ``--param`` like every bad range."""
    with pytest.raises(EnsembleError, match="finite") as err:
        parse_param(text, "avoidance")
    assert err.value.key == "--param"


def test_dask_local_without_a_known_core_count_starts_one_worker(monkeypatch):
    """``--dask local`` starts one worker per core; where the core count is unknown (``os.cpu_count()`` is None),
    one worker — never more workers than known cores."""
    pytest.importorskip("distributed")
    monkeypatch.setattr(runner.os, "cpu_count", lambda: None)
    assert runner._dask_spec("local") == ("local", 1)
    monkeypatch.setattr(runner.os, "cpu_count", lambda: 3)
    assert runner._dask_spec("local") == ("local", 3)
    assert runner._dask_spec("local:2") == ("local", 2)  # an explicit N is not the core count
