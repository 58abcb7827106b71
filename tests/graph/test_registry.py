"""The law registry: one record per law, and everything that lists laws reads it.

* each record agrees with its Function (gains and field keys are inputs, nothing else is
  left unset) and its constraint Functions take only gain names and u_max/omega_max;
* the scenario schema accepts exactly the record's keys;
* README.md shows exactly the rendering of the records;
* a law added as one record (here a toy law, in the test) is accepted by the scenario
  schema, bound to a Problem and simulated, with no other change.
"""

import dataclasses
import math
import re
import tomllib
from pathlib import Path

import casadi as ca
import pytest

from wheelbot_cas.config.scenario import Field, ScenarioError, bundled_scenarios, parse_scenario
from wheelbot_cas.graph import registry
from wheelbot_cas.graph.model import polar_coordinates
from wheelbot_cas.graph.registry import LAW_SPECS, GainSpec, LawSpec
from wheelbot_cas.sim.problem import STATE_INPUTS, build_problem

README = Path(__file__).resolve().parents[2] / "README.md"
FUNCTION_LAWS = [n for n, s in LAW_SPECS.items() if not s.receding_horizon]
#: inputs of a law Function that come from the scenario but are not a gain or a field key
COMMON_INPUTS = {*STATE_INPUTS, "target", "obstacles", "u_max", "omega_max"}
LIMITS = {"u_max", "omega_max"}


def test_records_are_named_by_their_key():
    assert all(name == spec.name for name, spec in LAW_SPECS.items())
    assert registry.ALL_LAWS == tuple(LAW_SPECS)
    assert set(registry.LAWS) | set(registry.RECEDING_HORIZON) == set(LAW_SPECS)
    assert set(registry.FIELD_LAWS) == {n for n in registry.LAWS if LAW_SPECS[n].takes_obstacles}


@pytest.mark.parametrize("name", FUNCTION_LAWS)
def test_gains_and_field_keys_are_the_inputs_of_the_function(name):
    spec = LAW_SPECS[name]
    f = spec.function(n=2, m=3)
    inputs = set(f.name_in())
    gains = {g.name for g in spec.gains}
    field = {k.name for k in spec.field if k.function_input}
    assert gains <= inputs, f"gains that are not inputs of {f.name()}: {gains - inputs}"
    assert field <= inputs, f"field keys that are not inputs of {f.name()}: {field - inputs}"
    assert not {k.name for k in spec.field if not k.function_input} & inputs
    unset = inputs - gains - field - COMMON_INPUTS
    assert not unset, f"inputs of {f.name()} that no scenario key sets: {unset}"
    assert set(spec.obstacle_keys) <= field, "per-obstacle keys override field keys"
    assert ("obstacles" in inputs) == spec.takes_obstacles
    assert f.name_out()[:2] == ["u", "omega"]


@pytest.mark.parametrize("name", list(LAW_SPECS))
def test_constraints_take_only_gains_and_the_limits(name):
    spec = LAW_SPECS[name]
    gains = {g.name for g in spec.gains}
    for c in spec.gain_constraints():
        assert isinstance(c.margin, ca.Function)
        assert set(c.margin.name_in()) <= gains | LIMITS, c.margin.name_in()
        assert c.margin.name_out() == ["margin"]
        assert c.key.removeprefix("gains.") in gains, f"the error names {c.key}, not a gain of {name}"
        assert c.equation in ("(11)", "(25)", "[8]")
    assert bool(spec.gain_constraints()) == bool(spec.constraint_doc)
    assert registry.gain_constraints(name) == spec.gain_constraints()


@pytest.mark.parametrize("name", list(LAW_SPECS))
def test_field_keys_are_field_attributes_with_its_defaults(name):
    defaults = {f.name: f.default for f in dataclasses.fields(Field)}
    for k in LAW_SPECS[name].field:
        assert k.name in defaults
        if not k.required:  # the record's default is the dataclass's (NaN: not given)
            d = defaults[k.name]
            assert d == k.default or (math.isnan(d) and math.isnan(k.default)), (k, d)


def test_receding_horizon_law_is_not_a_function():
    for name in registry.RECEDING_HORIZON:
        with pytest.raises(ValueError, match="receding-horizon controller, not a Function"):
            registry.law_function(name)
    with pytest.raises(ValueError, match="unknown law 'pid'; expected one of positioning, ipc"):
        registry.law_function("pid")


def test_a_record_is_checked():
    with pytest.raises(ValueError, match="sign must be one of"):
        GainSpec("K1", sign="nonnegative")
    with pytest.raises(ValueError, match="a builder exactly when"):
        LawSpec("x", "(0)", "", None)
    with pytest.raises(ValueError, match="obstacle keys for a law that takes no obstacles"):
        LawSpec("x", "(0)", "", lambda n, m: None, obstacle_keys=("beta",))


# ---------------------------------------------------------------------------
# the scenario schema accepts exactly the record's keys


def _base(law: str) -> dict:
    """A bundled scenario of ``law`` as a dict (for mpc, the one with obstacles)."""
    for p in bundled_scenarios():
        data = tomllib.loads(p.read_text())
        if data["law"] == law:
            return data
    return {
        "name": "mpc",
        "law": "mpc",
        "robot": {"u_max": 0.2, "omega_max": 1.0},
        "start": {"x": 10.0, "y": 10.0, "psi": 0.0},
        "target": {"x": 0.0, "y": 0.0},
        "field": {"beta": 100.0, "delta": 1.0, "n": 1, "chi_a": 2.0, "chi_b": 1.0},
        "obstacles": [{"x": 5.0, "y": 4.0}],
        "sim": {"t_final": 10.0, "dt": 0.5, "tol": 0.05},
    }


def _allowed(data: dict, table: str) -> set[str]:
    """The keys the schema allows in ``table`` (from the message for an unknown key)."""
    with pytest.raises(ScenarioError, match="unknown key; allowed: ") as err:
        parse_scenario(data)
    assert err.value.key.startswith(table)
    allowed = err.value.condition.removeprefix("unknown key; allowed: ")
    return set() if allowed.startswith("none") else set(allowed.split(", "))


@pytest.mark.parametrize("name", list(LAW_SPECS))
def test_scenario_schema_accepts_exactly_the_records_keys(name):
    spec = LAW_SPECS[name]
    data = _base(name)
    assert parse_scenario(data).law == name
    bad = {**data, "gains": {**data.get("gains", {}), "no_such_gain": 1.0}}
    assert _allowed(bad, "gains") == {g.name for g in spec.gains}
    if spec.field:
        bad = {**data, "field": {**data["field"], "no_such_key": 1.0}}
        assert _allowed(bad, "field") == {k.name for k in spec.field}
    if spec.takes_obstacles:
        bad = {**data, "obstacles": [{"x": 30.0, "y": 30.0, "no_such_key": 1.0}]}
        assert _allowed(bad, "obstacles[0]") == {"x", "y", *spec.obstacle_keys}
    for g in spec.gains:
        gains = {k: v for k, v in data["gains"].items() if k != g.name}
        if g.required:
            with pytest.raises(ScenarioError, match=rf"\[gains\.{g.name}\] missing required key"):
                parse_scenario({**data, "gains": gains})
        else:
            assert parse_scenario({**data, "gains": gains}).gains[g.name] == g.default


# ---------------------------------------------------------------------------
# README.md is the rendering of the registry


def test_readme_law_tables_are_the_registrys():
    text = README.read_text()
    tables = registry.readme_law_tables()
    assert tables in text, "README.md's law tables differ from registry.readme_law_tables(); paste its output"


def test_readme_scenario_example_lists_every_law():
    line = next(x for x in README.read_text().splitlines() if re.match(r'law = "\w+" +#', x))
    assert line.split("#", 1)[1].strip() == registry.law_choices()


# ---------------------------------------------------------------------------
# adding a law is adding one record


def _toy_law() -> ca.Function:
    """A proportional law for the test: u = K_u tanh(d) u_max, ω = K_w sin e_ψ."""
    q, target = ca.SX.sym("q", 3), ca.SX.sym("target", 2)
    K_u, K_w, u_max = ca.SX.sym("K_u"), ca.SX.sym("K_w"), ca.SX.sym("u_max")
    d, _, e = polar_coordinates()(q, target)
    return ca.Function(
        "toy",
        [q, target, K_u, K_w, u_max],
        [K_u * ca.tanh(d) * u_max, K_w * ca.sin(e)],
        ["q", "target", "K_u", "K_w", "u_max"],
        ["u", "omega"],
    )


def test_a_law_is_one_record(monkeypatch):
    from wheelbot_cas.simulation import simulate

    toy = LawSpec(
        "toy",
        "(test)",
        "a proportional law",
        lambda n, m: _toy_law(),
        gains=(GainSpec("K_u", default=1.0), GainSpec("K_w")),
        c_batch=True,
    )
    monkeypatch.setitem(LAW_SPECS, "toy", toy)
    data = {
        "name": "toy",
        "law": "toy",
        "robot": {"u_max": 0.2, "omega_max": 1.0},
        "start": {"x": 1.0, "y": 1.0, "psi": 0.0},
        "target": {"x": 0.0, "y": 0.0},
        "gains": {"K_w": 0.8},
        "sim": {"t_final": 5.0, "dt": 0.05, "tol": 0.05},
    }
    s = parse_scenario(data)
    assert s.gains == {"K_u": 1.0, "K_w": 0.8}
    with pytest.raises(ScenarioError, match=r"\[gains\.K_w\] must be > 0"):
        parse_scenario({**data, "gains": {"K_w": -1.0}})
    with pytest.raises(ScenarioError, match=r"\[field\] law 'toy' uses no potential field"):
        parse_scenario({**data, "field": {"beta": 1.0}})
    problem = build_problem(s)
    assert problem.param_names == ["target", "K_u", "K_w", "u_max"]
    r = simulate(s)
    assert r.metrics["final_distance"] < math.hypot(*s.start[:2])  # it drives toward the target
    assert "`toy` | (test) | `K_u` (default 1), `K_w` | — |" in registry.gains_table()


# ---------------------------------------------------------------------------
# the renderers themselves, without the README: what each cell says about its record (mutation
# testing, issue 17: the README comparison above is a comparison with committed text and does not
# count as a kill; these assertions are written from the records' meaning, not from the rendering)


def _rows(table: str) -> dict[str, list[str]]:
    """Law name -> its row's cells of a Markdown table whose first cell is ```name```."""
    lines = table.splitlines()
    out = {}
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        out[cells[0].strip("`")] = cells
    return out


def test_gains_table_has_one_row_per_law_with_its_equation_and_gains():
    table = registry.gains_table()
    lines = table.splitlines()
    assert lines[:2] == ["| law | equation | gains | gain constraint checked |", "|---|---|---|---|"]
    assert table.endswith("\n") and len(lines) == 2 + len(LAW_SPECS)
    rows = _rows(table)
    assert list(rows) == list(LAW_SPECS)
    for name, spec in LAW_SPECS.items():
        assert rows[name][1] == spec.equation
        for g in spec.gains:
            assert f"`{g.name}`" in rows[name][2]
    # hand-read from the records: k_beta < 0 and psi_goal of any sign with default 0 ([8])
    assert "`k_beta` (< 0)" in rows["siegwart"][2] and "`psi_goal` (any real, default 0)" in rows["siegwart"][2]
    assert "`K_r` (default 0.025)" in rows["villela"][2]
    assert rows["mpc"][2] == "— (settings: the `[mpc]` table)"


def test_gains_table_shows_a_shared_constraint_in_full_once():
    rows = _rows(registry.gains_table())
    # avoidance's equation is (22)–(24), so its cell names the constraint's equation (25) before the words
    assert rows["avoidance"][3] == f"(25): {LAW_SPECS['avoidance'].constraint_doc}"
    assert rows["apf"][3] == rows["gaussian"][3] == "(25)"  # shown in full by avoidance's row already
    assert rows["positioning"][3].startswith("(11): ") and "0 < u_max K1 < Kp" in rows["positioning"][3]
    assert rows["siegwart"][3] == LAW_SPECS["siegwart"].constraint_doc  # equation [8] is the law's own
    assert rows["ipc"][3] == rows["villela"][3] == rows["mpc"][3] == "—"


def test_field_table_lists_required_and_optional_keys_with_their_notes():
    table = registry.field_table()
    lines = table.splitlines()
    assert lines[:2] == ["| law | required | optional |", "|---|---|---|"]
    rows = _rows(table)
    assert list(rows) == [n for n, s in LAW_SPECS.items() if s.field]
    for name, cells in rows.items():
        for k in LAW_SPECS[name].field:
            assert f"`{k.name}`" in cells[1 if k.required else 2], (name, k.name)
    # apf: mu defaults to 1; chi_a/chi_b are optional with no default (NaN: "not given")
    assert rows["apf"][2] == "`mu` (default 1), `chi_a`, `chi_b`"
    assert rows["apf"][1] == "`beta`, `delta0` (influence distance of (7))"
    assert rows["avoidance"][2] == "—"
    # mpc needs the field only with obstacles, and says why
    assert rows["mpc"][1].endswith(f"; only {LAW_SPECS['mpc'].field_note}")


def test_obstacle_keys_sentence_names_each_key_with_its_laws():
    assert registry.obstacle_keys_sentence() == (
        "Per obstacle, `beta` (avoidance, apf, gaussian, mpc) and `delta` (avoidance, gaussian, mpc) "
        "override the field's value.\n"
    )


def test_readme_law_tables_are_the_three_parts_under_their_headings():
    text = registry.readme_law_tables()
    assert text.startswith("Gains per law (all must be > 0 unless noted; *default* means optional):\n\n")
    assert "\n" + registry.gains_table() in text
    assert "\nField keys per law (all > 0; `n` an integer ≥ 1):\n\n" + registry.field_table() in text
    assert text.endswith("\n" + registry.obstacle_keys_sentence())


def test_builders_keep_the_graph_builders_name_and_doc():
    from wheelbot_cas.graph import laws

    for spec, build in ((LAW_SPECS["apf"], laws.apf), (LAW_SPECS["positioning"], laws.positioning)):
        assert spec.builder.__name__ == build.__name__
        assert spec.builder.__doc__ == build.__doc__ and build.__doc__  # help(registry builder) shows the law


def test_law_function_passes_the_obstacle_count():
    for m in (0, 1, 3):
        f = registry.law_function("apf", 1, m)
        assert f.size_in("obstacles") == LAW_SPECS["apf"].function(1, m).size_in("obstacles")
    assert registry.law_function("apf", 1, 3).size_in("obstacles") != registry.law_function("apf", 1, 1).size_in(
        "obstacles"
    )


@pytest.mark.parametrize("law", [k for k, s in LAW_SPECS.items() if s.builder is not None])
def test_every_law_input_symbol_is_named_after_its_input(law):
    """The symbols a law Function is built from carry the names of its inputs (a scalar input ``K1`` is the
    symbol ``K1``, the vector ``q`` is ``q_0, q_1, q_2``), so an expression derived from the graph prints in
    the inputs' (the paper's) letters: a renamed symbol (``Ks`` built as ``ks``) would print a formula that
    names no input. Checked element by element on the Function's own inputs (n = 2, m = 3)."""
    f = registry.law_function(law, 2, 3)
    for i in range(f.n_in()):
        sym, name = f.sx_in(i), f.name_in(i)
        got = [str(sym.nz[j]) for j in range(sym.nnz())]
        want = [name] if sym.numel() == 1 else [f"{name}_{j}" for j in range(sym.nnz())]
        assert got == want, f"{law}: input {name!r} is built from the symbols {got}"
