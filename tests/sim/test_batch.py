"""The C batch integrator: backend "c" equals the vm backend; batch metrics, early exit, errors."""

import ctypes
import dataclasses

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.config.scenario import Sim, bundled_scenarios, load_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.sim.result import SimulationError
from wheelbot_cas.sim.simulate import BACKENDS
from wheelbot_cas.simulation import simulate
from wheelbot_cas.tape.vector_c import TARGETS, available_isas, lean_step


def _short(name, t_final):
    s = load_scenario(name)
    return dataclasses.replace(s, sim=Sim(t_final, s.sim.dt, s.sim.tol))


def test_c_is_a_backend():
    assert "c" in BACKENDS


@pytest.mark.parametrize(
    ("name", "t_final"),
    [("fig12-two-obstacles", 400.0), ("fig07-positioning", 120.0), ("fig13-apf", 50.0), ("extra-siegwart", 30.0)],
)
def test_backend_c_equals_vm(name, t_final):
    s = _short(name, t_final)
    a, b = simulate(s, backend="vm"), simulate(s, backend="c")
    # bit for bit, as the README promises: the same tape, the same IEEE operations, the same scalar libm
    for k in ("x", "y", "psi", "u", "omega", "z"):
        np.testing.assert_array_equal(getattr(b.trajectory, k), getattr(a.trajectory, k), err_msg=k)
    assert a.metrics == b.metrics


def test_batch_metrics_equal_the_single_run_metrics():
    s = _short("fig12-two-obstacles", 400.0)
    ref = simulate(s, backend="vm").metrics
    starts = np.array([s.start, (9.0, 11.0, 1.0)])
    r = batch.simulate_batch(s, starts, early_exit=False, threads=2, simd=False)
    assert r.status[0] == 0 and r.metrics["steps"][0] == s.sim.steps
    # the batch driver's scalar path (simd=False) is the same arithmetic as the vm: states bit for bit;
    # its metrics accumulate in C (a sum of hypot for the path length), so they agree to rounding
    for k in ("t_reach", "final_distance", "min_clearance", "max_abs_u", "max_abs_omega", "path_length"):
        assert r.metrics[k][0] == pytest.approx(ref[k], rel=1e-12), k
    assert bool(r.metrics["reached"][0]) == ref["reached"]
    other = simulate(dataclasses.replace(s, start=(9.0, 11.0, 1.0)), backend="vm")
    np.testing.assert_array_equal(
        r.final[1, :3], [other.trajectory.x[-1], other.trajectory.y[-1], other.trajectory.psi[-1]]
    )


def test_early_exit_stops_at_the_first_sample_within_tol():
    s = _short("fig07-positioning", 120.0)
    ref = simulate(s, backend="vm")
    r = batch.simulate_batch(s, np.array([s.start]), stride=1)
    k = round(ref.metrics["t_reach"] / s.sim.dt)
    assert r.status[0] == 1 and r.metrics["steps"][0] == k
    assert r.metrics["t_reach"][0] == pytest.approx(ref.metrics["t_reach"])
    np.testing.assert_allclose(r.trajectory[: k + 1, 0, 0], ref.trajectory.x[: k + 1], atol=1e-9)
    assert np.all(np.isnan(r.trajectory[k + 1 :]))
    np.testing.assert_allclose(
        r.final[0, :3], [ref.trajectory.x[k], ref.trajectory.y[k], ref.trajectory.psi[k]], atol=1e-9
    )


def test_collision_exit_and_stride():
    s = _short("fig12-two-obstacles", 100.0)
    # aim straight at the obstacle at (8, 8) from (8, 12): with a collision radius of 3 m it exits early
    r = batch.simulate_batch(s, np.array([(8.0, 12.0, -np.pi / 2), s.start]), collision_radius=3.0, stride=100)
    assert list(r.status) == [2, 2]
    assert np.all(r.metrics["min_clearance"] <= 3.0)
    assert r.trajectory.shape == (s.sim.steps // 100 + 1, 3, 2)
    np.testing.assert_array_equal(r.trajectory[0, :, 1], s.start)


def test_many_starts_threads_agree():
    s = _short("fig12-two-obstacles", 60.0)
    rng = np.random.default_rng(0)
    starts = np.column_stack([rng.uniform(6, 12, 64), rng.uniform(6, 12, 64), rng.uniform(-3, 3, 64)])
    one = batch.simulate_batch(s, starts, threads=1)
    two = batch.simulate_batch(s, starts, threads=2)
    np.testing.assert_array_equal(one.final, two.final)
    for k in one.metrics:
        np.testing.assert_array_equal(one.metrics[k], two.metrics[k])


def test_non_finite_state_raises_like_vm():
    """An unstable discretisation (huge gains, dt = 1 s) overflows; a NaN start is refused by Scenario."""
    s = load_scenario("extra-siegwart")
    bad = dataclasses.replace(s, gains={**s.gains, "k_rho": 50.0, "k_alpha": 60.0}, sim=Sim(5000.0, 1.0, s.sim.tol))
    with pytest.raises(SimulationError) as vm_err:
        simulate(bad, backend="vm")
    with pytest.raises(SimulationError) as c_err:
        simulate(bad, backend="c")
    assert str(c_err.value) == str(vm_err.value)
    r = batch.simulate_batch(bad, np.array([bad.start]))
    assert r.status[0] == 3


def test_bad_starts_shape():
    with pytest.raises(ValueError, match="starts must have shape"):
        batch.simulate_batch(load_scenario("fig07-positioning"), np.zeros((2, 7)))


def test_cli_simulate_backend_c(tmp_path, capsys):
    assert main(["simulate", "fig07-positioning", "--out", str(tmp_path), "--backend", "c"]) == 0
    assert "reached" in capsys.readouterr().out


def test_cli_backend_c_without_compiler_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WHEELBOT_CAS_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", "no-such-compiler-wheelbot")
    batch.batch_library.cache_clear()
    try:
        assert main(["simulate", "fig07-positioning", "--out", str(tmp_path / "o"), "--backend", "c"]) == 2
    finally:
        batch.batch_library.cache_clear()
    assert "no C compiler found" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_skipping_far_obstacles_changes_nothing():
    """Law (22): steps with only the obstacles within chi_a + dt*u_max equal the steps with all of them."""
    s = _short("fig12-two-obstacles", 150.0)
    rng = np.random.default_rng(1)
    starts = np.column_stack([rng.uniform(0, 12, 32), rng.uniform(0, 12, 32), rng.uniform(-3, 3, 32)])
    starts[0] = (3.0, 5.5, 0.0)  # starts just outside chi_a of (3, 3) and drives past it
    fast = batch.simulate_batch(s, starts, skip_far_obstacles=True, stride=10)
    full = batch.simulate_batch(s, starts, skip_far_obstacles=False, stride=10)
    p = build_problem(s)
    assert (
        batch.batch_library(p.law, skip=True, spec=p.spec, n=s.field.n).build.key
        != batch.batch_library(p.law, skip=False, spec=p.spec, n=s.field.n).build.key
    )
    np.testing.assert_array_equal(fast.trajectory, full.trajectory)
    for k in fast.metrics:
        np.testing.assert_array_equal(fast.metrics[k], full.metrics[k])
    assert np.nanmin(fast.metrics["min_clearance"]) < s.field.chi_a  # some trajectories do come near


def test_skip_far_obstacles_reaches_the_library_choice(monkeypatch):
    """The comparison above is not skip against skip: ``skip_far_obstacles`` picks the library it runs."""
    s = _short("fig12-two-obstacles", 5.0)
    seen, real = [], batch.batch_library

    def spy(*args, **kw):
        seen.append(kw["skip"])
        return real(*args, **kw)

    monkeypatch.setattr(batch, "batch_library", spy)
    for flag in (True, False):
        batch.simulate_batch(s, np.array([[3.0, 5.5, 0.0]]), skip_far_obstacles=flag)
    assert seen == [True, False]


def test_per_run_noise_seeds_equal_to_the_plants_give_the_shared_noise_runs():
    """A noisy plant in the batch engine: the shared noise rows (N + 1, 3) and per-run rows (M, N + 1, 3) drawn
    from the plant's own seed give bit-identical runs; another seed gives other runs."""
    from wheelbot_cas.config.plant import PlantSettings

    s = _short("fig07-positioning", 2.0)
    s = dataclasses.replace(s, plant=PlantSettings(sigma_x=0.05, sigma_psi=0.01, seed=3))
    starts = np.array([[1.0, 2.0, 0.3], [-1.0, 0.5, 1.0]])
    shared = batch.simulate_batch(s, starts, stride=1)
    same = batch.simulate_batch(s, starts, stride=1, noise_seeds=[3, 3])
    other = batch.simulate_batch(s, starts, stride=1, noise_seeds=[4, 4])
    np.testing.assert_array_equal(same.trajectory, shared.trajectory)
    assert not np.array_equal(other.trajectory, shared.trajectory)


def test_batch_sources_skip_far_obstacles_by_default():
    """batch_sources' default is the skipping step of law (22), as simulate_batch's."""
    p = build_problem(load_scenario("fig12-two-obstacles"))
    default = batch.batch_sources(p.law, spec=p.spec, n=p.scenario.field.n)
    assert default == batch.batch_sources(p.law, True, spec=p.spec, n=p.scenario.field.n)
    assert default != batch.batch_sources(p.law, False, spec=p.spec, n=p.scenario.field.n)


ISAS = available_isas()


@pytest.mark.parametrize("isa", ["avx2", "avx512"])
@pytest.mark.parametrize(
    ("name", "t_final"), [("fig12-two-obstacles", 400.0), ("fig13-apf", 60.0), ("fig07-positioning", 60.0)]
)
def test_simd_lanes_match_the_scalar_path(name, t_final, isa):
    """SIMD (libmvec, lean step) vs scalar, each width this machine runs: same statuses and step
    counts, states and metrics within 1e-9."""
    assert batch.simd_available()  # CI machines are x86-64 with AVX2 and glibc
    if isa not in ISAS:
        pytest.skip(f"this machine has no {isa}")
    s = _short(name, t_final)
    rng = np.random.default_rng(2)
    c = np.array(s.start)
    M = 11  # not a multiple of the 4 or 8 lanes
    starts = np.column_stack([c[0] + rng.uniform(-1, 1, M), c[1] + rng.uniform(-1, 1, M), rng.uniform(-3, 3, M)])
    a = batch.simulate_batch(s, starts, simd=False, stride=50)
    b = batch.simulate_batch(s, starts, simd=isa, stride=50)
    np.testing.assert_array_equal(a.status, b.status)
    np.testing.assert_array_equal(a.metrics["steps"], b.metrics["steps"])
    np.testing.assert_allclose(b.final, a.final, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.trajectory, a.trajectory, rtol=0, atol=1e-9)
    for k in ("t_reach", "final_distance", "min_clearance", "max_abs_u", "max_abs_omega", "path_length"):
        np.testing.assert_allclose(b.metrics[k], a.metrics[k], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("simd", [False, "avx2"])
def test_wb_batch_run_is_one_wrapper_of_the_ex_entry_in_both_drivers(simd):
    """Both drivers carry the one ``BATCH_RUN_C`` text, and calling it gives ``wb_batch_run_ex``'s run."""
    if simd and simd not in ISAS:
        pytest.skip(f"this machine has no {simd}")
    s = _short("fig12-two-obstacles", 20.0)
    p = build_problem(s)
    tg = TARGETS[simd, "double"] if simd else False
    src = batch.batch_sources(p.law, simd=tg, spec=p.spec, n=s.field.n)["wb_batch.c"]
    assert src.count(batch.BATCH_RUN_C) == 1 and src.count("int wb_batch_run(") == 1
    starts = np.array([s.start, (9.0, 11.0, 1.0), (11.0, 9.0, -2.0)])
    ref = batch.simulate_batch(s, starts, early_exit=False, threads=1, simd=simd)
    lib = batch.batch_library(p.law, simd=tg, spec=p.spec, n=s.field.n)
    M, N = starts.shape[0], s.sim.steps
    X = np.zeros((lib.nx, M))
    X[:3] = starts.T
    P = np.ascontiguousarray(p.param_vector(), dtype=float)
    obs = np.array([[o.x, o.y] for o in s.obstacles], dtype=float).ravel()
    ints = [np.zeros(M, np.int32) for _ in range(2)]
    dbls = [np.zeros(M) for _ in range(6)]

    def ptr(a):
        return a.ctypes.data_as(ctypes.c_void_p)

    rc = lib.lib.wb_batch_run(
        M, N, s.sim.dt, ptr(P), 0, ptr(X), s.sim.tol, s.target[0], s.target[1], obs.size // 2, ptr(obs),
        -np.inf, 0, 1, None, 0, *(ptr(a) for a in ints), *(ptr(a) for a in dbls), 1,
    )  # fmt: skip
    assert rc == 0
    np.testing.assert_array_equal(X.T, ref.final)
    np.testing.assert_array_equal(ints[1], ref.metrics["steps"])


@pytest.mark.parametrize("path", bundled_scenarios(), ids=lambda p: p.stem)
def test_backend_c_equals_vm_on_every_bundled_scenario(path):
    s = load_scenario(path)
    s = dataclasses.replace(s, sim=Sim(min(s.sim.t_final, 5.0), s.sim.dt, s.sim.tol))
    a, b = simulate(s, backend="vm"), simulate(s, backend="c")
    for k in ("x", "y", "psi", "z"):
        np.testing.assert_array_equal(getattr(b.trajectory, k), getattr(a.trajectory, k), err_msg=k)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"stride": 2**32}, "stride must be in"),
        ({"stride": -1}, "stride must be in"),
        ({"stride": 1.5}, "stride must be an integer"),
        ({"threads": 2**31}, "threads must be in"),
        ({"threads": 0}, "threads must be in"),
        ({"threads": True}, "threads must be an integer"),
    ],
)
def test_arguments_reaching_c_are_checked_not_truncated(kwargs, match):
    """A Python int is never cut to a C int (stride 2**32 became 0: a division by zero in C)."""
    sc = load_scenario("fig06-start1")
    with pytest.raises(ValueError, match=match):
        batch.simulate_batch(sc, np.array([[-0.4, 0.0, 0.0]]), **kwargs)


def test_starts_shape_and_memory_are_checked_before_c_runs():
    sc = load_scenario("fig06-start1")  # law (9): controller state z, so (M, 3) or (M, 4)
    with pytest.raises(ValueError, match=r"\(M, 3\) or \(M, 4\)"):
        batch.simulate_batch(sc, np.zeros((2, 5)))
    with pytest.raises(ValueError, match="finite"):
        batch.simulate_batch(sc, np.array([[np.nan, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="GiB"):
        batch.simulate_batch(sc, np.zeros((200_000, 3)), stride=1)  # 200 000 x 12 001 samples x 4 doubles


def test_the_widest_simd_width_is_the_default_and_part_of_the_cache_key(monkeypatch):
    assert batch.simd_target().isa == ISAS[0]
    assert batch.simd_target(True, precision="single").lanes == 2 * batch.simd_target().lanes
    assert batch.simd_target(None, per_run=True) is None and batch.simd_target(False) is None
    p = build_problem(_short("fig12-two-obstacles", 1.0))
    keys = {batch.batch_library(p.law, simd=t, spec=p.spec, n=1).build.key for t in TARGETS.values() if t.isa in ISAS}
    assert len(keys) == 2 * len(ISAS)
    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "avx2")
    assert available_isas() == ("avx2",)
    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "off")
    assert available_isas() == () and batch.simd_target() is None
    with pytest.raises(ValueError, match="simd='avx2' needs x86-64 with AVX2"):
        batch.simulate_batch(_short("fig07-positioning", 1.0), np.zeros((1, 3)), simd="avx2")


def test_lean_step_equals_the_step():
    """The wrap rewrite is the same map: the lean step agrees with the graph's step to round-off."""
    s = _short("fig12-two-obstacles", 1.0)
    p = build_problem(s)
    f = batch.step_function(p.spec.function(1, 2))
    g = lean_step(f)
    assert g.n_instructions() < f.n_instructions() + 60  # a few selects for the zero gradient
    count = [sum(F.instruction_id(k) == ca.OP_ATAN2 for k in range(F.n_instructions())) for F in (f, g)]
    assert count == [8, 4]
    rng = np.random.default_rng(0)
    pv = p.param_vector()
    for x in [*np.column_stack([rng.uniform(0, 12, 300), rng.uniform(0, 12, 300), rng.uniform(-4, 4, 300)]),
              np.array([0.0, 0.0, 1.0])]:  # fmt: skip  # the target: zero gradient
        for a, b in zip(f(x, pv, 0.01), g(x, pv, 0.01), strict=True):
            np.testing.assert_allclose(np.array(b), np.array(a), rtol=1e-13, atol=1e-13)


def test_single_precision_outcomes_equal_double_on_a_grid():
    """precision='single': the status (reached / collision / ran all steps) of >= 99.9 % of a grid of
    starts equals double's; the differing starts are reported."""
    s = _short("fig12-two-obstacles", 300.0)  # reaching takes ~190 s
    g = np.linspace(0.5, 11.5, 16)
    xx, yy, pp = np.meshgrid(g, g, np.linspace(-np.pi, np.pi, 6, endpoint=False), indexing="ij")
    starts = np.column_stack([xx.ravel(), yy.ravel(), pp.ravel()])
    d = batch.simulate_batch(s, starts, collision_radius=0.5)
    f = batch.simulate_batch(s, starts, collision_radius=0.5, precision="single")
    assert set(d.status) >= {1, 2}  # both outcomes occur on the grid
    differ = np.flatnonzero(d.status != f.status)
    print(f"single vs double: {differ.size} of {len(starts)} starts differ: {starts[differ].tolist()}")
    assert differ.size <= 0.001 * len(starts)
    ok = d.status == f.status
    np.testing.assert_allclose(f.final[ok & (d.status == 1), :2], d.final[ok & (d.status == 1), :2], atol=1e-3)


def test_single_precision_runs_in_float32_and_double_does_not():
    """precision='single' runs the SIMD driver's float lanes: every final state is a float32 number (its
    double is exact), and differs from the double run's; the double run's states are not all float32
    numbers (a single-precision request run on the double target, or the reverse, fails this)."""
    s = _short("fig12-two-obstacles", 30.0)
    starts = np.array([[1.0, 1.0, 0.3], [2.0, 9.0, -1.0], [10.0, 1.0, 2.0]])
    d = batch.simulate_batch(s, starts)
    f = batch.simulate_batch(s, starts, precision="single")
    assert np.array_equal(f.final.astype(np.float32).astype(np.float64), f.final)
    assert not np.array_equal(d.final.astype(np.float32).astype(np.float64), d.final)
    assert not np.array_equal(f.final, d.final)
    np.testing.assert_allclose(f.final, d.final, atol=1e-3)  # the same closed loop, in float32


def test_single_precision_needs_the_simd_driver():
    s = _short("fig07-positioning", 1.0)
    with pytest.raises(ValueError, match="precision='single' needs the SIMD driver"):
        batch.simulate_batch(s, np.zeros((1, 3)), simd=False, precision="single")
    with pytest.raises(ValueError, match="precision must be"):
        batch.simulate_batch(s, np.zeros((1, 3)), precision="half")


@pytest.mark.parametrize(
    ("radius", "as_double"), [(3, 3.0), (np.array([3, 3]), np.array([3.0, 3.0])), ([3, 3], [3.0, 3.0])]
)
def test_an_integer_collision_radius_is_the_same_radius_as_a_double(radius, as_double):
    """The radius is a number of metres whatever its Python/numpy type: an int (or int array, or list of ints)
    gives the runs of the same double radius, bit for bit (a seed-4 survivor passed the int64 array to C, which
    reads doubles: every trajectory's exit radius became a denormal)."""
    s = _short("fig12-two-obstacles", 100.0)
    starts = np.array([(8.0, 12.0, -np.pi / 2), s.start])
    want = batch.simulate_batch(s, starts, collision_radius=as_double, stride=100)
    got = batch.simulate_batch(s, starts, collision_radius=radius, stride=100)
    assert list(got.status) == list(want.status) == [2, 2]
    np.testing.assert_array_equal(got.trajectory, want.trajectory)
    for k in want.metrics:
        np.testing.assert_array_equal(got.metrics[k], want.metrics[k])
