"""Every gain constraint and numeric bound of the scenario schema at its edge.

At equality, just inside and just outside (relative 1e-12): a constraint accepting a
violation of 50 %, or a strict bound written as non-strict, fails here.
"""

from __future__ import annotations

import copy
import math
import tomllib
import warnings

import pytest

from wheelbot_cas.config.scenario import MAX_STEPS, ScenarioError, ScenarioWarning, parse_scenario, resolve_scenario

EPS = 1e-12


def _data(name: str) -> dict:
    with open(resolve_scenario(name), "rb") as fh:
        return tomllib.load(fh)


def _accepts(data: dict) -> bool:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ScenarioWarning)
            parse_scenario(copy.deepcopy(data))
    except ScenarioError:
        return False
    return True


def _with(data: dict, **tables) -> dict:
    out = copy.deepcopy(data)
    for table, values in tables.items():
        out[table] = {**out.get(table, {}), **values}
    return out


# ------------------------------------------------------------------ (11): 0 < u_max K1 < Kp
def test_eq11a_strict_at_equality():
    base = _data("fig06-start1")  # u_max = 0.05, K1 = 4: u_max K1 = 0.2 exactly in double (×4 is exact)
    assert 0.05 * 4.0 == 0.2
    assert not _accepts(_with(base, gains={"Kp": 0.2}))  # equality violates the strict (11)
    assert _accepts(_with(base, gains={"Kp": 0.2 * (1 + EPS)}))
    assert not _accepts(_with(base, gains={"Kp": 0.2 * (1 - EPS)}))


def test_eq11b_strict_at_equality():
    base = _data("fig06-start1")
    Kp, Ki = 0.75, 0.00007
    edge = Kp + math.sqrt(Ki) * math.pi  # the margin ω_max − (Kp + √Ki π) is exactly 0 in double
    assert not _accepts(_with(base, robot={"omega_max": edge}))
    assert _accepts(_with(base, robot={"omega_max": edge * (1 + EPS)}))
    assert not _accepts(_with(base, robot={"omega_max": edge * (1 - EPS)}))


def test_eq11_error_names_the_gain_and_the_equation():
    with pytest.raises(ScenarioError) as err:
        parse_scenario(_with(_data("fig06-start1"), gains={"Kp": 0.2 * (1 - EPS)}), source="x.toml")
    text = str(err.value)
    assert "x.toml" in text and "gains.K1" in text and "(11)" in text


def test_constraint_violation_allowed_is_a_warning():
    data = _with(_data("fig06-start1"), gains={"Kp": 0.2 * (1 - EPS)})
    with pytest.warns(ScenarioWarning, match=r"\(11\)"):
        parse_scenario(data, allow_constraint_violation=True)


# ------------------------------------------------------------------ (25): K1 u_max ≤ ω_max
def test_eq25_non_strict_at_equality():
    base = _data("fig10-avoidance")  # u_max = 0.2
    u_max = base["robot"]["u_max"]
    K1 = 5.0  # 5 · 0.2 = 1.0000000000000000 in double
    assert K1 * u_max == 1.0
    robot = {k: v for k, v in base["robot"].items() if k != "r_min"}
    assert _accepts(_with(base, robot={**robot, "omega_max": 1.0}, gains={"K1": K1}))  # equality allowed
    assert _accepts(_with(base, robot={**robot, "omega_max": 1.0}, gains={"K1": K1 * (1 - EPS)}))
    assert not _accepts(_with(base, robot={**robot, "omega_max": 1.0}, gains={"K1": K1 * (1 + EPS)}))


# ------------------------------------------------------------------ [8]: k_alpha − k_rho > 0
def test_siegwart_strict_at_equality():
    base = _data("extra-siegwart")  # k_rho = 0.04
    assert not _accepts(_with(base, gains={"k_alpha": 0.04}))
    assert _accepts(_with(base, gains={"k_alpha": 0.04 * (1 + EPS)}))
    assert not _accepts(_with(base, gains={"k_alpha": 0.04 * (1 - EPS)}))


# ------------------------------------------------------------------ numeric bounds of the schema
def test_dt_below_t_final_strictly():
    base = _data("fig06-start1")
    t = base["sim"]["t_final"]
    assert not _accepts(_with(base, sim={"dt": t}))
    assert _accepts(_with(base, sim={"dt": t * (1 - EPS)}))
    assert not _accepts(_with(base, sim={"dt": 0.0}))
    assert _accepts(_with(base, sim={"dt": 1e-3}))


def test_step_count_limit():
    base = _data("fig06-start1")
    assert _accepts(_with(base, sim={"t_final": float(MAX_STEPS), "dt": 1.0}))
    assert not _accepts(_with(base, sim={"t_final": float(MAX_STEPS + 1), "dt": 1.0}))


def test_chi_a_above_chi_b_strictly():
    base = _data("fig10-avoidance")
    chi_b = base["field"]["chi_b"]
    assert not _accepts(_with(base, field={"chi_a": chi_b}))
    assert _accepts(_with(base, field={"chi_a": chi_b * (1 + 1e-9)}))
    assert not _accepts(_with(base, field={"chi_a": chi_b * (1 - EPS)}))


def test_switch_order_at_least_one():
    base = _data("fig10-avoidance")
    assert _accepts(_with(base, field={"n": 1}))
    assert not _accepts(_with(base, field={"n": 0}))


@pytest.mark.parametrize(
    "table, key", [("robot", "u_max"), ("sim", "tol"), ("gains", "K1"), ("gains", "Ks"), ("field", "beta")]
)
def test_positive_quantities_at_zero(table, key):
    base = _data("fig10-avoidance")
    assert not _accepts(_with(base, **{table: {key: 0.0}}))
    assert not _accepts(_with(base, **{table: {key: -base[table][key]}}))
    assert _accepts(_with(base, **{table: {key: base[table][key] * (1 - EPS)}}))


def test_start_at_chi_b_of_an_obstacle():
    base = _data("fig10-avoidance")  # obstacle at (4, 4), χ_b = 1
    ox, oy = base["obstacles"][0]["x"], base["obstacles"][0]["y"]
    chi_b = base["field"]["chi_b"]
    assert not _accepts(_with(base, start={"x": ox + chi_b * (1 - 1e-9), "y": oy}))
    assert _accepts(_with(base, start={"x": ox + chi_b * (1 + 1e-9), "y": oy}))


def test_a_400_digit_integer_is_bad_input_not_a_traceback(tmp_path, capsys):
    from wheelbot_cas.cli import main
    from wheelbot_cas.config.scenario import Sim

    with pytest.raises(ScenarioError, match=r"sim\.t_final.*about 401 digits"):
        Sim(10**400, 0.01, 0.05)
    text = resolve_scenario("fig10-avoidance").read_text().replace("K1 = 0.1", "K1 = 1" + "0" * 400)
    f = tmp_path / "big.toml"
    f.write_text(text)
    assert main(["simulate", str(f), "--out", str(tmp_path / "out")]) == 2
    with pytest.raises(ScenarioError, match="digits"):
        Sim(10**5000, 0.01, 0.05)  # beyond Python's int -> str limit too
    assert "gains.K1" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_a_file_with_several_errors_reports_all_of_them(tmp_path):
    data = _data("fig10-avoidance")
    data["sim"]["dt"] = -1.0  # sim
    data["robot"]["u_max"] = 0.0  # robot
    data["obstacles"][0]["radius"] = 1.0  # obstacles[0]: unknown key
    data["field"]["chi_a"] = 0.5  # field: chi_a <= chi_b
    data["gains"]["Ks"] = -1.0  # gains: checked across tables, on stand-ins for the broken ones
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, source="many.toml")
    keys = [e.key for e in err.value.errors]
    assert keys[0] == err.value.key
    for key in ("robot.u_max", "obstacles[0].radius", "sim.dt", "gains.Ks"):
        assert key in keys, keys
    assert any(k.startswith("field.chi") for k in keys), keys
    text = str(err.value)
    assert text.count("many.toml: [") == len(keys) and len(keys) == len(set(keys))


def test_one_error_is_reported_alone():
    data = _data("fig10-avoidance")
    data["sim"]["dt"] = -1.0
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data)
    assert [e.key for e in err.value.errors] == ["sim.dt"]


def test_a_utf8_bom_is_read_past(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + resolve_scenario("fig06-start1").read_bytes())
    from wheelbot_cas.config.scenario import load_scenario

    assert load_scenario(f).name == "fig06-start1"


@pytest.mark.parametrize(
    "given, expected",
    [("fig12", ["fig12-two-obstacles"]), ("start3", ["fig06-start3"]), ("fig07", ["fig07-ipc", "fig07-positioning"])],
)
def test_a_partial_name_suggests_the_matching_bundled_scenarios(given, expected, tmp_path, monkeypatch):
    from wheelbot_cas.config.scenario import load_scenario

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError) as err:
        load_scenario(given)
    text = str(err.value)
    assert "bundled scenarios matching: " + ", ".join(expected) in text


@pytest.mark.parametrize("table, key", [("start", "x"), ("target", "y"), ("start", "psi")])
def test_coordinates_beyond_the_limit_are_refused(table, key):
    from wheelbot_cas.config.scenario import MAX_COORDINATE

    base = _data("fig06-start1")
    assert _accepts(_with(base, **{table: {key: MAX_COORDINATE}}))
    assert not _accepts(_with(base, **{table: {key: 1.7e308}}))
    assert not _accepts(_with(base, **{table: {key: -MAX_COORDINATE * (1 + EPS)}}))


def test_mpc_codegen_step_limit_at_its_edge():
    # codegen = "c": at most MAX_CODEGEN_STEPS = 320 RK4 steps (N * substeps); the VM has no such limit
    from wheelbot_cas.config.mpc_settings import MAX_CODEGEN_STEPS, MPCSettings, MPCSettingsError

    assert MAX_CODEGEN_STEPS == 320
    MPCSettings(N=80, substeps=4, codegen="c")  # 320: allowed
    with pytest.raises(MPCSettingsError) as e:
        MPCSettings(N=81, substeps=4, codegen="c")  # 324
    assert e.value.key == "substeps" and "codegen" in e.value.condition  # N alone is within the limit
    MPCSettings(N=81, substeps=4, codegen="vm")
    with pytest.raises(MPCSettingsError) as e:
        MPCSettings(N=321, substeps=1, codegen="c")  # N alone is over the limit: N is named
    assert e.value.key == "N" and "codegen" in e.value.condition


@pytest.mark.parametrize("name", ["Ts", "tol", "w_pos", "w_terminal", "deadline"])  # max_solve_time: 0 = none
def test_mpc_positive_settings_reject_zero(name):
    from wheelbot_cas.config.mpc_settings import MPCSettings, MPCSettingsError

    with pytest.raises(MPCSettingsError) as e:
        MPCSettings(**{name: 0.0})
    assert e.value.key == name
