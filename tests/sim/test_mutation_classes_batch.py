"""The batch engine's argument checks and result assembly, pinned (issue 17 item 5, session 10).

Classes of behaviour no test pinned before: each refusal's whole message (the name, the bound and the given
value), the accepted edge of each bound next to the refused one (``_c_int``'s closed interval, the memory
limit at exactly the need, a stall radius of 0), the kept samples of ``stride`` (k = 0, stride, 2·stride …,
bit-identical to the VM's states, as the README promises for the scalar driver), the result's dtypes and
shapes, and a plant run's saturation metrics equal to the single run's. Runs of four steps.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import Sim, load_scenario, resolve_scenario
from wheelbot_cas.sim import batch
from wheelbot_cas.sim.problem import build_problem
from wheelbot_cas.sim.simulate import integrate
from wheelbot_cas.simulation import simulate
from wheelbot_cas.tape.vector_c import available_isas

#: the SIMD tests cap this machine's instruction sets to AVX2 (``$WHEELBOT_CAS_SIMD``): they need it
needs_avx2 = pytest.mark.skipif("avx2" not in available_isas(), reason="needs x86-64 with AVX2 and libmvec")


def _short(name="fig06-start1", **kw):
    s = load_scenario(resolve_scenario(name))
    return dataclasses.replace(s, sim=Sim(1.0, 0.25, s.sim.tol), **kw)  # N = 4


def _message(call, *args, **kwargs) -> str:
    with pytest.raises(ValueError) as err:
        call(*args, **kwargs)
    return str(err.value)


def test_c_int_is_a_closed_interval_of_python_integers():
    assert batch._c_int("n", 3, 3, 5) == 3 and batch._c_int("n", 5, 3, 5) == 5
    assert type(batch._c_int("n", np.int64(4), 3, 5)) is int
    assert _message(batch._c_int, "n", 2, 3, 5) == "n must be in [3, 5], got 2"
    assert _message(batch._c_int, "n", 6, 3, 5) == "n must be in [3, 5], got 6"
    assert _message(batch._c_int, "n", True, 0, 5) == "n must be an integer, got True"
    assert _message(batch._c_int, "n", 4.0, 3, 5) == "n must be an integer, got 4.0"
    assert _message(batch._c_int, "n", "4", 3, 5) == "n must be an integer, got '4'"


def test_simulate_batch_argument_messages():
    s = _short()
    one = np.array([s.start])
    assert _message(batch.simulate_batch, s, one, stride=-1) == f"stride must be in [0, {2**31 - 1}], got -1"
    assert _message(batch.simulate_batch, s, one, threads=0) == "threads must be in [1, 1024], got 0"
    assert _message(batch.simulate_batch, s, one, threads=1025) == "threads must be in [1, 1024], got 1025"
    assert (
        _message(batch.simulate_batch, s, one, precision="half") == "precision must be 'double' or 'single', got 'half'"
    )
    msg = "noise_seeds needs a [plant] with noise (sigma_x, sigma_y or sigma_psi > 0)"
    assert _message(batch.simulate_batch, s, one, noise_seeds=[1]) == msg
    for stall in ((0.01,), (0.01, 1.0, 0.1, 0.0), (-0.01, 1.0), (0.01, 0.0), (0.01, -1.0)):
        assert _message(batch.simulate_batch, s, one, stall=stall) == (
            f"stall must be (radius >= 0, time > 0[, distance]), got {stall!r}"
        )
    plant = _short(plant=PlantSettings(saturate=True))
    msg = "a scenario with a [plant] runs on the scalar driver only: use simd=False (or leave it unset)"
    assert _message(batch.simulate_batch, plant, one, simd=True) == msg
    msg = "precision='single' needs the SIMD driver (AVX2 or AVX-512, no [plant])"
    assert _message(batch.simulate_batch, s, one, simd=False, precision="single") == msg
    assert _message(batch.simulate_batch, plant, one, precision="single") == msg
    noisy = _short(plant=PlantSettings(sigma_x=0.01))
    got = _message(batch.simulate_batch, noisy, np.array([s.start] * 2), noise_seeds=[1, 2, 3])
    assert got == "noise_seeds must have shape (M,) = (2,), got (3,)"


@needs_avx2
def test_simd_by_name_is_refused_naming_what_the_machine_runs(monkeypatch):
    s = _short()
    one = np.array([s.start])
    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "avx2")
    assert (
        _message(batch.simulate_batch, s, one, simd="avx512")
        == "simd='avx512': this machine runs avx2 (of avx512, avx2)"
    )
    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "off")
    msg = "simd=True needs x86-64 with AVX2 and glibc's libmvec; use simd=False"
    assert _message(batch.simulate_batch, s, one, simd=True) == msg


def test_stall_radius_zero_and_two_or_three_entries_are_accepted():
    s = _short()
    one = np.array([s.start])
    for stall in ((0.0, 1.0), (0.0, 1.0, 0.5)):
        r = batch.simulate_batch(s, one, stall=stall, simd=False)
        assert r.status.tolist() == [0]  # four steps: nothing stalls (the stall time is 1 s = the whole run)


def test_run_messages_for_starts_and_per_run_arrays():
    s = _short()  # positioning: z of dimension 1
    got = _message(batch.simulate_batch, s, np.zeros((2, 5)), simd=False)
    assert got == "starts must have shape (M, 3) or (M, 4) with the controller state, M >= 1, got (2, 5)"
    got = _message(batch.simulate_batch, s, np.zeros((0, 3)), simd=False)
    assert got == "starts must have shape (M, 3) or (M, 4) with the controller state, M >= 1, got (0, 3)"
    got = _message(batch.simulate_batch, s, np.zeros(3), simd=False)
    assert got == "starts must have shape (M, 3) or (M, 4) with the controller state, M >= 1, got (3,)"
    vil = _short("extra-villela")  # no controller state
    assert _message(batch.simulate_batch, vil, np.zeros((1, 4)), simd=False) == (
        "starts must have shape (M, 3), M >= 1, got (1, 4)"
    )
    for bad in (np.inf, -np.inf, np.nan):
        assert _message(batch.simulate_batch, s, np.array([[0.0, bad, 0.0]]), simd=False) == "starts must be finite"
    n_p = build_problem(s).param_vector().size
    got = _message(batch.simulate_batch, s, np.zeros((2, 3)), params=np.zeros((2, n_p + 1)))
    assert got == f"params must have shape (M, {n_p}) = (2, {n_p}), got (2, {n_p + 1})"
    fig12 = _short("fig12-two-obstacles")
    got = _message(batch.simulate_batch, fig12, np.zeros((1, 3)), obstacles=np.zeros((1, 3, 2)))
    assert got == "obstacles must have shape (M, 2, 2), got (1, 3, 2)"
    pr = build_problem(_short(plant=PlantSettings(sigma_x=0.01)))
    got = _message(batch._run, pr, np.zeros((1, 3)), early_exit=False, stride=0, threads=1, collision_radius=None,
                   noise=np.zeros((4, 3)))  # fmt: skip
    assert got == "noise must have shape (5, 3) or (1, 5, 3), got (4, 3)"


def test_memory_check_at_exactly_the_need_and_one_byte_less(monkeypatch):
    s = _short()  # N = 4, nx = 4; stride 1 keeps 5 samples: need = 8 (5 * 4 * 1 + 16 * 1) = 288 bytes
    one = np.array([s.start])
    monkeypatch.setattr(batch, "memory_limit", lambda: 288)
    r = batch.simulate_batch(s, one, stride=1, simd=False)
    assert r.trajectory.shape == (5, 4, 1)
    monkeypatch.setattr(batch, "memory_limit", lambda: 287)
    assert _message(batch.simulate_batch, s, one, stride=1, simd=False) == (
        f"1 runs x 5 kept samples need {288 / 2**30:.3g} GiB, more than the {287 / 2**30:.3g} GiB this machine "
        "can give (raise stride, or run fewer starts at once)"
    )
    # without kept samples: 8 * 16 per run
    monkeypatch.setattr(batch, "memory_limit", lambda: 8 * 16 * 2)
    assert batch.simulate_batch(s, np.array([s.start] * 2), simd=False).trajectory is None
    monkeypatch.setattr(batch, "memory_limit", lambda: 8 * 16 * 2 - 1)
    assert "2 runs x 0 kept samples need" in _message(batch.simulate_batch, s, np.array([s.start] * 2), simd=False)


def test_memory_limit_is_half_the_physical_memory():
    import os

    assert batch.memory_limit() == os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2


@pytest.mark.parametrize(("stride", "kept"), [(1, [0, 1, 2, 3, 4]), (3, [0, 3]), (4, [0, 4]), (5, [0])])
def test_stride_keeps_samples_k_times_stride_bit_identical_to_the_vm(stride, kept):
    s = _short()
    X = integrate(build_problem(s))  # (4, 5): the VM's states
    r = batch.simulate_batch(s, np.array([s.start, s.start]), stride=stride, early_exit=False, simd=False, threads=1)
    assert r.trajectory.shape == (len(kept), 4, 2)
    for i, k in enumerate(kept):
        np.testing.assert_array_equal(r.trajectory[i, :, 0], X[:, k])
        np.testing.assert_array_equal(r.trajectory[i, :, 1], X[:, k])
    np.testing.assert_array_equal(r.final, np.stack([X[:, -1], X[:, -1]]))
    assert r.final.shape == (2, 4) and r.final.flags["C_CONTIGUOUS"]


def test_batch_result_types_and_metric_keys():
    s = _short()
    r = batch.simulate_batch(s, np.array([s.start] * 3), early_exit=False, simd=False)
    assert list(r.metrics) == ["reached", "t_reach", "final_distance", "min_clearance", "max_abs_u", "max_abs_omega",
                               "path_length", "steps"]  # fmt: skip
    assert r.metrics["reached"].dtype == bool and r.metrics["steps"].dtype == int
    assert r.metrics["steps"].tolist() == [4, 4, 4] and r.status.tolist() == [0, 0, 0]
    assert np.isnan(r.metrics["t_reach"]).all() and not r.metrics["reached"].any()  # 1 s: far from the target
    assert np.isnan(r.metrics["min_clearance"]).all()  # no obstacles
    assert r.trajectory is None  # stride 0: nothing kept


def test_plant_batch_metrics_are_the_single_runs():
    s = _short(plant=PlantSettings(saturate=True, delay_steps=1))
    ref = simulate(s, backend="vm").metrics
    r = batch.simulate_batch(s, np.array([s.start]), early_exit=False)
    for k in ("max_abs_u_applied", "max_abs_omega_applied", "u_saturated_time", "u_saturated_fraction",
              "omega_saturated_time", "omega_saturated_fraction"):  # fmt: skip
        assert r.metrics[k][0] == ref[k], k
    assert r.metrics["steps"][0] == 4


# ---------------------------------------------------------------------------------------------------------------
# batch_sources: the driver's defines against the documented parameter layout


def _defines(text: str) -> dict[str, str]:
    out = {}
    for line in text.splitlines():
        if line.startswith("#define "):
            _, name, *value = line.split(maxsplit=2)
            out.setdefault(name, value[0] if value else "")
    return out


def test_skip_driver_defines_point_at_chi_a_and_u_max_in_the_parameter_vector():
    s = _short("fig12-two-obstacles")  # m = 2 obstacles
    pr = build_problem(s)
    files = batch.batch_sources(pr.law, True, False, pr.spec, 1)
    assert {"wheelbot_real.h", "wb_batch.c", "wb_batch_step.h"} <= set(files)
    c = files["wb_batch.c"]
    d = _defines(c)
    # layout target(2), obstacles(2m), beta(m), delta(m), then chi_a, chi_b, K1, Ks, u_max
    assert (d["NX"], d["WB_SKIP"], d["WB_PLANT"], d["WB_M"], d["WB_NTAIL"]) == ("3", "1", "0", "2", "5")
    assert (d["WB_IDX_CHI_A"], d["WB_IDX_U_MAX"]) == ("10", "14")
    p = pr.param_vector()
    assert p[10] == s.field.chi_a and p[14] == s.robot.u_max  # the indices name what they say
    assert "wb_steps[WB_M + 1] = { wb_batch_step_k0, wb_batch_step_k1, wb_batch_step_k2 };" in c
    assert '#include "wb_batch_step.h"' in c and c.endswith(batch.BATCH_RUN_C)
    assert batch.PACK_SELECTED_C in c
    # without the skip: one step of the law, no table
    d0 = _defines(batch.batch_sources(pr.law, False, False, pr.spec, 1)["wb_batch.c"])
    assert (d0["WB_SKIP"], d0["WB_M"], d0["WB_NTAIL"], d0["WB_IDX_CHI_A"], d0["WB_IDX_U_MAX"]) == ("0",) * 5
    assert batch.batch_sources(pr.law, True, False, None, 1)["wb_batch.c"].count("wb_steps[WB_M + 1] = {  };") == 1


def test_batch_sources_refusals():
    pr = build_problem(_short("fig12-two-obstacles"))
    with pytest.raises(ValueError) as err:
        batch.batch_sources(pr.law, True, False, pr.spec, 2)  # the Function of n = 1 given as n = 2's
    assert str(err.value) == f"{pr.law.name()} is not the Function of law 'avoidance' for n = 2, m = 2"
    plant = build_problem(_short(plant=PlantSettings(saturate=True)))
    with pytest.raises(ValueError) as err:
        batch.batch_sources(plant.law, True, True, plant.spec, 1, plant=plant.plant)
    assert str(err.value) == "a plant ([plant]) runs on the scalar driver only (simd=False)"
    d = _defines(batch.batch_sources(plant.law, True, False, plant.spec, 1, plant=plant.plant)["wb_batch.c"])
    assert (d["WB_PLANT"], d["WB_SKIP"], d["NX"]) == ("1", "0", str(plant.nx))


def test_simd_sources_name_every_step_and_the_lean_rewrite_is_applied():
    from wheelbot_cas.tape.vector_c import TARGETS

    pr = build_problem(_short("fig12-two-obstacles"))
    lean = batch.batch_sources(pr.law, True, TARGETS["avx2", "double"], pr.spec, 1)["wb_batch.c"]
    d = _defines(lean)
    assert (d["WB_SKIP"], d["WB_M"], d["WB_NTAIL"], d["WB_IDX_CHI_A"], d["WB_IDX_U_MAX"]) == ("1", "2", "5", "10", "14")
    assert d["WB_NP"] == str(pr.param_vector().size) and int(d["WB_NPRE"]) >= 0
    assert "wb_prep_tab[] = { wb_lanes_k0_prep, wb_lanes_k1_prep, wb_lanes_k2_prep };" in lean
    assert "wb_lanes_tab[] = { wb_lanes_k0, wb_lanes_k1, wb_lanes_k2 };" in lean
    assert "wb_steps_tab[] = { wb_batch_step_k0, wb_batch_step_k1, wb_batch_step_k2 };" in lean
    assert lean.endswith(batch.BATCH_RUN_C)
    assert batch.batch_sources(pr.law, True, True, pr.spec, 1)["wb_batch.c"] == lean  # True: AVX2 double
    plain = batch.batch_sources(pr.law, True, TARGETS["avx2", "double"], pr.spec, 1, lean=False)["wb_batch.c"]
    assert plain != lean  # lean=False generates other lanes (no rewrite), lean=True the rewritten ones


def test_plant_saturation_metrics_count_the_samples_up_to_the_exit():
    import warnings

    from wheelbot_cas.config.scenario import Robot, ScenarioWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScenarioWarning)  # omega_max below K1 u_max: (25) violated on purpose
        s = _short("fig12-two-obstacles", plant=PlantSettings(saturate=True), robot=Robot(0.2, 1e-3),
                   allow_constraint_violation=True)  # fmt: skip
    starts = np.array([[3.5, 3.0, 0.0], [10.0, 10.0, 0.0]])  # 0: within chi_b = 1 of (3, 3): a collision at t = 0
    r = batch.simulate_batch(s, starts, collision_radius=1.0)
    assert r.status.tolist() == [2, 0] and r.metrics["steps"].tolist() == [0, 4]
    from wheelbot_cas.sim.plant_graph import plant_inputs

    pr = build_problem(s)
    run1 = simulate(s).trajectory  # the scenario's start is run 1's
    x0 = np.zeros((pr.nx, 1))
    x0[:3, 0] = starts[0]  # run 0 (no scenario may start there): the commands at its one sample
    cmd = [plant_inputs(pr, x0), {"u": run1.u, "omega": run1.omega}]
    for i in range(2):
        n = int(r.metrics["steps"][i]) + 1  # the samples up to the exit
        for name, lim in (("u", 0.2), ("omega", 1e-3)):
            count = int(np.count_nonzero(np.abs(cmd[i][name][:n]) > lim))
            assert r.metrics[f"{name}_saturated_time"][i] == count * 0.25
            assert r.metrics[f"{name}_saturated_fraction"][i] == count / n
    assert r.metrics["omega_saturated_fraction"].tolist() == [1.0, 1.0]  # every sample above 1e-3 rad/s


def test_a_start_on_the_target_is_reached_at_t_0_with_and_without_the_early_exit():
    s = _short()  # target (0, 0), tol 0.01
    starts = np.array([[0.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, np.nextafter(0.01, 1.0), 0.0]])
    r = batch.simulate_batch(s, starts, simd=False)
    # d = 0 and d = tol: reached at sample 0 (status 1, no step); just outside tol: not at t = 0
    assert r.status[:2].tolist() == [1, 1] and r.metrics["steps"][:2].tolist() == [0, 0]
    assert r.metrics["t_reach"][:2].tolist() == [0.0, 0.0] and r.metrics["reached"][:2].tolist() == [True, True]
    assert r.metrics["t_reach"][2] != 0.0
    np.testing.assert_array_equal(r.final[:2, :3], starts[:2])  # the state at the exit: the start
    full = batch.simulate_batch(s, starts[:1], early_exit=False, simd=False)
    assert full.status.tolist() == [0] and full.metrics["steps"].tolist() == [4]
    assert full.metrics["t_reach"].tolist() == [0.0] and full.metrics["reached"].tolist() == [True]


@needs_avx2
def test_simd_target_picks_the_driver(monkeypatch):
    from wheelbot_cas.tape.vector_c import TARGETS

    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "avx2")  # this machine's widest, as far as the package is concerned
    assert batch.simd_target() is TARGETS["avx2", "double"] and batch.simd_target(True) is TARGETS["avx2", "double"]
    assert batch.simd_target(None, precision="single") is TARGETS["avx2", "single"]
    assert batch.simd_target("avx512", precision="single") is TARGETS["avx512", "single"]  # by name: that one
    assert batch.simd_target("avx2", per_run=True) is TARGETS["avx2", "double"]  # asked for: even with per-run inputs
    assert batch.simd_target(None, per_run=True) is None and batch.simd_target(False) is None
    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "off")
    assert batch.simd_target(None) is None


def test_obstacle_count_and_the_memory_limits_without_sysconf(monkeypatch):
    import os

    from wheelbot_cas.sim.ensembles import runner

    assert batch._obstacle_count(build_problem(_short("fig12-two-obstacles")).law) == 2
    assert batch._obstacle_count(build_problem(_short("extra-villela")).law) == 0

    def no_sysconf(name):
        raise ValueError(name)

    monkeypatch.setattr(os, "sysconf", no_sysconf)
    assert batch.memory_limit() == 2**62  # no limit known
    assert runner.machine_memory() == 8 << 30  # 8 GiB assumed


def test_default_threads_are_the_cores_or_one(monkeypatch):
    import os

    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert batch.default_threads() == 6
    monkeypatch.setattr(os, "cpu_count", lambda: None)
    assert batch.default_threads() == 1
