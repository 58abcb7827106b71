"""wheelbot_cas.simulation: backend checks made before any work (the C backend's obstacle limit)."""

from __future__ import annotations

import dataclasses

import pytest

from wheelbot_cas import simulation
from wheelbot_cas.cli import main
from wheelbot_cas.config.scenario import Obstacle, ScenarioError, load_scenario, resolve_scenario


def _far_obstacles(m: int) -> tuple[Obstacle, ...]:
    """``m`` obstacles on a row far from the Fig. 12 path (valid, and never near the robot)."""
    return tuple(Obstacle(x=30.0 + 3.0 * i, y=-30.0) for i in range(m))


def _scenario_file(tmp_path, m: int):
    text = resolve_scenario("fig12-two-obstacles").read_text()
    head = text.split("[[obstacles]]")[0]
    tail = "[sim]" + text.split("[sim]")[1]
    obstacles = "".join(f"[[obstacles]]\nx = {o.x}\ny = {o.y}\n\n" for o in _far_obstacles(m))
    path = tmp_path / f"many-{m}.toml"
    path.write_text(head + obstacles + tail)
    return path


def test_c_backend_refuses_more_obstacles_than_its_limit_before_any_work(tmp_path, capsys):
    m = simulation.MAX_C_OBSTACLES + 1
    out = tmp_path / "out"
    code = main(["simulate", str(_scenario_file(tmp_path, m)), "--backend", "c", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert f"at most {simulation.MAX_C_OBSTACLES} obstacles" in err and f"has {m}" in err
    assert "square of the obstacle count" in err and "many-" in err  # the reason, and the file
    assert "compiling" not in err and not out.exists()


def test_c_backend_limit_is_inclusive_and_the_vm_has_none():
    sc = load_scenario("fig12-two-obstacles")
    at = dataclasses.replace(sc, obstacles=_far_obstacles(simulation.MAX_C_OBSTACLES))
    simulation.check_backend(at, "c")  # the limit itself is allowed
    over = dataclasses.replace(sc, obstacles=_far_obstacles(simulation.MAX_C_OBSTACLES + 1))
    simulation.check_backend(over, "vm")
    with pytest.raises(ScenarioError, match=r"\[--backend\]"):
        simulation.check_backend(over, "c")
    with pytest.raises(ScenarioError, match=r"\[--backend\]"):
        simulation.simulate(over, backend="c")
