"""Edges of the ensemble commands the sim tests did not reach (issue 17 item 5, session-8 mutation survivors).

Survivors of the session-8 mutation sample: ``run_sweep`` returning ``outcome_fractions = None`` (no sim test
read them; reporting/sweep.py writes them to the CSV and JSON), ``check_simd``'s message for a machine
without AVX2 (this machine has it, so no test reached the refusal), ``parse_param``'s refusal of non-finite
bounds naming no option (tests/sim/test_ensembles.py's bad ranges have no non-finite one), and ``--dask local``'s
worker count where ``os.cpu_count()`` is None; a critical point's determinant (its kind was right on fig12 with a
wrong determinant), a sweep of a Function law (MPC) refused with a message instead of a TypeError, and the
stall exit's default time 4/(K₁·u_max) (README: "for 4/(K₁·u_max) s, at most 100 s"), and a plant block of a
SIMD single-precision ensemble run on the scalar driver in double; a TCP address that accepts a connection but
is no dask scheduler refused as ``--dask``; a basin's chunk count in its timings; per-run obstacles given as
integers simulate as the same doubles.
"""

import dataclasses
import math
import socket
import tomllib

import numpy as np
import pytest

from wheelbot_cas.config.scenario import load_scenario, parse_scenario, resolve_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.ensembles import critical, runner
from wheelbot_cas.sim.ensembles.basin import OUTCOMES, BasinSettings, run_basin, stall_settings
from wheelbot_cas.sim.ensembles.runner import EnsembleError, check_simd
from wheelbot_cas.sim.ensembles.sweep import SweepSettings, check_sweep, parse_param, run_sweep
from wheelbot_cas.sim.problem import build_problem


@pytest.fixture(scope="module")
def fig12():
    return load_scenario("fig12-two-obstacles")


def test_sweep_outcome_fractions_count_each_points_runs(fig12):
    """Per outcome, per point: the fraction of that point's starts that ended with the outcome's status code."""
    st = SweepSettings(params=(parse_param("K1=1:7:3", "avoidance"), parse_param("Ks=0.5:2:2")), starts=(2, 2, 1),
                       dt=0.25)  # fmt: skip
    r = run_sweep(fig12, st)
    fr = r.outcome_fractions
    assert set(fr) == set(OUTCOMES.values())
    status = r.runs["status"]  # (points, starts), points in the order of the grid
    n_starts = status.shape[1]
    total = np.zeros(r.shape)
    for code, name in OUTCOMES.items():
        assert fr[name].shape == r.shape
        want = (status == code).sum(axis=1).reshape(r.shape) / n_starts
        np.testing.assert_array_equal(fr[name], want)
        total += fr[name]
    np.testing.assert_allclose(total, 1.0, rtol=0, atol=1e-15)  # every run has exactly one outcome


def test_simd_is_refused_naming_the_missing_instruction_sets(monkeypatch, fig12):
    """No SIMD lanes (``simd_isa()`` is None): ``--simd`` is refused, naming AVX2 / AVX-512 and the way out."""
    monkeypatch.setattr(batch, "simd_isa", lambda: None)
    with pytest.raises(EnsembleError) as err:
        check_simd([fig12], True)
    text = str(err.value)
    assert "--simd" in text and "AVX2" in text and "AVX-512" in text and "run without it" in text
    check_simd([fig12], False)  # without --simd nothing is checked


@pytest.mark.parametrize("text", ["K1=inf:2:3", "K1=1:nan:3", "K1=-inf:inf:2"])
def test_non_finite_sweep_bounds_are_refused_naming_the_option(text):
    """``float()`` parses inf / nan, so the finiteness check must refuse them, as ``--param`` like every bad range."""
    with pytest.raises(EnsembleError, match="finite") as err:
        parse_param(text, "avoidance")
    assert err.value.key == "--param"


def test_dask_local_without_a_known_core_count_starts_one_worker(monkeypatch):
    """``--dask local`` starts one worker per core; where the core count is unknown (``os.cpu_count()`` is None),
    one worker — never more workers than known cores."""
    pytest.importorskip("distributed")
    monkeypatch.setattr(runner.os, "cpu_count", lambda: None)
    assert runner._dask_spec("local") == ("local", 1)
    monkeypatch.setattr(runner.os, "cpu_count", lambda: 3)
    assert runner._dask_spec("local") == ("local", 3)
    assert runner._dask_spec("local:2") == ("local", 2)  # an explicit N is not the core count


def test_critical_points_carry_their_hessians_determinant_and_trace(fig12):
    """det and trace of each critical point are those of ∇²V at the point (the Hessian of the graph's V by
    CasADi's AD, evaluated anew here), and the kind follows the eigenvalues' signs."""
    problem = build_problem(fig12)
    pts = critical.critical_points(problem, (-2, 12, -2, 12))
    assert pts
    gh = critical.gradient_hessian(problem.law)
    for p in pts:
        _, _, H = gh(np.array([p.x, p.y]), problem.param_vector())
        H = np.array(H)
        ev = np.linalg.eigvalsh((H + H.T) / 2)
        assert p.det == pytest.approx(float(np.prod(ev)), rel=1e-9)
        assert p.trace == pytest.approx(float(np.sum(ev)), rel=1e-12)
        want = "saddle" if ev[0] < 0 < ev[1] else "minimum" if ev[0] > 0 else "maximum" if ev[1] < 0 else "degenerate"
        assert p.kind == want


def test_a_sweep_of_a_function_law_is_refused_naming_the_scenario(fig12):
    """The MPC law (a receding-horizon Function law) does not run in the batch engine: an EnsembleError for
    SCENARIO saying so, before any work."""
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        data = tomllib.load(fh)
    data["law"] = "mpc"
    data.pop("gains")
    mpc = parse_scenario(data)
    st = SweepSettings(params=(parse_param("u_max=0.1:0.2:2"),), starts=(1, 1, 1))
    with pytest.raises(EnsembleError, match="batch engine") as err:
        check_sweep(mpc, st)
    assert err.value.key == "SCENARIO" and "'mpc'" in str(err.value)


@pytest.mark.parametrize(
    ("name", "t_final"),
    [
        ("fig07-positioning", None),  # K₁ u_max = 4 · 0.05 = 0.2: 4/0.2 = 20 s
        ("fig12-two-obstacles", None),  # K₁ u_max = 0.1 · 0.2 = 0.02: 4/0.02 = 200 s, capped at 100 s
        ("fig07-positioning", 10.0),  # the run itself is shorter: the run's t_final
    ],
)
def test_stall_time_is_four_time_constants_capped(name, t_final):
    """The stall exit's default (radius, time, distance): time = min(4/(K₁ u_max), 100 s, t_final), and the
    distance is 1.05·radius/(1 − e^{−K₁ u_max · time}) (a robot converging at that rate is never stalled)."""
    s = load_scenario(name)
    if t_final is not None:
        s = dataclasses.replace(s, sim=dataclasses.replace(s.sim, t_final=t_final))
    c = s.gains["K1"] * s.robot.u_max
    radius, t, d = stall_settings(s)
    assert radius == 0.01
    assert t == pytest.approx(min(4.0 / c, 100.0, s.sim.t_final), rel=1e-15)
    assert d * (1.0 - math.exp(-c * t)) == pytest.approx(1.05 * radius, rel=1e-12)


def test_a_plant_block_of_a_simd_single_ensemble_runs_scalar_in_double(fig12):
    """The SIMD driver has no plant: make_chunks gives a block with a [plant] the scalar driver (simd False) and
    so double precision, while the ideal block keeps the lanes and their precision (no SIMD hardware needed:
    only the chunk records are built)."""
    with open(resolve_scenario("fig12-two-obstacles"), "rb") as fh:
        data = tomllib.load(fh)
    data["plant"] = {"tau": 0.1}
    plant = parse_scenario(data)
    assert not plant.plant.ideal and fig12.plant.ideal
    starts = np.array([[9.0, 9.0, 0.0], [8.0, 9.0, 0.5], [9.0, 8.0, 1.0]])
    blocks = [runner.Block(fig12, starts), runner.Block(plant, starts)]
    chunks = runner.make_chunks(blocks, 2, None, simd="avx2", precision="single")
    assert [(c.block, c.simd, c.precision) for c in chunks] == [
        (0, "avx2", "single"), (0, "avx2", "single"), (1, False, "double"), (1, False, "double")
    ]  # fmt: skip


def test_a_tcp_address_that_is_no_scheduler_is_refused_naming_the_option(monkeypatch):
    """A listening socket passes the TCP pre-check; when the client then cannot connect (crafted: the client
    raises the TimeoutError distributed raises when no scheduler answers) the error is an EnsembleError for
    ``--dask`` naming the address, not a bare exception."""
    distributed = pytest.importorskip("distributed")

    def no_scheduler(address, timeout):
        raise TimeoutError(f"no scheduler answered at {address} within {timeout}")

    monkeypatch.setattr(distributed, "Client", no_scheduler)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as srv:
        srv.bind(("127.0.0.1", 0))
        srv.listen(4)
        spec = f"127.0.0.1:{srv.getsockname()[1]}"
        with pytest.raises(EnsembleError, match="cannot reach a dask scheduler") as err:
            runner.dask_client(spec, timeout=0.5)
    assert err.value.key == "--dask" and spec in str(err.value)


def test_basin_timings_count_its_chunks(fig12):
    """7 × 6 starts × 2 headings = 84 runs in chunks of 16: 6 chunks, none reused without a store."""
    r = run_basin(fig12, BasinSettings(nx=7, ny=6, headings=2, dt=0.25, chunk_size=16))
    assert r.timings["chunks"] == math.ceil(7 * 6 * 2 / 16) and r.timings["chunks_reused"] == 0


def test_integer_per_run_obstacles_are_the_same_doubles(fig12):
    """``obstacles=`` (M, n_obs, 2) given as an integer array (fig12's centres (3, 3), (8, 8) are integers) runs
    exactly as the same positions given as floats."""
    s = dataclasses.replace(fig12, sim=dataclasses.replace(fig12.sim, t_final=20.0))
    starts = np.array([[10.0, 10.0, 0.0], [9.0, 6.0, 1.0], [2.0, 9.0, -1.0]])
    ints = np.array([[[3, 3], [8, 8]]] * len(starts))
    assert ints.dtype.kind == "i"
    a = batch.simulate_batch(s, starts, obstacles=ints)
    b = batch.simulate_batch(s, starts, obstacles=ints.astype(float))
    np.testing.assert_array_equal(a.status, b.status)
    np.testing.assert_array_equal(a.final, b.final)
    assert set(a.metrics) == set(b.metrics)
    for k in a.metrics:
        np.testing.assert_array_equal(a.metrics[k], b.metrics[k])
