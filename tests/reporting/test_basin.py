"""basin / sweep files and commands: JSON + NPZ + PNG, plot functions take ax=, bad input exits 2 writing nothing."""

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from wheelbot_cas import cli  # noqa: E402
from wheelbot_cas.config.scenario import load_scenario  # noqa: E402
from wheelbot_cas.reporting import basin as rbasin  # noqa: E402
from wheelbot_cas.reporting import sweep as rsweep  # noqa: E402
from wheelbot_cas.sim.ensembles.basin import BasinSettings  # noqa: E402

FIG12 = "fig12-two-obstacles"


def test_basin_command_writes_json_npz_png(tmp_path, capsys):
    rc = cli.main(["basin", FIG12, "--grid", "5", "4", "--headings", "2", "--dt", "0.25", "--chunk", "8",
                   "--no-progress", "--out", str(tmp_path)])  # fmt: skip
    assert rc == 0
    doc = json.loads((tmp_path / f"{FIG12}-basin.json").read_text())
    assert doc["grid"]["nx"] == 5 and doc["grid"]["ny"] == 4 and len(doc["grid"]["headings"]) == 2
    assert doc["runs"] == 40 and sum(doc["fractions"].values()) == pytest.approx(1.0)
    assert {p["kind"] for p in doc["critical_points"]} == {"minimum", "saddle", "maximum"}
    z = np.load(tmp_path / f"{FIG12}-basin.npz")
    assert z["status"].shape == (2, 4, 5) and z["worst"].shape == (4, 5)
    assert (tmp_path / f"{FIG12}-basin.png").stat().st_size > 1000
    # a rerun reuses every stored chunk and writes the same arrays
    assert cli.main(["basin", FIG12, "--grid", "5", "4", "--headings", "2", "--dt", "0.25", "--chunk", "8",
                     "--no-progress", "--out", str(tmp_path)]) == 0  # fmt: skip
    again = json.loads((tmp_path / f"{FIG12}-basin.json").read_text())
    assert again["timings"]["chunks_reused"] == again["timings"]["chunks"] == 5
    np.testing.assert_array_equal(np.load(tmp_path / f"{FIG12}-basin.npz")["t_reach"], z["t_reach"])


def test_sweep_command_writes_json_npz_png(tmp_path):
    rc = cli.main(["sweep", FIG12, "--param", "K1=1:7:2", "--param", "Ks=0.5:1:2", "--starts", "2", "2", "1",
                   "--dt", "0.25", "--no-progress", "--out", str(tmp_path)])  # fmt: skip
    assert rc == 0
    doc = json.loads((tmp_path / f"{FIG12}-sweep.json").read_text())
    assert [p["name"] for p in doc["params"]] == ["K1", "Ks"] and len(doc["points"]) == 4
    assert [p["constraint_ok"] for p in doc["points"]] == [True, True, False, False]  # (25): K1 <= 5
    assert set(doc["pareto"]) <= set(range(4)) and doc["pareto"]
    assert "time above a limit" in doc["saturation_note"]
    z = np.load(tmp_path / f"{FIG12}-sweep.npz")
    assert z["success_rate"].shape == (2, 2) and z["run_status"].shape[0] == 4
    assert (tmp_path / f"{FIG12}-sweep.png").exists()


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["basin", FIG12, "--grid", "0", "4"], "--grid"),
        (["basin", FIG12, "--grid", "-1", "4"], "--grid"),
        (["basin", FIG12, "--grid", "100000", "100000", "--headings", "64"], "--grid"),
        (["basin", FIG12, "--headings", "0"], "--headings"),
        (["basin", FIG12, "--extent", "3", "1", "0", "1"], "--extent"),
        (["basin", FIG12, "--dt", "-1"], "--dt"),
        (["basin", FIG12, "--dask", "127.0.0.1:9"], "--dask"),  # refused at once (runner.check_dask)
        (["basin", FIG12, "--dask", "local:0"], "--dask"),
        (["sweep", FIG12, "--param", "foo=1:2:2"], "--param"),
        (["sweep", FIG12, "--param", "Kp=1:2:2"], "--param"),
        (["sweep", FIG12, "--param", "K1=2:1:2"], "--param"),
        (["sweep", FIG12, "--param", "K1=1:2:0"], "--param"),
        (["sweep", FIG12, "--param", "K1=1:2:2", "--starts", "0", "2", "1"], "--starts"),
        (["sweep", FIG12, "--param", "K1=1:2:2", "--dask", "127.0.0.1:9"], "--dask"),
    ],
)
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, option):
    out = tmp_path / "out"
    assert cli.main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"[{option}]" in err
    assert not out.exists()


def test_plot_functions_take_ax_and_return_artists(tmp_path):
    s = load_scenario(FIG12)
    _, r = rbasin.write_basin(s, BasinSettings(nx=4, ny=4, headings=1, dt=0.25), tmp_path, progress=False,
                              figure=False)  # fmt: skip
    fig, ax = plt.subplots()
    try:
        assert rbasin.plot_outcome_map(r, 0, ax=ax)
        assert rbasin.plot_t_reach_map(r, ax=ax)
        assert rbasin.plot_level_sets(s, r.settings.extent, ax=ax)
        assert len(rbasin.draw_critical_points(r.critical, ax=ax)) == len(r.critical)
    finally:
        plt.close(fig)
    assert not (tmp_path / f"{FIG12}-basin.png").exists()
    assert callable(rsweep.plot_pareto) and callable(rsweep.draw_gain_constraint)
