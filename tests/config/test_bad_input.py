"""Bad input: a clear message naming the file, the key and the condition, exit code 2, nothing written."""

import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.config.scenario import (
    ScenarioError,
    ScenarioWarning,
    bundled_scenarios,
    load_scenario,
    parse_scenario,
)

BUNDLED = {p.stem: p for p in bundled_scenarios()}
FIG12 = BUNDLED["fig12-two-obstacles"].read_text()
FIG06 = BUNDLED["fig06-start1"].read_text()

# (id, base text, old, new, key expected in the message)
CASES = [
    ("missing key", FIG12, "tol = 0.05\n", "", "sim.tol"),
    ("missing table", FIG12, "[start]\nx = 10.0\ny = 10.0\npsi = 0.0\n", "", "start"),
    ("unknown key", FIG12, "[gains]\n", "[gains]\nK9 = 1.0\n", "gains.K9"),
    ("unknown top-level key", FIG12, 'law = "avoidance"', 'law = "avoidance"\ncolour = "red"', "colour"),
    ("wrong type", FIG12, "u_max = 0.2", 'u_max = "fast"', "robot.u_max"),
    ("bool is not a number", FIG12, "Ks = 1.0", "Ks = true", "gains.Ks"),
    ("non-positive limit", FIG12, "u_max = 0.2", "u_max = 0.0", "robot.u_max"),
    ("negative omega_max", FIG12, "omega_max = 1.0", "omega_max = -1.0", "robot.omega_max"),
    ("non-positive gain", FIG12, "Ks = 1.0", "Ks = -1.0", "gains.Ks"),
    ("non-positive gain (9)", FIG06, "Ki = 0.00007", "Ki = 0.0", "gains.Ki"),
    ("chi_a <= chi_b", FIG12, "chi_a = 2.0", "chi_a = 1.0", "field.chi_a"),
    ("n < 1", FIG12, "n = 1", "n = 0", "field.n"),
    ("n not an integer", FIG12, "n = 1", "n = 1.5", "field.n"),
    ("dt <= 0", FIG12, "dt = 0.01\ntol", "dt = 0.0\ntol", "sim.dt"),
    ("dt >= t_final", FIG12, "dt = 0.01\ntol", "dt = 400.0\ntol", "sim.dt"),
    ("gains violate (11), first", FIG06, "K1 = 4.0", "K1 = 40.0", "gains.K1"),
    ("gains violate (11), second", FIG06, "Kp = 0.75", "Kp = 0.99", "gains.Kp"),
    ("gains violate (25)", FIG12, "K1 = 0.1", "K1 = 10.0", "gains.K1"),
    ("gains violate [8]", BUNDLED["extra-siegwart"].read_text(), "k_alpha = 0.5", "k_alpha = 0.01", "gains.k_alpha"),
    (
        "siegwart k_beta must be negative",
        BUNDLED["extra-siegwart"].read_text(),
        "k_beta = -0.1",
        "k_beta = 0.1",
        "gains.k_beta",
    ),
    ("start within chi_b", FIG12, "x = 10.0\ny = 10.0", "x = 8.5\ny = 8.5", "start"),
    ("both omega_max and r_min", FIG12, "omega_max = 1.0", "omega_max = 1.0\nr_min = 0.2", "robot.omega_max"),
    ("r_min so small that omega_max = inf", FIG12, "omega_max = 1.0", "r_min = 1e-320", "robot.r_min"),
    ("neither omega_max nor r_min", FIG12, "omega_max = 1.0\n", "", "robot.omega_max"),
    ("unknown law", FIG12, 'law = "avoidance"', 'law = "pid"', "law"),
    ("law not a string", FIG12, 'law = "avoidance"', 'law = ["avoidance"]', "law"),
    ("field for a law without one", FIG06, "[sim]", "[field]\nbeta = 1.0\n\n[sim]", "field"),
    ("unknown table", FIG12, "[field]\n", "[notfield]\n", "notfield"),
    ("missing field table", FIG12, FIG12[FIG12.index("[field]") : FIG12.index("[[obstacles]]")], "", "field"),
    ("obstacles for a law without a field", FIG06, "[sim]", "[[obstacles]]\nx = 3.0\ny = 3.0\n\n[sim]", "obstacles"),
    ("more steps than allowed", FIG12, "t_final = 400.0", "t_final = 1e12", "sim.dt"),
    ("subnormal dt (t_final/dt = inf)", FIG12, "dt = 0.01\ntol", "dt = 1e-320\ntol", "sim.dt"),
    ("bad obstacle key", FIG12, "x = 3.0\ny = 3.0", "x = 3.0\ny = 3.0\nradius = 1.0", "obstacles[0].radius"),
    ("obstacle beta <= 0", FIG12, "x = 3.0\ny = 3.0", "x = 3.0\ny = 3.0\nbeta = 0.0", "obstacles[0].beta"),
    # nan means "not given" to Obstacle/Field built in Python; in a file it is a given, non-finite value
    ("obstacle beta nan", FIG12, "x = 3.0\ny = 3.0", "x = 3.0\ny = 3.0\nbeta = nan", "obstacles[0].beta"),
    ("obstacle delta nan", FIG12, "x = 3.0\ny = 3.0", "x = 3.0\ny = 3.0\ndelta = nan", "obstacles[0].delta"),
    ("field chi_b nan", FIG12, "chi_b = 1.0", "chi_b = nan", "field.chi_b"),
    ("optional field chi_b nan", BUNDLED["fig13-apf"].read_text(), "chi_b = 1.0", "chi_b = nan", "field.chi_b"),
    ("bad name", FIG12, 'name = "fig12-two-obstacles"', 'name = "../evil"', "name"),
    ("not TOML", FIG12, "[sim]", "[sim", "(file)"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_exits_2_names_key_and_writes_nothing(case, tmp_path, capsys):
    _, base, old, new, key = case
    base = "\n" + base
    assert "\n" + old in base, "test case does not apply to the base file"
    f = tmp_path / "bad.toml"
    f.write_text(base.replace("\n" + old, "\n" + new, 1))  # at a line start: not inside the description
    out = tmp_path / "out"
    code = main(["simulate", str(f), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert str(f) in err
    assert f"[{key}]" in err
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize(
    "given, hint", [("fig12-two-obstacle", "matching"), ("fig12_two_obstacles.toml", "of a close name")]
)
def test_misspelt_bundled_name_exits_2_and_suggests_the_close_ones(given, hint, tmp_path, capsys):
    code = main(["simulate", given, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and given in err and "No such file" in err
    assert f"bundled scenarios {hint}: fig12-two-obstacles" in err
    assert not (tmp_path / "o").exists()


def test_a_folder_named_like_a_bundled_scenario_does_not_hide_it(tmp_path, monkeypatch, capsys):
    """`simulate fig06-start1 --out fig06-start1` twice: the second run read the output folder."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "fig06-start1").mkdir()
    assert main(["simulate", "fig06-start1", "--out", "fig06-start1"]) == 0
    assert (tmp_path / "fig06-start1" / "fig06-start1.json").is_file()
    assert main(["simulate", str(tmp_path / "fig06-start1.toml"), "--out", "o"]) == 2  # a .toml path is taken as given


def test_missing_file_exits_2(tmp_path, capsys):
    code = main(["simulate", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o")])
    assert code == 2
    assert "nope.toml" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("what", ["a folder", "not UTF-8"])
def test_unreadable_scenario_file_exits_2(what, tmp_path, capsys):
    f = tmp_path / "s.toml"
    if what == "a folder":
        f.mkdir()
    else:
        f.write_bytes(b"\xff\xfe" + FIG12.encode())
    out = tmp_path / "o"
    assert main(["simulate", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{f}: [(file)]" in err and ("Is a directory" in err or "not UTF-8" in err)
    assert not out.exists()


def test_constraint_violation_can_be_allowed_with_a_warning(tmp_path, capsys):
    f = tmp_path / "study.toml"
    f.write_text(FIG06.replace("Kp = 0.75", "Kp = 0.99").replace("t_final = 120.0", "t_final = 2.0"))
    code = main(["simulate", str(f), "--out", str(tmp_path), "--allow-constraint-violation"])
    err = capsys.readouterr().err
    assert code == 0
    assert "warning:" in err and "(11)" in err and "[gains.Kp]" in err
    assert (tmp_path / "fig06-start1.json").exists()


def test_target_within_chi_a_is_a_warning():
    text = FIG12.replace("[target]\nx = 0.0\ny = 0.0", "[target]\nx = 2.0\ny = 2.0")
    import tomllib

    with pytest.warns(ScenarioWarning, match="target is within chi_a"):
        s = parse_scenario(tomllib.loads(text), source="t.toml")
    assert any("[target]" in w for w in s.warnings)


def test_ipc_tolerance_below_its_stop_radius_is_a_warning():
    import tomllib

    text = BUNDLED["fig07-ipc"].read_text().replace("\ntol = 0.025", "\ntol = 0.01")
    with pytest.warns(ScenarioWarning, match=r"\[sim.tol\] tol = 0.01 < gains.K_r = 0.025"):
        s = parse_scenario(tomllib.loads(text), source="t.toml")
    assert any("[sim.tol]" in w for w in s.warnings)


def test_r_min_sets_omega_max():
    import tomllib

    text = FIG12.replace("omega_max = 1.0", "r_min = 0.25")
    s = parse_scenario(tomllib.loads(text))
    assert s.robot.omega_max == pytest.approx(0.2 / 0.25)


def test_scenario_error_carries_file_key_condition(tmp_path):
    f = tmp_path / "x.toml"
    f.write_text(FIG12.replace("n = 1", "n = 0"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert info.value.file == str(f) and info.value.key == "field.n" and "> 0" in info.value.condition


def test_non_finite_trajectory_stops_with_time_and_state(tmp_path, capsys):
    """An unstable discretisation (huge gain, huge step) overflows: exit 3, time and state, nothing written."""
    text = (
        BUNDLED["extra-siegwart"]
        .read_text()
        .replace("k_rho = 0.04", "k_rho = 50.0")
        .replace("k_alpha = 0.5", "k_alpha = 60.0")
        .replace("dt = 0.01", "dt = 1.0")
        .replace("t_final = 120.0", "t_final = 5000.0")
    )
    f = tmp_path / "unstable.toml"
    f.write_text(text)
    out = tmp_path / "out"
    code = main(["simulate", str(f), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 3
    assert "non-finite at t =" in err and "last finite state" in err
    assert not out.exists() or not any(out.iterdir())


def test_a_table_given_as_a_value_names_the_table():
    import tomllib

    data = tomllib.loads(FIG12)
    data["robot"] = 5
    with pytest.raises(ScenarioError, match="must be a table, got int") as info:
        parse_scenario(data)
    assert info.value.key == "robot"


def test_an_mpc_table_is_read_into_the_scenario():
    """[mpc] of an MPC scenario becomes its MPCSettings (N, terminal), not the defaults or nothing."""
    import tomllib

    data = tomllib.loads(FIG12)
    data["law"], data["gains"] = "mpc", {}
    data["mpc"] = {"N": 10, "terminal": "blf"}
    s = parse_scenario(data)
    assert s.mpc is not None and (s.mpc.N, s.mpc.terminal) == (10, "blf")
