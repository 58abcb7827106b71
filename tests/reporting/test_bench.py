"""bench.md / bench.json: timings are not reproducible, so they are checked by schema only."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wheelbot_cas.cli import _all_steps, main
from wheelbot_cas.reporting import bench


def _positive(v):
    return isinstance(v, float) and math.isfinite(v) and v > 0


@pytest.fixture(scope="module")
def quick_bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    assert main(["bench", "--out", str(out), "--quick"]) == 0
    return out


def test_bench_json_schema(quick_bench):
    data = json.loads((quick_bench / "bench-quick.json").read_text())
    assert data["quick"] is True and data["scenario"] == "fig12-two-obstacles" and data["dt"] == 0.01
    assert tuple(data["sim_ns_per_step"]) == bench.SIM_KEYS
    assert tuple(data["ratio_vs_vm"]) == bench.SIM_KEYS
    assert tuple(data["controller_ns_per_call"]) == bench.CONTROLLER_KEYS
    for k in bench.SIM_KEYS:
        assert _positive(data["sim_ns_per_step"][k]), k  # scipy is in the test extra: measured too
        assert data["ratio_vs_vm"][k] == pytest.approx(
            data["sim_ns_per_step"]["casadi-vm"] / data["sim_ns_per_step"][k]
        )
    assert data["ratio_vs_vm"]["casadi-vm"] == 1.0
    assert tuple(data["sim_cpu_ns_per_step"]) == bench.SIM_KEYS
    assert tuple(data["controller_cpu_ns_per_call"]) == bench.CONTROLLER_KEYS
    assert all(
        _positive(v) for v in (*data["sim_cpu_ns_per_step"].values(), *data["controller_cpu_ns_per_call"].values())
    )
    assert all(_positive(v) for v in data["controller_ns_per_call"].values())
    choices = data["batch_choices_ns_per_step"]
    assert {"scalar, all obstacles", "scalar, skip far obstacles", "simd avx2 (4 doubles), lean step"} <= set(choices)
    assert all(_positive(v) for v in choices.values())  # this machine has AVX2 + libmvec
    # the headline ratios: the median of the per-round ratios of interleaved rounds (one machine state each)
    rounds = data["per_core_vs_casadi_c_rounds"]
    assert len(rounds) >= 3 and all(_positive(r) for r in rounds)
    assert data["per_core_vs_casadi_c"] == pytest.approx(float(np.median(rounds)))
    sc = data["scaling"]
    assert len(sc["wall_ratio_rounds"]) == len(rounds) and all(_positive(r) for r in sc["wall_ratio_rounds"])
    assert sc["wall_ratio"] == pytest.approx(float(np.median(sc["wall_ratio_rounds"])))
    # the per-step rows are each backend's best round: their ratio lies within the per-round ratios' range
    # (min c / min b is at most c_k / b_k and at least c_j / b_j for the rounds j, k of the two minima)
    best = data["sim_ns_per_step"]
    for ratios, (num, den) in (
        (rounds, ("casadi-c", "batch-c-1-thread")),
        (sc["wall_ratio_rounds"], ("batch-c-1-thread", "batch-c-all-threads")),
    ):
        assert min(ratios) * (1 - 1e-9) <= best[num] / best[den] <= max(ratios) * (1 + 1e-9)
    assert _positive(sc["cpu_ns_per_step_all_threads"]) and _positive(sc["cores_busy_all_threads"])
    pr = sc["machine_probe"]
    assert set(pr) == {"throughput", "latency"}
    for v in pr.values():
        assert all(_positive(x) for x in v.values())
        assert v["rise"] == pytest.approx(v["cpu_ns_per_iter_all_threads"] / v["cpu_ns_per_iter_1_thread"])
    # the C controller calls: medians of rounds shared with the reference workload
    cr = data["controller_rounds"]
    n_rounds = cr["rounds"]
    assert n_rounds == data["sizes"]["rounds"]
    ref = cr["reference"]
    assert ref["iterations"] > 0
    assert len(ref["ns_per_iter_rounds"]) == len(ref["cpu_ns_per_iter_rounds"]) == n_rounds
    assert all(_positive(v) for v in (*ref["ns_per_iter_rounds"], *ref["cpu_ns_per_iter_rounds"]))
    assert ref["ns_per_iter"] == pytest.approx(float(np.median(ref["ns_per_iter_rounds"])))
    assert ref["cpu_ns_per_iter"] == pytest.approx(float(np.median(ref["cpu_ns_per_iter_rounds"])))
    for k in ("c-double", "c-float"):
        c = cr[k]
        assert len(c["ns_rounds"]) == len(c["cpu_ns_rounds"]) == len(c["in_reference_units_rounds"]) == n_rounds
        assert data["controller_ns_per_call"][k] == c["ns_per_call"] == pytest.approx(float(np.median(c["ns_rounds"])))
        assert data["controller_cpu_ns_per_call"][k] == c["cpu_ns_per_call"]
        assert c["cpu_ns_per_call"] == pytest.approx(float(np.median(c["cpu_ns_rounds"])))
        assert c["best_ns"] == min(c["ns_rounds"])
        # round by round: the call's CPU time over the reference's of the same round
        assert c["in_reference_units_rounds"] == pytest.approx(
            [a / b for a, b in zip(c["cpu_ns_rounds"], ref["cpu_ns_per_iter_rounds"], strict=True)]
        )
        assert c["in_reference_units"] == pytest.approx(float(np.median(c["in_reference_units_rounds"])))
    assert data["targets"]["controller_c_double_ns"]["measured"] == cr["c-double"]["ns_per_call"]
    assert data["simd"]["isa"] == data["simd"]["available"][0] and data["simd"]["lanes"] in (4, 8)
    assert "avx2" in data["machine"]["vector_features"]
    ir = data["callgrind_ir_per_step"]
    assert "scalar, skip far obstacles" in ir and all(v is None or _positive(v) for v in ir.values())
    for t in data["targets"].values():
        assert set(t) == {"target", "measured", "met"} and isinstance(t["met"], bool)
    m = data["machine"]
    assert isinstance(m["cores"], int) and m["cores"] >= 1 and m["compiler"] and "-O3" in m["flags"]


def test_bench_md_reports_every_backend_and_the_targets(quick_bench):
    md = (quick_bench / "bench-quick.md").read_text()
    for k in (*bench.SIM_KEYS, *bench.CONTROLLER_KEYS):
        assert f"`{k}`" in md
    assert "## Targets" in md and "15×" in md and "100 ns" in md and "1.8×" in md and "50×" in md
    assert "per_core_vs_casadi_c" in md and "load" in md and "callgrind" in md
    assert "in reference units" in md and "reference workload" in md


def test_the_controller_calls_and_the_reference_run_in_the_same_rounds():
    """Every round runs each C call and the reference once, in alternating order (one machine state per round);
    the figures are per call / per iteration of what each run did."""
    log = []

    def run(name):
        return lambda: log.append(name)

    out = bench.controller_rounds({"c-double": (run("d"), 10), "c-float": (run("f"), 20)}, (run("ref"), 5), 4)
    assert log == ["d", "f", "ref", "ref", "f", "d", "d", "f", "ref", "ref", "f", "d"]
    assert out["rounds"] == 4 and out["reference"]["iterations"] == 5 and out["c-float"]["calls"] == 20
    for k in ("c-double", "c-float"):
        assert len(out[k]["ns_rounds"]) == len(out[k]["in_reference_units_rounds"]) == 4
    assert len(out["reference"]["cpu_ns_per_iter_rounds"]) == 4


def test_the_reference_workload_runs_its_iterations():
    ref = bench.reference_workload()
    a, b = ref(10), ref(11)
    assert math.isfinite(a) and math.isfinite(b) and a != b  # the loop ran (n decides the result)
    assert ref(10) == a  # a fixed workload


def test_the_reference_sentence_states_the_host_speed_and_the_calls_in_its_units():
    r = {"controller_rounds": {
        "rounds": 3,
        "reference": {"iterations": 100, "ns_per_iter": 72.5, "cpu_ns_per_iter": 72.0,
                      "ns_per_iter_rounds": [72.5, 73.0, 71.0], "cpu_ns_per_iter_rounds": [72.0, 74.0, 70.5]},
        "c-double": {"in_reference_units": 1.466, "in_reference_units_rounds": [1.466, 1.41, 1.52]},
    }}  # fmt: skip
    text = bench.reference_sentence(r)
    assert "3 interleaved rounds" in text and "72.5 ns per iteration" in text and "70.5–74.0" in text
    assert "`c-double` 1.466 (rounds 1.410–1.520)" in text and "c-float" not in text


def test_all_runs_codegen_and_a_quick_bench(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(
        bench, "write_bench", lambda out, progress, quick, stem: calls.append((out, quick, stem)) or [out]
    )
    steps = {name: (folder, run) for name, folder, run in _all_steps()}
    assert steps["codegen"][0] == "codegen"
    folder, run = steps["bench (quick)"]
    assert folder == "reports" and run(tmp_path, progress=print) == [tmp_path]
    assert calls == [(tmp_path, True, "bench-quick")]  # what bench.write_bench_quick does


def test_the_quick_bench_of_all_does_not_replace_the_full_one(tmp_path, monkeypatch):
    """`wheelbot-cas all` writes bench-quick.*: the committed full bench.md/json stay as they are."""
    calls = []

    def fake_measure(quick, progress):
        calls.append(quick)
        return json.loads((Path(__file__).resolve().parents[2] / "reports" / "bench.json").read_text())

    monkeypatch.setattr(bench, "measure", fake_measure)
    (tmp_path / "bench.md").write_text("full")
    written = bench.write_bench_quick(tmp_path)
    assert calls == [True]
    assert sorted(p.name for p in written) == ["bench-quick.json", "bench-quick.md"]
    assert (tmp_path / "bench.md").read_text() == "full" and not (tmp_path / "bench.json").exists()


def _scaling(busy, wall_ratio=1.799):
    return {"scaling": {"threads": 2, "wall_ratio": wall_ratio, "cores_busy_all_threads": busy,
                        "cpu_ns_per_step_1_thread": 205.0, "cpu_ns_per_step_all_threads": 227.0,
                        "load_average_1min_start": 1.18, "load_average_1min_end": 1.26}}  # fmt: skip


def test_the_scaling_sentence_blames_other_processes_only_when_the_process_lacked_cores():
    alone = bench.scaling_sentence(_scaling(1.99))
    assert "it had the cores" in alone and "other processes held" not in alone
    assert "1.806×" in alone  # 2 · 205 / 227: what the CPU time allows with every core
    shared = bench.scaling_sentence(_scaling(1.2))
    assert "other processes held the rest" in shared and "1.20 of 2" in shared


def _probed(engine_all, tp_rise, lt_rise):
    r = _scaling(1.99)
    r["scaling"]["cpu_ns_per_step_all_threads"] = engine_all  # 1 thread: 205 ns
    r["scaling"]["machine_probe"] = {
        k: {"cpu_ns_per_iter_1_thread": 2.0, "cpu_ns_per_iter_all_threads": 2.0 * v, "rise": v}
        for k, v in (("throughput", tp_rise), ("latency", lt_rise))
    }
    return r


def test_the_probe_sentence_says_whose_the_cpu_rise_is():
    # engine +30 %, the register-only loop +28 % (throughput): the machine's
    machine = bench.scaling_sentence(_probed(266.5, 1.28, 1.02))
    assert "+28 %" in machine and "+2 %" in machine and "is the machine's" in machine
    # engine +30 %, the loop +3 %: the engine's own
    own = bench.probe_sentence(_probed(266.5, 1.03, 1.01))
    assert "its own overhead beyond the machine's" in own and "+30 %" in own
    assert bench.probe_sentence(_scaling(1.99)) == ""  # a result without the probe (older bench.json)
    shared = _probed(266.5, 1.28, 1.02)
    shared["scaling"]["cores_busy_all_threads"] = 1.2
    assert "register-only" not in bench.scaling_sentence(shared)  # lacking cores: the load, not judged


def test_the_machine_probe_measures_per_thread_cpu_of_a_register_loop():
    pr = bench.machine_probe(2, quick=True, repeats=1)
    assert pr is not None and set(pr) == {"throughput", "latency"}
    for v in pr.values():
        assert _positive(v["cpu_ns_per_iter_1_thread"]) and _positive(v["cpu_ns_per_iter_all_threads"])
    # 24 chains per iteration cost more CPU than one multiply-add
    assert pr["throughput"]["cpu_ns_per_iter_1_thread"] > pr["latency"]["cpu_ns_per_iter_1_thread"]
