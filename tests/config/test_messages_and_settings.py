"""Bad input names the right key and says the condition with the values given; settings normalise.

Each test here is a blind spot found by the session-6 mutation sample of config/ (issue 17 item 5):
a key lost from an error, a message without the value that fails, a normalised value not stored,
the plant's control period against the sim, the MPC's RTI iterations against its convexification,
the solver records' options and stats. Expected values are computed from the inputs of the test.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
import warnings

import numpy as np
import pytest

from tests.config.scenarios_by_hand import fig12_by_hand
from wheelbot_cas.config.mpc_settings import MPCSettings, MPCSettingsError
from wheelbot_cas.config.mpc_solvers import (
    NLP_FUNCTIONS,
    SOLVER_RECORDS,
    SolveStats,
    StageStructure,
    wall_clock_limit,
)
from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import (
    Field,
    Robot,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    Sim,
    check_gain_constraints,
    load_scenario,
    parse_scenario,
    resolve_scenario,
)


def _data(name: str) -> dict:
    with open(resolve_scenario(name), "rb") as fh:
        return tomllib.load(fh)


def _error(data: dict) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(copy.deepcopy(data))
    return info.value


# ------------------------------------------------------------------ ScenarioError
def test_every_error_of_a_report_carries_the_file():
    first = ScenarioError("gains.K1", "must be > 0")
    second = ScenarioError("sim.dt", "must be < sim.t_final")
    err = ScenarioError("robot.u_max", "must be > 0", "a.toml", (first, second))
    assert [e.file for e in err.errors] == ["a.toml"] * 3
    assert [e.file for e in err.others] == ["a.toml"] * 2
    assert [(e.key, e.condition) for e in err.errors] == [
        ("robot.u_max", "must be > 0"),
        ("gains.K1", "must be > 0"),
        ("sim.dt", "must be < sim.t_final"),
    ]
    assert str(err).splitlines() == [
        "a.toml: [robot.u_max] must be > 0",
        "a.toml: [gains.K1] must be > 0",
        "a.toml: [sim.dt] must be < sim.t_final",
    ]


def test_a_file_with_several_errors_names_the_file_in_each(tmp_path):
    text = resolve_scenario("fig12-two-obstacles").read_text()
    f = tmp_path / "two.toml"
    f.write_text(text.replace("u_max = 0.2", "u_max = -0.2").replace("n = 1", "n = 0"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    errors = info.value.errors
    assert len(errors) >= 2
    assert {e.key for e in errors} >= {"robot.u_max", "field.n"}
    assert all(e.file == str(f) for e in errors)


# ------------------------------------------------------------------ keys of the errors
@pytest.mark.parametrize("part", ["robot", "sim", "field"])
def test_a_part_of_the_wrong_type_is_named(part):
    with pytest.raises(ScenarioError) as info:
        fig12_by_hand(**{part: "not an object"})
    err = info.value
    assert err.key == part
    cls = {"robot": Robot, "sim": Sim, "field": Field}[part]
    assert f"must be a {cls.__name__}, got str" in err.condition


def test_obstacles_given_as_one_table_are_named():
    data = _data("fig12-two-obstacles")
    data["obstacles"] = {"x": 3.0, "y": 3.0}  # [obstacles], not [[obstacles]]
    err = _error(data)
    assert err.key == "obstacles" and "array of tables" in err.condition


def test_obstacles_for_a_law_that_does_not_avoid_them_say_what_to_remove():
    data = _data("fig06-start1")
    data["obstacles"] = [{"x": 3.0, "y": 3.0}]
    err = _error(data)
    assert err.key == "obstacles"
    assert "remove the [[obstacles]] tables" in err.condition
    assert repr(data["law"]) in err.condition


# ------------------------------------------------------------------ normalisation
def test_sim_stores_its_settings_as_python_floats():
    sim = Sim(t_final=np.float32(2.5), dt=1, tol=np.float64(0.25))
    for name, given in (("t_final", np.float32(2.5)), ("dt", 1), ("tol", np.float64(0.25))):
        value = getattr(sim, name)
        assert type(value) is float, name
        assert value == float(given)
    assert not hasattr(sim, "TOL")
    assert sim.steps == round(2.5 / 1.0)


# ------------------------------------------------------------------ the gain constraints' message
def test_a_violated_constraint_names_each_input_with_its_value():
    robot = Robot(u_max=0.05, omega_max=1.0)
    gains = {"K1": 40.0, "Kp": 0.75, "Ki": 0.00007}  # u_max K1 = 2 > Kp: (11) fails
    out = check_gain_constraints("positioning", gains, robot)
    assert out, "u_max K1 > Kp must violate (11)"
    key, condition = out[0]
    assert key == "gains.K1"
    assert "(11)" in condition
    args = condition.split("fails (", 1)[1].split("; margin")[0]
    values = {**gains, "u_max": robot.u_max, "omega_max": robot.omega_max}
    for part in args.split(", "):
        name, value = part.split(" = ")
        assert float(value) == pytest.approx(values[name], rel=1e-5), part
    assert "K1 = 40" in args and "u_max = 0.05" in args


# ------------------------------------------------------------------ the plant against the sim
def _fig12(**plant) -> dict:
    data = _data("fig12-two-obstacles")
    data["plant"] = plant
    return data


def test_control_period_a_multiple_of_dt_is_accepted_and_counted():
    dt = _data("fig12-two-obstacles")["sim"]["dt"]
    s = parse_scenario(_fig12(control_period=3 * dt))
    assert s.plant.control_period == 3 * dt
    assert s.samples_per_control == 3


@pytest.mark.parametrize("factor", [2.5, 1 + 1e-6, 0.5])
def test_control_period_not_a_multiple_of_dt_is_refused(factor):
    dt = _data("fig12-two-obstacles")["sim"]["dt"]
    err = _error(_fig12(control_period=factor * dt))
    assert err.key == "plant.control_period"
    assert f"multiple of sim.dt = {dt:g}" in err.condition and f"{factor * dt:g}" in err.condition


def test_control_period_beyond_the_run_is_refused():
    sim = _data("fig12-two-obstacles")["sim"]
    period = 2 * sim["t_final"]
    err = _error(_fig12(control_period=period))
    assert err.key == "plant.control_period"
    assert f"<= sim.t_final = {sim['t_final']:g}" in err.condition and f"{period:g}" in err.condition
    edge = parse_scenario(_fig12(control_period=sim["t_final"]))  # at the run's length: allowed
    assert edge.plant.control_period == sim["t_final"]


def test_control_period_of_the_mpc_is_refused_naming_its_own_period():
    data = _fig12(control_period=0.05)
    data["law"], data["gains"] = "mpc", {}
    err = _error(data)
    assert err.key == "plant.control_period"
    assert "mpc.Ts" in err.condition and "remove plant.control_period" in err.condition
    assert "0.05" in err.condition and "'mpc'" in err.condition


def test_plant_describe_says_the_noise_it_adds():
    p = PlantSettings(sigma_x=0.01, sigma_y=0.25, sigma_psi=1e-3, seed=7)
    text = p.describe()
    assert f"sigma (x, y, psi) = ({p.sigma_x:g}, {p.sigma_y:g}, {p.sigma_psi:g}), seed 7" in text
    assert PlantSettings().describe() == "ideal"
    both = PlantSettings(saturate=True, tau=0.2, delay_steps=3, control_period=0.5).describe()
    assert both == "saturate; tau = 0.2 s; delay 3 steps; control period 0.5 s"


# ------------------------------------------------------------------ MPC settings
def test_rti_iterations_above_one_needs_the_reduced_convexification():
    with pytest.raises(MPCSettingsError) as info:
        MPCSettings(rti_iterations=2, convexify="stage")
    err = info.value
    assert err.key == "rti_iterations" and err.scenario_key == "mpc.rti_iterations"
    assert 'convexify = "reduced"' in err.condition
    assert "got 2 with convexify = 'stage'" in err.condition
    assert MPCSettings(rti_iterations=2, convexify="reduced").rti_iterations == 2
    assert MPCSettings(rti_iterations=1, convexify="stage").rti_iterations == 1


@pytest.mark.parametrize("table", [None, 5, [1, 2], "N = 10"])
def test_mpc_table_that_is_not_a_table_is_named(table):
    with pytest.raises(MPCSettingsError) as info:
        MPCSettings.from_table(table)
    assert info.value.key == "" and info.value.scenario_key == "mpc"
    assert f"must be a table, got {type(table).__name__}" in info.value.condition


def test_mpc_table_with_an_unknown_key_is_named():
    with pytest.raises(MPCSettingsError) as info:
        MPCSettings.from_table({"N": 10, "horizon": 3})
    assert info.value.key == "horizon" and "unknown key" in info.value.condition
    assert "N" in info.value.condition.split("allowed: ")[1].split(", ")
    assert MPCSettings.from_table({"N": 12}).N == 12


def test_an_mpc_table_of_an_mpc_scenario_reaches_its_settings():
    data = _data("fig12-two-obstacles")
    data["law"], data["gains"] = "mpc", {}
    data["mpc"] = {"N": 12, "rti_iterations": 2, "convexify": "reduced"}
    s = parse_scenario(data)
    assert (s.mpc.N, s.mpc.rti_iterations, s.mpc.convexify) == (12, 2, "reduced")
    data["mpc"] = {"N": 12, "rti_iterations": 2}
    err = _error(data)
    assert err.key == "mpc.rti_iterations"


# ------------------------------------------------------------------ solver records
STRUCTURE = StageStructure(N=3, nx=(4, 4, 4, 4), nu=(2, 2, 2), ng=(1, 0, 2, 1), equality=(True, False, True, False))


@pytest.mark.parametrize("name", sorted(SOLVER_RECORDS))
def test_solver_options_cold_and_warm(name):
    rec = SOLVER_RECORDS[name]
    settings = MPCSettings(max_iter=77, max_iter_warm=9, tol=1e-7)
    cold = rec.options(settings, STRUCTURE, warm=False)
    warm = rec.options(settings, STRUCTURE, warm=True)
    assert cold[rec.group] == rec.plugin_options(settings, STRUCTURE)
    extra = rec.solver_options(settings, STRUCTURE)
    assert {k: v for k, v in cold.items() if k != rec.group} == extra
    assert {k: v for k, v in warm.items() if k != rec.group} == extra
    for k, v in rec.warm_options.items():
        assert warm[rec.group][k] == v
    own = rec.plugin_options(settings, STRUCTURE)
    if "max_iter" in own:
        assert cold[rec.group]["max_iter"] == 77
        assert warm[rec.group]["max_iter"] == 9  # the warm solves' own cap
        uncapped = rec.options(MPCSettings(max_iter=77, max_iter_warm=0), STRUCTURE, warm=True)
        assert uncapped[rec.group]["max_iter"] == 77  # 0: no own cap
    else:
        assert "max_iter" not in warm[rec.group]
    if "N" in extra:
        assert extra["N"] == STRUCTURE.N and extra["nx"] == list(STRUCTURE.nx) and extra["ng"] == list(STRUCTURE.ng)


def test_solver_options_have_no_clock_unless_asked():
    ipopt = SOLVER_RECORDS["ipopt"]
    assert "max_wall_time" not in ipopt.options(MPCSettings(), STRUCTURE, warm=False)["ipopt"]
    timed = ipopt.options(MPCSettings(max_solve_time=0.25), STRUCTURE, warm=True)["ipopt"]
    assert timed["max_wall_time"] == 0.25
    assert wall_clock_limit(MPCSettings(max_solve_time=0.5), "max_cpu_time") == {"max_cpu_time": 0.5}
    with pytest.raises(ValueError, match="clock options"):
        wall_clock_limit(MPCSettings(), "max_iter")


@pytest.mark.parametrize("name", sorted(SOLVER_RECORDS))
def test_solver_read_takes_status_iterations_and_times_from_the_stats(name):
    rec = SOLVER_RECORDS[name]
    times = {f"t_wall_{f}": 0.001 * (i + 1) for i, f in enumerate(NLP_FUNCTIONS)}
    stats = {"success": 1, "return_status": "Solve_Succeeded", "iter_count": 12, "t_wall_total": 0.5, **times}
    got = rec.read(stats)
    assert got == SolveStats(
        success=True,
        status="Solve_Succeeded",
        iterations=12,
        time_solver=0.5,
        time_functions=sum(times.values()),
        time_linsol=rec.linsol_time(stats),
    )
    # a numeric status names the solver; missing entries: unknown, -1 iterations, no times
    bare = rec.read({"return_status": 3})
    assert bare.status == f"{name} return code 3"
    assert bare.success is False and bare.iterations == -1
    assert bare.time_solver is None and bare.time_functions is None
    assert rec.read({}).status == "unknown"
    partial = {k: v for k, v in times.items() if k != "t_wall_nlp_hess_l"}
    assert rec.read(partial).time_functions is None  # a sum of some functions only is not reported


def test_fatrop_reports_its_linear_algebra_time():
    rec = SOLVER_RECORDS["fatrop"]
    assert rec.read({"fatrop": {"compute_sd_time": 0.125}}).time_linsol == 0.125
    assert rec.read({}).time_linsol is None
    assert SOLVER_RECORDS["ipopt"].read({"fatrop": {"compute_sd_time": 0.125}}).time_linsol is None


def test_a_scenario_by_hand_with_a_plant_of_the_wrong_type_is_named():
    with pytest.raises(ScenarioError) as info:
        fig12_by_hand(plant={"saturate": True})
    assert info.value.key == "plant" and "PlantSettings" in info.value.condition
    ok = fig12_by_hand(plant=PlantSettings(saturate=True))
    assert isinstance(ok, Scenario) and ok.plant.saturate


def test_nan_is_not_a_value_of_the_mpc_settings():
    with pytest.raises(MPCSettingsError) as info:
        MPCSettings(Ts=math.nan)
    assert info.value.key == "Ts"


# ------------------------------------------------------------------ the [plant] table
@pytest.mark.parametrize(
    ("table", "keys"),
    [
        ({"tau": -0.1}, ["plant.tau"]),
        ({"saturate": 1}, ["plant.saturate"]),
        ({"delay_steps": 1.5}, ["plant.delay_steps"]),
        ({"sigma_psi": -1e-300}, ["plant.sigma_psi"]),
        ({"seed": 2**63}, ["plant.seed"]),
        ({"control_period": math.inf}, ["plant.control_period"]),
        ({"tau": -1.0, "sigma_x": -1.0, "colour": "red"}, ["plant.colour", "plant.tau", "plant.sigma_x"]),
    ],
)
def test_bad_plant_values_are_all_named_in_the_scenario(table, keys):
    err = _error(_fig12(**table))
    assert [e.key for e in err.errors] == keys


def test_a_plant_table_that_is_not_a_table_is_named():
    data = _data("fig12-two-obstacles")
    data["plant"] = 3
    err = _error(data)
    assert err.key == "plant" and "must be a table, got int" in err.condition


def test_plant_settings_error_pairs_and_scenario_keys():
    from wheelbot_cas.config.plant import PlantSettingsError

    err = PlantSettingsError("tau", "must be >= 0", others=(("seed", "must be an integer"), ("", "must be a table")))
    assert err.pairs == (("tau", "must be >= 0"), ("seed", "must be an integer"), ("", "must be a table"))
    assert err.scenario_keys == (
        ("plant.tau", "must be >= 0"),
        ("plant.seed", "must be an integer"),
        ("plant", "must be a table"),
    )
    assert str(err).splitlines() == [
        "[plant.tau] must be >= 0",
        "[plant.seed] must be an integer",
        "[plant] must be a table",
    ]
    with pytest.raises(PlantSettingsError) as info:
        PlantSettings(tau=-1.0, seed=-1)
    assert [k for k, _c in info.value.pairs] == ["tau", "seed"]
    assert PlantSettings(seed=2**63 - 1).seed == 2**63 - 1  # the largest seed is allowed


@pytest.mark.parametrize(
    ("settings", "sampled"),
    [
        (PlantSettings(), False),
        (PlantSettings(saturate=True, tau=0.5), False),
        (PlantSettings(control_period=0.1), True),
        (PlantSettings(delay_steps=1), True),
        (PlantSettings(sigma_y=1e-9), True),
    ],
)
def test_plant_sampled_when_a_period_a_delay_or_noise_is_given(settings, sampled):
    assert settings.sampled is sampled
    assert settings.noisy is (settings.sigma_y > 0)
    assert settings.ideal is (settings == PlantSettings())


def test_plant_settings_round_trip_through_their_table():
    p = PlantSettings(saturate=True, tau=0.2, delay_steps=3, sigma_x=0.01, seed=5, control_period=0.5)
    table = p.to_dict()
    assert set(table) == {f.name for f in __import__("dataclasses").fields(PlantSettings)}
    assert PlantSettings.from_table(table) == p
    assert table["tau"] == 0.2 and table["delay_steps"] == 3 and table["saturate"] is True


def test_a_description_that_is_not_a_string_is_named():
    with pytest.raises(ScenarioError) as info:
        fig12_by_hand(description=5)
    assert info.value.key == "description" and "string" in info.value.condition
    data = _data("fig12-two-obstacles")
    data["description"] = ["a", "list"]
    assert _error(data).key == "description"


@pytest.mark.skipif(
    "MUTANT_UNDER_TEST" in os.environ, reason="mutmut's trampolines add stack frames between the caller and the warning"
)
def test_a_scenario_warning_points_at_the_line_that_built_the_scenario():
    import inspect

    kwargs = dataclasses_fields_of(fig12_by_hand(), target=(2.0, 2.0))  # within chi_a of obstacles[0]: a warning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ScenarioWarning)
        line = inspect.currentframe().f_lineno + 1
        Scenario(**kwargs)
    (w,) = [w for w in caught if issubclass(w.category, ScenarioWarning)]
    assert (w.filename, w.lineno) == (__file__, line)


def dataclasses_fields_of(s: Scenario, **changes) -> dict:
    """The constructor arguments of ``s`` with ``changes``."""
    import dataclasses

    out = {f.name: getattr(s, f.name) for f in dataclasses.fields(s) if f.init}
    out.update(changes)
    return out


@pytest.mark.parametrize("value", [1, "yes", None])
def test_allow_constraint_violation_must_be_a_bool(value):
    with pytest.raises(ScenarioError) as info:
        fig12_by_hand(allow_constraint_violation=value)
    assert info.value.key == "allow_constraint_violation" and "true or false" in info.value.condition


@pytest.mark.parametrize("data", [[1, 2], "law = 'avoidance'", 5, None])
def test_a_scenario_that_is_not_a_table_is_bad_input_not_a_traceback(data):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, source="x.toml")
    assert info.value.file == "x.toml" and f"must be a table, got {type(data).__name__}" in info.value.condition
