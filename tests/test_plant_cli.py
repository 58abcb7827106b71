"""The [plant] table through the CLI: bad input exits 2 naming file, key and condition, nothing written."""

from __future__ import annotations

import json

import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.config.scenario import load_scenario, resolve_scenario

FIG12 = resolve_scenario("fig12-two-obstacles").read_text()


@pytest.mark.parametrize(
    "plant, errors",
    [
        ("tau = -0.1", [("plant.tau", "must be >= 0, got -0.1")]),
        ("sigma_y = -1.0", [("plant.sigma_y", "must be >= 0, got -1.0")]),
        ("delay_steps = 40000", [("plant.delay_steps", "must be < the run's 40000 steps")]),
        ("delay_steps = 2.5", [("plant.delay_steps", "must be an integer, got 2.5")]),
        ("control_period = 0.025", [("plant.control_period", "must be a positive multiple of sim.dt = 0.01")]),
        ("lag = 1.0", [("plant.lag", "unknown key; allowed: control_period, delay_steps, saturate, seed")]),
        ("tau = 0.004", [("plant.tau", "must be 0 (no lag) or >= sim.dt / 2 = 0.005")]),
        ("saturate = 1", [("plant.saturate", "must be true or false, got 1")]),
        (
            "tau = -1.0\nsigma_psi = -0.5\ncolour = 1",
            [("plant.colour", "unknown key"), ("plant.tau", "must be >= 0"), ("plant.sigma_psi", "must be >= 0")],
        ),
    ],
)
def test_bad_plant_exits_2_names_file_key_condition_and_writes_nothing(plant, errors, tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(FIG12 + "\n[plant]\n" + plant + "\n")
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    for key, condition in errors:  # every error of the table, at once
        assert f"{f}: [{key}] {condition}" in err
    assert not out.exists() or not any(out.iterdir())


def test_a_plant_next_to_another_bad_table_reports_both(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(FIG12.replace("u_max = 0.2", "u_max = -0.2") + "\n[plant]\ntau = -1.0\n")
    assert main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "[robot.u_max] must be > 0" in err and "[plant.tau] must be >= 0" in err


def test_the_bundled_saturating_example_writes_commanded_and_applied_inputs(tmp_path):
    s = load_scenario("plant-fig12-saturating")
    assert s.plant.saturate and s.gains["K1"] == 2.0
    assert main(["simulate", "plant-fig12-saturating", "--out", str(tmp_path)]) == 0
    m = json.loads((tmp_path / "plant-fig12-saturating.json").read_text())
    assert m["plant"] == "saturate"
    assert m["max_abs_omega"] > 1.0 == m["max_abs_omega_applied"]
    assert m["reached"] and m["min_clearance"] > 1.0
    header = (tmp_path / "plant-fig12-saturating.csv").read_text().splitlines()[0]
    assert header == "t,x,y,psi,u,omega,u_applied,omega_applied"


def test_an_empty_plant_table_is_the_ideal_plant(tmp_path):
    base = resolve_scenario("fig06-start1").read_text()
    f = tmp_path / "fig06-start1.toml"
    f.write_text(base + "\n[plant]\n")
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", str(f), "--out", str(a)]) == 0
    assert main(["simulate", "fig06-start1", "--out", str(b)]) == 0
    for ext in ("json", "csv"):
        assert (a / f"fig06-start1.{ext}").read_bytes() == (b / f"fig06-start1.{ext}").read_bytes()
