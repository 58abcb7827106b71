"""``basin --simd`` / ``sweep --simd``: the scalar outcomes on a small grid, the driver recorded, a plant refused."""

import json

import numpy as np
import pytest

from wheelbot_cas import cli
from wheelbot_cas.sim import batch

FIG12 = "fig12-two-obstacles"
BASIN = ["basin", FIG12, "--grid", "7", "6", "--headings", "2", "--dt", "0.25", "--chunk", "16", "--no-progress"]
SWEEP = ["sweep", FIG12, "--param", "beta=0.1:20:3", "--starts", "3", "3", "2", "--dt", "0.25", "--no-progress"]

needs_simd = pytest.mark.skipif(not batch.simd_available(), reason="no AVX2/AVX-512 with libmvec on this machine")


def _run(argv, out):
    assert cli.main([*argv, "--out", str(out)]) == 0
    stem = f"{FIG12}-{argv[0]}"
    return json.loads((out / f"{stem}.json").read_text()), np.load(out / f"{stem}.npz")


@needs_simd
def test_basin_simd_has_the_scalar_outcomes_and_records_its_width(tmp_path):
    doc0, z0 = _run(BASIN, tmp_path / "scalar")
    doc1, z1 = _run([*BASIN, "--simd"], tmp_path / "simd")
    assert doc0["timings"]["driver"] == "scalar" and "simd_isa" not in doc0["timings"]
    t = doc1["timings"]
    assert t["driver"] == "simd" and t["simd_isa"] == batch.simd_isa()
    assert t["simd_lanes"] == batch.simd_target(t["simd_isa"]).lanes in (4, 8)
    assert "not byte-reproducible" in t["simd_note"]
    assert len(set(z0["status"].ravel())) >= 2  # reached and collision at least
    np.testing.assert_array_equal(z1["status"], z0["status"])
    np.testing.assert_array_equal(z1["steps"], z0["steps"])
    np.testing.assert_allclose(z1["t_reach"], z0["t_reach"], rtol=1e-9, atol=1e-9)  # the documented round-off
    assert doc1["fractions"] == doc0["fractions"]


@needs_simd
def test_basin_single_has_the_double_outcomes_within_the_documented_share(tmp_path):
    """--single (float lanes): the status of >= 99.9 % of the starts equals the scalar double run's (the
    tolerance of simulate_batch(precision="single")); the JSON records single precision, twice the lanes."""
    doc0, z0 = _run(BASIN, tmp_path / "scalar")
    doc1, z1 = _run([*BASIN, "--single"], tmp_path / "single")
    t = doc1["timings"]
    assert t["driver"] == "simd" and t["simd_precision"] == "single"
    assert t["simd_lanes"] == 2 * batch.simd_target(t["simd_isa"]).lanes
    differ = np.count_nonzero(z1["status"] != z0["status"])
    assert differ <= 0.001 * z0["status"].size
    ok = (z0["status"] == 1) & (z1["status"] == 1)
    np.testing.assert_allclose(z1["t_reach"][ok], z0["t_reach"][ok], rtol=1e-3)


def test_single_needs_the_simd_lanes():
    from wheelbot_cas.sim.ensembles.runner import EnsembleError, run_ensemble

    with pytest.raises(EnsembleError, match="SIMD lanes only"):
        run_ensemble([], stall=None, progress=False, precision="single")


@needs_simd
def test_sweep_simd_has_the_scalar_outcomes(tmp_path):
    doc0, z0 = _run(SWEEP, tmp_path / "scalar")
    doc1, z1 = _run([*SWEEP, "--simd"], tmp_path / "simd")
    assert doc1["timings"]["driver"] == "simd" and doc0["timings"]["driver"] == "scalar"
    keys = [k for k in z0.files if k.startswith("outcome_")] + ["success_rate", "run_status", "run_steps"]
    assert len(keys) == 8 and len(set(z0["run_status"].ravel())) >= 2
    for k in keys:
        np.testing.assert_array_equal(z1[k], z0[k], err_msg=k)
    np.testing.assert_allclose(z1["run_t_reach"], z0["run_t_reach"], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("command", [BASIN[:1], SWEEP[:1] + ["--param", "beta=0.1:20:2"]], ids=["basin", "sweep"])
def test_simd_refuses_a_plant_and_a_machine_without_lanes(command, tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    argv = [command[0], "plant-fig12-saturating", *command[1:], "--simd", "--no-progress", "--out", str(out)]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "[--simd]" in err and "[plant]" in err and "plant-fig12-saturating" in err
    monkeypatch.setattr(batch, "simd_isa", lambda: None)
    assert cli.main([command[0], FIG12, *command[1:], "--simd", "--out", str(out)]) == 2
    assert "no AVX2" in capsys.readouterr().err
    assert not out.exists()


def test_help_says_simd_is_not_byte_reproducible(capsys):
    for name in ("basin", "sweep"):
        with pytest.raises(SystemExit):
            cli.main([name, "--help"])
        assert "not byte-reproducible" in " ".join(capsys.readouterr().out.split()).replace("NOT", "not")
