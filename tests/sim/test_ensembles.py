"""Ensembles: basin maps, sweeps, chunked runs (resume after a kill), Dask, critical points, bad input."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.sim.ensembles import critical
from wheelbot_cas.sim.ensembles.basin import BasinSettings, outcome_agreement, run_basin
from wheelbot_cas.sim.ensembles.runner import EnsembleError, dask_client
from wheelbot_cas.sim.ensembles.sweep import (
    SweepSettings,
    check_sweep,
    pareto_front,
    parse_param,
    run_sweep,
    sweep_points,
)
from wheelbot_cas.sim.problem import build_problem

FIG12 = "fig12-two-obstacles"
SMALL = BasinSettings(nx=7, ny=6, headings=2, dt=0.25, chunk_size=16)


@pytest.fixture(scope="module")
def fig12():
    return load_scenario(FIG12)


@pytest.fixture(scope="module")
def small_basin(fig12):
    return run_basin(fig12, SMALL)


def test_basin_outcomes_and_shapes(fig12, small_basin):
    r = small_basin
    assert r.status.shape == (2, 6, 7) and r.t_reach.shape == r.status.shape
    fr = r.fractions()
    assert set(fr) == {"reached", "stalled", "collision", "timeout", "non-finite"}
    assert sum(fr.values()) == pytest.approx(1.0)
    assert fr["reached"] > 0.8
    reached = r.status == 1
    assert np.all(np.isfinite(r.t_reach[reached])) and np.all(np.isnan(r.t_reach[~reached]))
    # starts within chi_b of an obstacle: collisions at t = 0
    X, Y = np.meshgrid(r.x, r.y)
    inside = np.zeros(X.shape, bool)
    for o in fig12.obstacles:
        inside |= np.hypot(X - o.x, Y - o.y) <= fig12.field.chi_b
    assert np.all(r.status[:, inside] == 2)
    assert np.all(r.worst()[inside] == 2)


def test_chunking_does_not_change_results(fig12, small_basin):
    one = run_basin(fig12, dataclasses.replace(SMALL, chunk_size=1000), threads=1)
    assert small_basin.run.chunks > 1 and one.run.chunks == 1
    for k in ("status", "t_reach", "min_clearance", "steps"):
        np.testing.assert_array_equal(getattr(one, k), getattr(small_basin, k))


class _Stop(Exception):
    pass


def test_interrupted_run_resumes_from_the_store(fig12, small_basin, tmp_path):
    def stop_after_two(i, seen=[]):  # noqa: B006 - a counter
        seen.append(i)
        if len(seen) == 2:
            raise _Stop

    with pytest.raises(_Stop):
        run_basin(fig12, SMALL, store=tmp_path, on_chunk=stop_after_two)
    (key_dir,) = tmp_path.iterdir()
    manifest = json.loads((key_dir / "manifest.json").read_text())
    assert len(manifest["done"]) == 2 and manifest["chunks"] == small_basin.run.chunks
    # the manifest says what it is a store of: its key (the folder's name) and the settings hashed into it
    assert sorted(manifest) == ["chunks", "done", "key", "settings"] and manifest["key"] == key_dir.name
    assert manifest["settings"] and isinstance(manifest["settings"], dict)
    again = run_basin(fig12, SMALL, store=tmp_path)
    assert again.run.chunks_reused == 2
    np.testing.assert_array_equal(again.status, small_basin.status)
    np.testing.assert_array_equal(again.t_reach, small_basin.t_reach)
    # other settings: another key, nothing reused
    other = run_basin(fig12, dataclasses.replace(SMALL, headings=1), store=tmp_path)
    assert other.run.chunks_reused == 0 and len(list(tmp_path.iterdir())) == 2


_KILL_SCRIPT = """
import sys
from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.reporting.basin import write_basin
from wheelbot_cas.sim.ensembles.basin import BasinSettings
s = load_scenario("fig12-two-obstacles")
write_basin(s, BasinSettings(nx=24, ny=24, headings=2, dt=0.1, chunk_size=32), sys.argv[1], progress=False, threads=1)
"""


@pytest.mark.slow
def test_killed_run_loses_only_chunks_in_flight(tmp_path):
    killed, fresh = tmp_path / "killed", tmp_path / "fresh"
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(killed)], start_new_session=True)
    deadline = time.time() + 120
    done = []
    while time.time() < deadline and proc.poll() is None:
        ms = list(killed.glob(".*-basin.chunks/*/manifest.json"))
        if ms:
            try:
                done = json.loads(ms[0].read_text())["done"]
            except (ValueError, OSError):
                done = []
            if len(done) >= 3:
                break
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "fig12-two-obstacles-basin.json").exists()
    subprocess.run([sys.executable, "-c", _KILL_SCRIPT, str(killed)], check=True)
    subprocess.run([sys.executable, "-c", _KILL_SCRIPT, str(fresh)], check=True)
    a, b = (np.load(d / "fig12-two-obstacles-basin.npz") for d in (killed, fresh))
    for k in ("status", "t_reach", "min_clearance", "steps"):
        np.testing.assert_array_equal(a[k], b[k])
    summary = json.loads((killed / "fig12-two-obstacles-basin.json").read_text())
    assert summary["timings"]["chunks_reused"] >= len(done) >= 3


def test_dask_local_cluster_matches_local_run(fig12, small_basin, tmp_path):
    pytest.importorskip("distributed")
    client = dask_client("local:2")
    try:
        assert len(client.scheduler_info()["workers"]) == 2
        r = run_basin(fig12, SMALL, client=client, store=tmp_path)
    finally:
        client.close()
        client.cluster.close()
    assert r.run.backend == "dask"
    for k in ("status", "t_reach", "min_clearance", "steps"):
        np.testing.assert_array_equal(getattr(r, k), getattr(small_basin, k))


def test_outcome_agreement_of_a_step_with_itself_is_one(fig12):
    """The convergence check's subgrid (sub × sub of the grid, × headings) run twice at the same step agrees
    everywhere; n counts the subgrid's starts."""
    frac, n, a, b = outcome_agreement(fig12, BasinSettings(nx=9, ny=7, headings=2), dt=0.25, dt_ref=0.25, sub=3)
    assert n == 3 * 3 * 2 == a.size
    assert frac == 1.0
    np.testing.assert_array_equal(a, b)


def test_critical_points_of_fig12(fig12):
    pts = critical.critical_points(build_problem(fig12), (-2, 12, -2, 12))
    kinds = sorted(p.kind for p in pts)
    assert kinds == ["maximum", "maximum", "minimum", "saddle", "saddle"]
    (m,) = [p for p in pts if p.kind == "minimum"]
    assert abs(m.x) < 1e-9 and abs(m.y) < 1e-9
    for p in pts:
        assert p.grad_norm <= 1e-9
        if p.kind == "saddle":  # behind each obstacle, on the diagonal through the target
            assert p.x == pytest.approx(p.y, abs=1e-9) and p.det < 0
            assert min(np.hypot(p.x - o.x, p.y - o.y) for o in fig12.obstacles) < fig12.field.chi_a


def test_critical_points_at_the_same_height_are_kept_apart(fig12):
    """Obstacles mirrored in x (the target at the origin): V is symmetric, its maxima and saddles come in pairs
    at the same y and opposite x; only points close in x *and* y are merged."""
    o = fig12.obstacles
    mirrored = (dataclasses.replace(o[0], x=4.0, y=4.0), dataclasses.replace(o[1], x=-4.0, y=4.0))
    pts = critical.critical_points(build_problem(dataclasses.replace(fig12, obstacles=mirrored)), (-8, 8, -2, 8))
    assert sorted(p.kind for p in pts) == ["maximum", "maximum", "minimum", "saddle", "saddle"]
    for kind in ("maximum", "saddle"):
        a, b = sorted((p for p in pts if p.kind == kind), key=lambda p: p.x)
        assert a.x == pytest.approx(-b.x, abs=1e-9) and a.y == pytest.approx(b.y, abs=1e-9) and b.x > 1


def test_sweep_metrics_pareto_and_constraint(fig12):
    st = SweepSettings(params=(parse_param("K1=1:7:3", "avoidance"), parse_param("Ks=0.5:2:2")), starts=(2, 2, 1),
                       dt=0.25)  # fmt: skip
    r = run_sweep(fig12, st)
    assert r.shape == (3, 2)
    assert np.all((r.metrics["success_rate"] >= 0) & (r.metrics["success_rate"] <= 1))
    (margin,) = r.constraints.values()  # (25): omega_max - K1 u_max = 1 - 0.2 K1
    np.testing.assert_allclose(margin[:, 0], [0.8, 0.2, -0.4])
    assert r.runs["status"].shape == (6, r.starts.shape[0])
    np.testing.assert_array_equal(r.starts[0], fig12.start)


def test_pareto_front_is_the_non_dominated_set():
    t = np.array([1.0, 2.0, 1.0, 3.0, np.nan])
    c = np.array([1.0, 2.0, 0.5, 2.0, 5.0])
    s = np.array([1.0, 1.0, 1.0, 0.5, 0.0])
    assert pareto_front(t, c, s).tolist() == [0, 1, 3]


@pytest.mark.slow
def test_coarse_step_gives_the_outcomes_of_dt_001(fig12):
    """The step of the 256 × 256 × 4 target: outcome identical to dt = 0.01 on >= 99.5 % of a 32 × 32 subgrid."""
    frac, n, _, _ = outcome_agreement(fig12, BasinSettings(nx=256, ny=256, headings=4), dt=0.2, dt_ref=0.01, sub=32)
    assert n == 32 * 32 * 4
    assert frac >= 0.995


# ---------------------------------------------------------------------------
# bad input: a clear message naming the option, before any work
@pytest.mark.parametrize(
    ("settings", "option", "text"),
    [
        (BasinSettings(nx=0), "--grid", ">= 1"),
        (BasinSettings(ny=-3), "--grid", ">= 1"),
        (BasinSettings(nx=10**6, ny=10**6), "--grid", "GiB of memory"),
        (BasinSettings(headings=0), "--headings", ">= 1"),
        (BasinSettings(extent=(5.0, 1.0, 0.0, 1.0)), "--extent", "reversed"),
        (BasinSettings(extent=(1.0, 1.0, 0.0, 1.0)), "--extent", "XMIN < XMAX"),
        (BasinSettings(dt=0.0), "--dt", "must be in"),
        (BasinSettings(extent=(0.0, 1.0, float("nan"), 1.0)), "--extent", "four finite numbers"),
        (BasinSettings(extent=(0.0, 1.0, 0.0)), "--extent", "four finite numbers"),
        (BasinSettings(stall_radius=-0.01), "--stall", "radius must be >= 0"),
        (BasinSettings(stall_radius=float("inf")), "--stall", "radius must be >= 0"),
        (BasinSettings(stall_time=0.0), "--stall", "time must be > 0"),
    ],
)
def test_bad_basin_settings(fig12, settings, option, text, tmp_path):
    with pytest.raises(EnsembleError, match=text) as err:
        run_basin(fig12, settings, store=tmp_path)
    assert err.value.key == option
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("text", "msg"),
    [
        ("foo=1:2:3", "unknown parameter 'foo'"),
        ("Kp=1:2:3", "law 'avoidance' has no parameter 'Kp'"),
        ("K1=2:1:3", "reversed"),
        ("K1=1:1:3", "empty"),
        ("K1=1:2:0", "empty"),
        ("K1=1:2", "NAME=LO:HI:N"),
        ("K1=a:2:3", "numbers"),
        ("n=1.5:3:2", "integers"),
    ],
)
def test_bad_param(text, msg):
    with pytest.raises(EnsembleError, match=msg) as err:
        parse_param(text, "avoidance")
    assert err.value.key == "--param"


def test_sweep_point_that_is_no_scenario(fig12):
    st = SweepSettings(params=(parse_param("chi_b=1:3:2"),))  # chi_b = 3 > chi_a = 2
    with pytest.raises(EnsembleError, match="chi_b = 3 is not a valid scenario") as err:
        run_sweep(fig12, st)
    assert err.value.key == "--param"


def test_a_sweep_parameter_given_twice_is_rejected(fig12):
    st = SweepSettings(params=(parse_param("K1=1:2:2", "avoidance"), parse_param("K1=3:4:2", "avoidance")))
    with pytest.raises(EnsembleError, match="'K1' is given twice") as err:
        run_sweep(fig12, st)
    assert err.value.key == "--param"


@pytest.mark.parametrize(
    ("settings", "option", "text"),
    [
        (SweepSettings(params=()), "--param", "at least one"),
        (SweepSettings(params=(parse_param("Kp=1:2:2"),)), "--param", "law 'avoidance' has no parameter 'Kp'"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), starts=(5, 5)), "--starts", "NX NY K"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), starts=(5, 0, 2)), "--starts", "integers >= 1"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), starts=(5, True, 2)), "--starts", "integers >= 1"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), starts=(5, 2.0, 2)), "--starts", "integers >= 1"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), chunk_size=0), "--chunk", "integer >= 1"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), chunk_size=True), "--chunk", "integer >= 1"),
        (SweepSettings(params=(parse_param("K1=1:2:2"),), chunk_size=2.5), "--chunk", "integer >= 1"),
    ],
)
def test_bad_sweep_settings(fig12, settings, option, text):
    """Each sweep setting's own check, naming its option (a bool is no integer here, as for --grid)."""
    with pytest.raises(EnsembleError, match=text) as err:
        check_sweep(fig12, settings)
    assert err.value.key == option


def test_sweep_settings_at_their_edges_are_accepted(fig12):
    """The smallest valid starts and chunk size pass the check (it returns the scenario at the sweep's step)."""
    s = check_sweep(fig12, SweepSettings(params=(parse_param("K1=1:2:2"),), starts=(1, 1, 1), chunk_size=1))
    assert s.law == fig12.law


def test_sweep_points_put_each_value_where_it_belongs(fig12):
    """A gain, a robot limit, a field key and an obstacle key each land in their own table; the rest is the base."""
    params = tuple(parse_param(t, "avoidance") for t in ("K1=1:2:2", "u_max=0.1:0.3:2", "chi_a=2.5:3:2", "beta=2:4:2"))
    points, scenarios = sweep_points(fig12, params)
    assert len(points) == len(scenarios) == 16
    for v, s in zip(points, scenarios, strict=True):
        assert s.gains == {**fig12.gains, "K1": v["K1"]}
        assert s.robot == dataclasses.replace(fig12.robot, u_max=v["u_max"])
        assert s.field == dataclasses.replace(fig12.field, chi_a=v["chi_a"], beta=v["beta"])
        assert [o.beta for o in s.obstacles] == [v["beta"]] * len(fig12.obstacles)
    assert points[0] == {"K1": 1.0, "u_max": 0.1, "chi_a": 2.5, "beta": 2.0}
    assert points[-1] == {"K1": 2.0, "u_max": 0.3, "chi_a": 3.0, "beta": 4.0}


def test_unreachable_scheduler():
    pytest.importorskip("distributed")
    with pytest.raises(EnsembleError, match="cannot reach a dask scheduler") as err:
        dask_client("tcp://127.0.0.1:9", timeout=1.0)
    assert err.value.key == "--dask"
    with pytest.raises(EnsembleError, match="local:N"):
        dask_client("local:zero")


def test_dask_missing_says_how_to_install(without_dask):
    with pytest.raises(EnsembleError, match=r"pip install .*cluster") as err:
        dask_client("local:2")
    assert err.value.key == "--dask"


def test_no_store_written_for_bad_input(fig12, tmp_path):
    with pytest.raises(EnsembleError):
        run_basin(fig12, BasinSettings(nx=0), store=tmp_path / "store")
    assert not (tmp_path / "store").exists()


def test_point_metrics_at_hand_computed_values():
    # two sweep points (u_max 0.5 / ω_max 2, u_max 1 / ω_max 1), three runs each; status 1 = reached
    from types import SimpleNamespace

    from wheelbot_cas.sim.ensembles.sweep import _point_metrics

    robots = [
        SimpleNamespace(robot=SimpleNamespace(u_max=0.5, omega_max=2.0)),
        SimpleNamespace(robot=SimpleNamespace(u_max=1.0, omega_max=1.0)),
    ]
    runs = {
        "status": np.array([[1, 1, 0], [0, 0, 0]]),
        "t_reach": np.array([[4.0, 6.0, np.nan], [np.nan] * 3]),
        "min_clearance": np.array([[0.3, np.inf, 0.2], [np.inf] * 3]),
        # point 0: run 0 exactly at u_max (not saturated: the limit itself is allowed), run 1 above it
        "max_abs_u": np.array([[0.5, 0.75, 0.25], [0.5, 0.5, 0.5]]),
        "max_abs_omega": np.array([[1.0, 1.0, 1.0], [1.0, 0.5, 1.5]]),
    }
    out = _point_metrics(runs, robots, (2, 1))
    assert all(v.shape == (2, 1) for v in out.values())
    assert out["success_rate"].ravel().tolist() == [2 / 3, 0.0]
    assert out["t_reach_median"][0, 0] == 5.0 and out["t_reach_worst"][0, 0] == 6.0
    assert np.isnan(out["t_reach_median"][1, 0]) and np.isnan(out["t_reach_worst"][1, 0])
    assert out["min_clearance"][0, 0] == 0.2 and np.isnan(out["min_clearance"][1, 0])  # no finite clearance
    assert out["sat_u_peak"].ravel().tolist() == [1.5, 0.5]  # 0.75 / 0.5, 0.5 / 1
    assert out["sat_omega_peak"].ravel().tolist() == [0.5, 1.5]  # 1 / 2, 1.5 / 1
    assert out["sat_runs_fraction"].ravel().tolist() == [1 / 3, 1 / 3]  # run 1 (u); run 2 (ω)


def test_sweep_store_is_written_and_reused(fig12, tmp_path):
    """run_sweep(store=...) keeps its chunks in the store: the store gets one key folder whose manifest has
    every chunk done, and the same sweep again (from the store) has the same outcomes; its timings count the
    chunks simulated and reused."""
    st = SweepSettings(params=(parse_param("K1=1:7:2", "avoidance"),), starts=(2, 1, 1), dt=0.25)
    first = run_sweep(fig12, st, store=tmp_path)
    (key_dir,) = tmp_path.iterdir()
    manifest = json.loads((key_dir / "manifest.json").read_text())
    assert len(manifest["done"]) == manifest["chunks"] >= 1
    again = run_sweep(fig12, st, store=tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == [key_dir.name]
    np.testing.assert_array_equal(again.runs["status"], first.runs["status"])
    # the timings say where the runs came from: every chunk simulated first, every chunk read back again
    assert first.timings["chunks"] == again.timings["chunks"] == manifest["chunks"]
    assert first.timings["chunks_reused"] == 0
    assert again.timings["chunks_reused"] == manifest["chunks"]
    assert again.timings["steps_total"] == int(np.sum(first.runs["steps"])) > 0
