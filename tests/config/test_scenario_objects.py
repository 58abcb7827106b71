"""Scenario objects built in Python (or by dataclasses.replace) get the checks of a scenario file.

The checks live in the dataclasses' ``__post_init__``; ``parse_scenario`` only reads the
TOML's structure and adds the file name, so both paths raise the same ScenarioError.
"""

import dataclasses
import math
import tomllib

import pytest

from tests.config.scenarios_by_hand import fig12_by_hand
from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.scenario import (
    Field,
    Obstacle,
    Robot,
    Scenario,
    ScenarioError,
    ScenarioWarning,
    Sim,
    bundled_scenarios,
    load_scenario,
    parse_scenario,
    resolve_scenario,
)
from wheelbot_cas.mpc.closed_loop import simulate_mpc
from wheelbot_cas.mpc.controller import MPCController

NAN = math.nan


def fig12_data() -> dict:
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        return tomllib.load(fh)


def test_fig12_by_hand_equals_the_file():
    by_hand, loaded = fig12_by_hand(), load_scenario("fig12-two-obstacles")
    assert dataclasses.replace(by_hand, name=loaded.name, description=loaded.description, source=loaded.source) == (
        loaded
    )
    assert by_hand.obstacles[1] == Obstacle(8.0, 8.0, beta=100.0, delta=1.0)  # the field's beta, delta


@pytest.mark.parametrize("path", bundled_scenarios(), ids=lambda p: p.stem)
def test_bundled_scenario_round_trips(path):
    s = load_scenario(path)
    assert dataclasses.replace(s) == s
    init = {f.name: getattr(s, f.name) for f in dataclasses.fields(Scenario) if f.init}
    rebuilt = Scenario(**init)
    assert rebuilt == s and rebuilt.warnings == s.warnings
    assert Scenario(**{**init, "obstacles": list(s.obstacles), "start": list(s.start)}) == s  # normalised to tuples


# (id, a callable building the bad object, key, words of the condition)
HAND_BUILT = [
    ("Field n not an integer", lambda: Field(n=4.5), "field.n", "must be an integer"),
    ("Field n < 1", lambda: Field(n=0), "field.n", "must be > 0"),
    ("Field beta <= 0", lambda: Field(beta=-1.0), "field.beta", "must be > 0"),
    ("Field chi_a <= chi_b", lambda: Field(chi_a=1.0, chi_b=2.0), "field.chi_a", "must be > field.chi_b (2)"),
    ("Field chi_a without chi_b", lambda: Field(chi_a=2.0), "field.chi_a", "give both"),
    ("Field mu is a string", lambda: Field(mu="1"), "field.mu", "must be a number"),
    ("Obstacle x NaN", lambda: Obstacle(x=NAN, y=0.0), "obstacle.x", "must be finite"),
    ("Obstacle delta <= 0", lambda: Obstacle(0.0, 0.0, delta=-1.0), "obstacle.delta", "must be > 0"),
    ("Robot omega_max < 0", lambda: Robot(0.2, -1.0), "robot.omega_max", "must be > 0"),
    ("Sim dt >= t_final", lambda: Sim(1.0, 2.0, 0.1), "sim.dt", "must be < sim.t_final"),
    ("law needs a field", lambda: fig12_by_hand(field=Field(), obstacles=()), "field", "missing required table"),
    (
        "field without delta",
        lambda: fig12_by_hand(field=Field(beta=100.0, chi_a=2.0, chi_b=1.0)),
        "field.delta",
        "missing required key",
    ),
    ("gains violate (25)", lambda: fig12_by_hand(gains={"K1": 10.0, "Ks": 1.0}), "gains.K1", "violates (25)"),
    ("unknown gain", lambda: fig12_by_hand(gains={"K1": 0.1, "Ks": 1.0, "K9": 1.0}), "gains.K9", "unknown key"),
    ("missing gain", lambda: fig12_by_hand(gains={"K1": 0.1}), "gains.Ks", "missing required key"),
    ("gain <= 0", lambda: fig12_by_hand(gains={"K1": 0.1, "Ks": 0.0}), "gains.Ks", "must be > 0"),
    ("start NaN", lambda: fig12_by_hand(start=(10.0, 10.0, NAN)), "start.psi", "must be finite"),
    ("start of two numbers", lambda: fig12_by_hand(start=(10.0, 10.0)), "start", "must be (x, y, psi)"),
    ("start within chi_b", lambda: fig12_by_hand(start=(3.5, 3.5, 0.0)), "start", "within chi_b = 1 of obstacles[0]"),
    ("unknown law", lambda: fig12_by_hand(law="pid"), "law", "must be one of"),
    ("bad name", lambda: fig12_by_hand(name="../evil"), "name", "must be a file stem"),
    (
        "obstacle not an Obstacle",
        lambda: fig12_by_hand(obstacles=(Obstacle(3.0, 3.0), (8.0, 8.0))),
        "obstacles[1]",
        "must be an Obstacle",
    ),
    (
        "obstacles for a law without a field",
        lambda: fig12_by_hand(law="siegwart", gains={"k_rho": 0.04, "k_alpha": 0.5, "k_beta": -0.1}, field=Field()),
        "obstacles",
        "does not avoid obstacles",
    ),
    (
        "field for a law without one",
        lambda: fig12_by_hand(law="villela", gains={}, obstacles=()),
        "field",
        "uses no potential field",
    ),
    ("mpc settings for another law", lambda: fig12_by_hand(mpc=MPCSettings()), "mpc", "is not the MPC"),
    (
        "mpc Ts not a multiple of dt",
        lambda: fig12_by_hand(law="mpc", gains={}, mpc=MPCSettings(Ts=0.105)),
        "mpc.Ts",
        "must be a positive multiple of sim.dt = 0.01",
    ),
    (
        "mpc Ts > t_final",
        lambda: fig12_by_hand(law="mpc", gains={}, sim=Sim(0.2, 0.01, 0.05)),
        "mpc.Ts",
        "must be <= sim.t_final = 0.2",
    ),
]


@pytest.mark.parametrize("case", HAND_BUILT, ids=[c[0] for c in HAND_BUILT])
def test_hand_built_bad_object_raises_naming_key_and_condition(case):
    _, build, key, words = case
    with pytest.raises(ScenarioError) as err:
        build()
    assert err.value.key == key and words in err.value.condition and err.value.file is None


def test_file_and_hand_built_raise_the_same_error():
    """One check per condition: the file's error is the hand-built one plus the file name."""
    data = fig12_data()
    data["obstacles"][1]["delta"] = -1.0
    with pytest.raises(ScenarioError) as from_file:
        parse_scenario(data, source="f.toml")
    with pytest.raises(ScenarioError) as by_hand:
        Obstacle(8.0, 8.0, delta=-1.0)
    assert from_file.value.key == "obstacles[1].delta" and by_hand.value.key == "obstacle.delta"
    assert from_file.value.condition == by_hand.value.condition and from_file.value.file == "f.toml"

    data = fig12_data()
    data["field"]["chi_b"] = 0.0
    with pytest.raises(ScenarioError) as from_file:
        parse_scenario(data, source="f.toml")
    with pytest.raises(ScenarioError) as by_hand:
        fig12_by_hand(field=Field(beta=100.0, delta=1.0, chi_a=2.0, chi_b=0.0))
    assert from_file.value.key == by_hand.value.key == "field.chi_b"
    assert str(from_file.value) == "f.toml: " + str(by_hand.value)

    data = fig12_data()
    data["gains"]["K1"] = 10.0
    with pytest.raises(ScenarioError) as from_file:
        parse_scenario(data, source="f.toml")
    with pytest.raises(ScenarioError) as by_hand:
        fig12_by_hand(gains={"K1": 10.0, "Ks": 1.0})
    assert str(from_file.value) == "f.toml: " + str(by_hand.value)
    assert "(use --allow-constraint-violation to run anyway)" in str(by_hand.value)


@pytest.mark.parametrize(
    "change, key",
    [
        (lambda s: {"gains": {**s.gains, "K1": 10.0}}, "gains.K1"),  # (25): K1 u_max <= omega_max
        (lambda s: {"start": (3.5, 3.5, 0.0)}, "start"),
        (lambda s: {"field": Field(beta=100.0, chi_a=2.0, chi_b=1.0)}, "field.delta"),
        (lambda s: {"law": "positioning"}, "gains.Ks"),  # Ks is no gain of law (9)
        (lambda s: {"robot": Robot(0.2, 0.01)}, "gains.K1"),  # (25) with the new omega_max
    ],
)
def test_replace_revalidates(change, key):
    s = load_scenario("fig12-two-obstacles")
    with pytest.raises(ScenarioError) as err:
        dataclasses.replace(s, **change(s))
    assert err.value.key == key


def test_replace_of_a_part_revalidates():
    s = load_scenario("fig12-two-obstacles")
    with pytest.raises(ScenarioError) as err:
        dataclasses.replace(s.sim, dt=0.0)
    assert err.value.key == "sim.dt"
    with pytest.raises(ScenarioError) as err:
        dataclasses.replace(s.field, chi_b=3.0)
    assert err.value.key == "field.chi_a"
    with pytest.raises(ScenarioError) as err:
        dataclasses.replace(s.obstacles[0], x=math.inf)
    assert err.value.key == "obstacle.x"


def test_allowed_constraint_violation_is_a_warning_by_hand_too():
    with pytest.warns(ScenarioWarning, match=r"\[gains.K1\] violates \(25\)"):
        s = fig12_by_hand(gains={"K1": 10.0, "Ks": 1.0}, allow_constraint_violation=True)
    assert len(s.warnings) == 1 and "running anyway" in s.warnings[0]
    with pytest.warns(ScenarioWarning):
        again = dataclasses.replace(s, start=(10.0, 9.0, 0.0))  # the flag is kept, the warning recomputed
    assert again.warnings == s.warnings


def test_target_within_chi_a_warns_by_hand_too():
    with pytest.warns(ScenarioWarning, match=r"fig12-by-hand: \[target\] target is within chi_a = 2 of obstacles\[0\]"):
        s = fig12_by_hand(target=(2.0, 2.0))
    assert len(s.warnings) == 1


def test_construction_normalises_like_the_file():
    s = Scenario(
        name="ipc-by-hand",
        law="ipc",
        robot=Robot(1, 2),
        start=[0, 1, 0],
        target=(3, 4),
        gains={"K1": 4, "Kp": 0.75, "Ki": 7e-05},
        sim=Sim(10, 1, 0.05),
    )
    assert s.gains == {"K1": 4.0, "Kp": 0.75, "Ki": 7e-05, "K_r": 0.025, "sample_time": 0.05}  # defaults
    assert all(type(v) is float for v in (*s.start, *s.target, s.robot.u_max, s.sim.t_final, *s.gains.values()))
    assert s.start == (0.0, 1.0, 0.0)
    m = fig12_by_hand(law="mpc", gains={})
    assert m.mpc == MPCSettings() and m.samples_per_update == 50  # Ts = 0.5 s, dt = 0.01 s


def test_mpc_settings_given_apart_are_checked_against_sim_dt():
    """The controller re-validates its scenario with the settings it is given (one Ts check, in Scenario)."""
    sc = fig12_by_hand(law="mpc", gains={}, sim=Sim(5.0, 0.01, 0.05))
    with pytest.raises(ScenarioError) as err:
        simulate_mpc(sc, MPCSettings(Ts=0.105))
    assert err.value.key == "mpc.Ts" and "multiple of sim.dt = 0.01" in err.value.condition
    with pytest.raises(ScenarioError) as err:
        MPCController(fig12_by_hand())
    assert err.value.key == "law" and "'mpc'" in err.value.condition


def test_numpy_scalars_are_numbers_and_come_out_as_python_numbers():
    """Values computed with numpy (np.int64 from an int array, np.float32) are accepted and normalised."""
    import json

    import numpy as np

    from wheelbot_cas.codegen.params import from_scenario

    by_numpy = fig12_by_hand(
        robot=Robot(u_max=np.float32(0.25), omega_max=np.int64(1)),
        start=(np.int64(10), np.float32(10.0), 0),
        field=Field(beta=np.float32(100.0), delta=1.0, n=np.int64(1), chi_a=np.int32(2), chi_b=1.0),
    )
    assert type(by_numpy.field.n) is int and type(by_numpy.robot.omega_max) is float
    assert by_numpy.start == (10.0, 10.0, 0.0) and all(type(v) is float for v in by_numpy.start)
    assert from_scenario(by_numpy).chi_a == 2.0
    s = MPCSettings(N=np.int64(5), Ts=np.float32(0.5), w_u=1, max_iter=np.uint16(50))
    assert (type(s.N), type(s.Ts), type(s.w_u), type(s.max_iter)) == (int, float, float, int)
    json.dumps(s.to_dict())  # no numpy scalar left
    assert MPCSettings(Ts=1) == MPCSettings(Ts=1.0) and type(MPCSettings(Ts=1).Ts) is float


@pytest.mark.parametrize("value", ["0.1", True, "np.bool_"])
def test_strings_and_booleans_are_not_numbers_for_the_c_parameter_structs_either(value):
    """The C structs' checks took float(v): a string '0.1' got through (or raised a bare ValueError)."""
    import numpy as np

    from wheelbot_cas.codegen.params import PositioningParams

    value = np.bool_(True) if value == "np.bool_" else value
    with pytest.raises(ScenarioError, match=r"\[gains.K1\] must be a number"):
        PositioningParams((0.0, 0.0), value, 0.75, 7e-5, 0.2, 1.0)
    with pytest.raises(ScenarioError, match=r"\[field.n\] must be an integer"):
        Field(n=value)


def test_a_validated_scenario_cannot_be_changed_behind_its_checks():
    """Scenario.gains is read-only: s.gains["K1"] = 1000 used to run although (25) was violated."""
    import dataclasses

    from wheelbot_cas.config.scenario import load_scenario as load

    s = load("fig10-avoidance")
    with pytest.raises(TypeError):
        s.gains["K1"] = 1000.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.gains = {"K1": 1000.0, "Ks": 1.0}
    with pytest.raises(ScenarioError, match=r"gains\.K1.*\(25\)"):
        dataclasses.replace(s, gains={**s.gains, "K1": 1000.0})  # a change goes through the checks
