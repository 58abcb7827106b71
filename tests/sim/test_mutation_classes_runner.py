"""The ensemble runner's bookkeeping, pinned function by function (issue 17 item 5, session 10).

Classes of behaviour no test pinned before: how blocks are cut into chunks (edges of the last chunk, the
default collision radius, a block's own stall, SIMD and precision only for ideal plants), what the store key
depends on, the chunk store's files (names, manifest, torn or wrong-sized chunks run again, no temporary
left), the progress line without tqdm, the driver record, run_ensemble's refusals and its empty and
concatenated results with their dtypes. Runs of four steps.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.config.plant import PlantSettings
from wheelbot_cas.config.scenario import Sim, load_scenario, resolve_scenario
from wheelbot_cas.sim.ensembles import runner
from wheelbot_cas.sim.ensembles.runner import (
    RESULT_KEYS,
    Block,
    ChunkStore,
    EnsembleError,
    EnsembleRun,
    driver_info,
    ensemble_key,
    make_chunks,
    run_chunk,
    run_ensemble,
)


def _short(name="fig12-two-obstacles", **kw):
    s = load_scenario(resolve_scenario(name))
    return dataclasses.replace(s, sim=Sim(1.0, 0.25, s.sim.tol), **kw)  # N = 4


@pytest.fixture(scope="module")
def fig12():
    return _short()


def _starts(m):
    return np.column_stack([np.arange(m, dtype=float), np.full(m, 10.0), np.zeros(m)])


# ---------------------------------------------------------------------------------------------------------------
# make_chunks


def test_chunks_cut_each_block_in_order_with_a_short_last_chunk(fig12):
    blocks = [Block(fig12, _starts(5)), Block(fig12, _starts(2)), Block(fig12, _starts(4))]
    ch = make_chunks(blocks, 2, (0.01, 5.0, 0.1))
    assert [(c.index, c.block, c.lo, c.hi) for c in ch] == [
        (0, 0, 0, 2), (1, 0, 2, 4), (2, 0, 4, 5), (3, 1, 0, 2), (4, 2, 0, 2), (5, 2, 2, 4)
    ]  # fmt: skip
    for c in ch:
        np.testing.assert_array_equal(c.starts, blocks[c.block].starts[c.lo : c.hi])
        assert c.starts.flags["C_CONTIGUOUS"] and c.scenario is fig12 and c.params is None and c.obstacles is None
        assert c.stall == (0.01, 5.0, 0.1) and c.simd is False and c.precision == "double"
        # obstacles and no radius given: the collision exit at chi_b for every run
        np.testing.assert_array_equal(c.collision_radius, np.full(c.hi - c.lo, fig12.field.chi_b))
    assert [(c.lo, c.hi) for c in make_chunks([Block(fig12, _starts(4))], 4, None)] == [(0, 4)]
    assert [(c.lo, c.hi) for c in make_chunks([Block(fig12, _starts(4))], 5, None)] == [(0, 4)]
    assert make_chunks([], 3, None) == []


def test_chunks_carry_the_blocks_own_arrays_and_stall(fig12):
    P = np.arange(12.0).reshape(4, 3)
    R = np.array([1.0, 2.0, 3.0, 4.0])
    Ob = np.arange(16.0).reshape(4, 2, 2)
    blk = Block(fig12, _starts(4), P, R, Ob, stall=(0.5, 1.0, 2.0))
    a, b = make_chunks([blk], 3, (0.01, 5.0, 0.1), "avx2", "single")
    np.testing.assert_array_equal(a.params, P[:3])
    np.testing.assert_array_equal(b.params, P[3:])
    np.testing.assert_array_equal(b.collision_radius, R[3:])
    np.testing.assert_array_equal(b.obstacles, Ob[3:])
    assert a.stall == b.stall == (0.5, 1.0, 2.0)  # the block's own stall wins
    assert (a.simd, a.precision) == ("avx2", "single")
    vil = _short("extra-villela")  # no obstacles: no collision exit
    (c,) = make_chunks([Block(vil, _starts(2))], 8, None)
    assert c.collision_radius is None
    plant = _short(plant=PlantSettings(saturate=True))
    (c,) = make_chunks([Block(plant, _starts(2))], 8, None, "avx2", "single")
    assert (c.simd, c.precision) == (False, "double")  # the SIMD driver has no plant
    (c,) = make_chunks([Block(fig12, _starts(2))], 8, None, False, "single")
    assert (c.simd, c.precision) == (False, "double")


# ---------------------------------------------------------------------------------------------------------------
# ensemble_key


def test_ensemble_key_changes_with_everything_that_decides_the_results(fig12):
    P = np.zeros((3, 2))
    base = dict(kind="basin", settings={"a": 1}, blocks=[Block(fig12, _starts(3))], chunk_size=2, stall=(0.01, 5, 0.1))
    k0 = ensemble_key(**base)
    assert len(k0) == 20 and int(k0, 16) >= 0 and ensemble_key(**base) == k0
    variants = [
        {"kind": "sweep"},
        {"settings": {"a": 2}},
        {"chunk_size": 3},
        {"stall": (0.02, 5, 0.1)},
        {"simd": "avx2"},
        {"blocks": [Block(_short(start=(1.0, 2.0, 0.0)), _starts(3))]},
        {"blocks": [Block(fig12, _starts(3) + 1.0)]},
        {"blocks": [Block(fig12, _starts(3), P)]},
        {"blocks": [Block(fig12, _starts(3), None, np.ones(3))]},
        {"blocks": [Block(fig12, _starts(3), None, None, np.zeros((3, 2, 2)))]},
        {"blocks": [Block(fig12, _starts(3), stall=(0.01, 5, 0.1))]},
        {"blocks": [Block(fig12, _starts(3)), Block(fig12, _starts(1))]},
    ]
    keys = {ensemble_key(**{**base, **v}) for v in variants}
    assert len(keys) == len(variants) and k0 not in keys
    assert ensemble_key(**base, simd="avx2", precision="single") != ensemble_key(**base, simd="avx2")
    assert ensemble_key(**base, simd="avx2") != ensemble_key(**base, simd="avx512")
    # the same array values in another dtype are another input
    assert ensemble_key(**{**base, "blocks": [Block(fig12, _starts(3).astype(np.float32))]}) != k0
    # unset options keep the keys of the ensembles without them: the scalar driver ignores precision
    assert ensemble_key(**base, simd=False, precision="single") == k0


# ---------------------------------------------------------------------------------------------------------------
# the chunk store


def _result(n, v=0.0):
    return {k: np.full(n, v, dtype=np.int8 if k == "status" else float) for k in RESULT_KEYS}


def test_chunk_store_files_and_manifest(tmp_path):
    st = ChunkStore(tmp_path, "abc", 3, {"kind": "basin", "x": 1})
    assert st.dir == tmp_path / "abc" and st.path(7) == tmp_path / "abc" / "chunk-00007.npz"
    assert st.load_done([2, 2, 2]) == {}  # no folder yet
    st.save(2, _result(2, 1.0))
    st.save(0, _result(2, 3.0))
    assert sorted(p.name for p in st.dir.iterdir()) == ["chunk-00000.npz", "chunk-00002.npz", "manifest.json"]
    text = (st.dir / "manifest.json").read_text()
    assert text.endswith("}\n")
    assert json.loads(text) == {"key": "abc", "chunks": 3, "done": [0, 2], "settings": {"kind": "basin", "x": 1}}
    assert text == json.dumps(json.loads(text), indent=1) + "\n"
    again = ChunkStore(tmp_path, "abc", 3, {})
    done = again.load_done([2, 2, 2])
    assert sorted(done) == [0, 2] and again.done == {0, 2}
    for k in RESULT_KEYS:
        np.testing.assert_array_equal(done[0][k], _result(2, 3.0)[k])
    # a chunk of another size, a torn file and one without every key are run again
    assert sorted(ChunkStore(tmp_path, "abc", 3, {}).load_done([2, 2, 3])) == [0]
    st.path(1).write_bytes(b"not a zip")
    np.savez(st.path(0), status=np.zeros(2))
    assert sorted(ChunkStore(tmp_path, "abc", 3, {}).load_done([2, 2, 2])) == [2]


def test_chunk_store_writes_atomically_and_leaves_no_temporary(tmp_path):
    st = ChunkStore(tmp_path, "k", 1, {})

    def fail(tmp):
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        st._atomic(st.dir / "x.json", fail)
    assert list(st.dir.iterdir()) == []  # neither the temporary nor the destination
    st._atomic(st.dir / "x.json", lambda tmp: tmp.write_text("whole"))
    assert [p.name for p in st.dir.iterdir()] == ["x.json"] and (st.dir / "x.json").read_text() == "whole"


# ---------------------------------------------------------------------------------------------------------------
# progress, driver record


def test_progress_without_tqdm_prints_a_line_per_chunk(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "tqdm", None)  # import fails
    bar = runner._Progress(3, 1, "basin", True)
    assert capsys.readouterr().err == "basin: 1/3 chunks stored\n"
    bar.update()
    err = capsys.readouterr().err
    assert err.startswith("basin: 2/3 chunks, ETA ") and err.endswith(" s\n")
    bar.update()
    assert capsys.readouterr().err == "basin: 3/3 chunks, ETA 0 s\n"
    bar.close()
    quiet = runner._Progress(3, 0, "basin", False)
    quiet.update()
    quiet.close()
    assert capsys.readouterr().err == "" and quiet.n == 1


def test_driver_info_records_the_lanes():
    run = EnsembleRun({}, 0, 0, 0.0, "k", "local")
    assert driver_info(run) == {"driver": "scalar"}
    for isa, precision, lanes in (("avx2", "double", 4), ("avx2", "single", 8), ("avx512", "double", 8),
                                  ("avx512", "single", 16)):  # fmt: skip
        info = driver_info(dataclasses.replace(run, simd=isa, precision=precision))
        assert info == {"driver": "simd", "simd_isa": isa, "simd_precision": precision, "simd_lanes": lanes,
                        "simd_note": runner.SIMD_NOTE}  # fmt: skip


# ---------------------------------------------------------------------------------------------------------------
# run_chunk, run_ensemble


def test_run_ensemble_refusals(fig12, monkeypatch):
    blocks = [Block(fig12, _starts(1))]
    with pytest.raises(EnsembleError) as err:
        run_ensemble(blocks, stall=None, precision="half", progress=False)
    assert (err.value.key, err.value.condition) == ("--single", "precision must be 'double' or 'single', got 'half'")
    with pytest.raises(EnsembleError) as err:
        run_ensemble(blocks, stall=None, precision="single", progress=False)
    assert (err.value.key, err.value.condition) == (
        "--single",
        "single precision runs on the SIMD lanes only (simd=True)",
    )
    monkeypatch.setenv("WHEELBOT_CAS_SIMD", "off")
    with pytest.raises(EnsembleError) as err:
        run_ensemble(blocks, stall=None, simd=True, progress=False)
    msg = "this machine has no AVX2 (or AVX-512) with glibc's libmvec; run without it"
    assert (err.value.key, err.value.condition) == ("--simd", msg)


def test_run_ensemble_of_nothing_is_empty_arrays():
    run = run_ensemble([], stall=None, progress=False)
    assert list(run.results) == list(RESULT_KEYS) and all(v.size == 0 for v in run.results.values())
    assert (run.chunks, run.chunks_reused, run.backend, run.simd, run.precision) == (0, 0, "local", False, "double")


def test_run_ensemble_concatenates_the_chunks_in_block_order(fig12, tmp_path):
    vil = _short("extra-villela")
    blocks = [Block(fig12, _starts(3)), Block(vil, _starts(2))]
    run = run_ensemble(blocks, stall=None, chunk_size=2, progress=False, threads=1, store=tmp_path, kind="t")
    assert (run.chunks, run.chunks_reused, run.backend, run.simd) == (3, 0, "local", False)
    assert run.key == ensemble_key("t", {}, blocks, 2, None) and (tmp_path / run.key).is_dir()
    parts = [run_chunk(c) for c in make_chunks(blocks, 2, None)]
    for k in RESULT_KEYS:
        np.testing.assert_array_equal(run.results[k], np.concatenate([p[k] for p in parts]))
        assert run.results[k].shape == (5,)
    assert run.results["status"].dtype == np.int8 and run.results["steps"].dtype == np.int32
    assert all(run.results[k].dtype == np.float64 for k in RESULT_KEYS[2:])
    again = run_ensemble(blocks, stall=None, chunk_size=2, progress=False, threads=1, store=tmp_path, kind="t")
    assert again.chunks_reused == 3 and again.key == run.key
    for k in RESULT_KEYS:
        np.testing.assert_array_equal(again.results[k], run.results[k])


def test_run_chunk_is_the_batch_runs_metrics(fig12):
    from wheelbot_cas.sim import batch

    (c,) = make_chunks([Block(fig12, _starts(2))], 4, None)
    out = run_chunk(c)
    ref = batch.simulate_batch(fig12, c.starts, collision_radius=c.collision_radius, simd=False)
    assert list(out) == list(RESULT_KEYS)
    np.testing.assert_array_equal(out["status"], ref.status)
    for k in RESULT_KEYS[1:]:
        np.testing.assert_array_equal(out[k], ref.metrics[k])


# ---------------------------------------------------------------------------------------------------------------
# --dask: the spec and the check before any work (no cluster started)


def test_dask_spec_forms_and_refusals(monkeypatch):
    assert runner._dask_spec("local:3") == ("local", 3)
    assert runner._dask_spec("local:1") == ("local", 1)  # N >= 1: one worker allowed
    monkeypatch.setattr(runner.os, "cpu_count", lambda: 5)
    assert runner._dask_spec("local") == ("local", 5) and runner._dask_spec("local:") == ("local", 5)
    assert runner._dask_spec("10.0.0.1:8786") == ("address", "tcp://10.0.0.1:8786")
    assert runner._dask_spec("tls://h:1") == ("address", "tls://h:1")
    for spec in ("local:0", "local:-2", "local:x", "local:1.5"):
        with pytest.raises(EnsembleError) as err:
            runner._dask_spec(spec)
        assert (err.value.key, err.value.condition) == (
            "--dask",
            f"local:N needs an integer N >= 1 (workers), got {spec!r}",
        )
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(EnsembleError) as err:
        runner._dask_spec("local")
    msg = (
        "needs dask and distributed, which are not installed: "
        'pip install "wheelbot-cas[cluster]"  (or: pip install dask distributed)'
    )
    assert (err.value.key, err.value.condition) == ("--dask", msg)


def test_check_dask_connects_only_to_tcp_addresses():
    import socket

    assert runner.check_dask("local:2") is None and runner.check_dask("tls://nowhere.invalid:1") is None
    with socket.socket() as srv:  # a listening TCP port: accepted
        srv.bind(("127.0.0.1", 0))
        srv.listen(1)
        port = srv.getsockname()[1]
        assert runner.check_dask(f"127.0.0.1:{port}", timeout=2.0) is None
        assert runner.check_dask(f"tcp://127.0.0.1:{port}", timeout=2.0) is None
    with pytest.raises(EnsembleError) as err:
        runner.check_dask("tcp://127.0.0.1:port")
    msg = "a scheduler address is HOST:PORT or tcp://HOST:PORT, got 'tcp://127.0.0.1:port'"
    assert (err.value.key, err.value.condition) == ("--dask", msg)
    with pytest.raises(EnsembleError) as err:
        runner.check_dask("127.0.0.1:9", timeout=1.0)  # discard port: refused
    assert err.value.key == "--dask" and err.value.condition.startswith(
        "cannot reach a dask scheduler at '127.0.0.1:9': "
    )


def test_close_client_closes_the_client_and_its_own_cluster():
    closed = []
    cluster = SimpleNamespace(close=lambda: closed.append("cluster"))
    runner.close_client(SimpleNamespace(cluster=cluster, close=lambda: closed.append("client")))
    assert closed == ["client", "cluster"]
    closed.clear()
    runner.close_client(SimpleNamespace(close=lambda: closed.append("client")))
    assert closed == ["client"]


def test_progress_with_tqdm_drives_one_bar(monkeypatch):
    made = []

    class FakeBar:
        def __init__(self, **kw):
            self.kw, self.steps, self.closed = kw, [], False
            made.append(self)

        def update(self, n):
            self.steps.append(n)

        def close(self):
            self.closed = True

    monkeypatch.setitem(sys.modules, "tqdm", SimpleNamespace(tqdm=FakeBar))
    bar = runner._Progress(5, 2, "sweep", True)
    bar.update()
    bar.update()
    bar.close()
    (b,) = made
    assert {k: b.kw[k] for k in ("total", "initial", "desc", "unit", "file")} == {
        "total": 5, "initial": 2, "desc": "sweep", "unit": "chunk", "file": sys.stderr
    }  # fmt: skip
    assert b.steps == [1, 1] and b.closed and bar.n == 4
    made.clear()
    runner._Progress(5, 0, "sweep", False).close()
    assert made == []  # disabled: no bar


def test_run_chunk_passes_every_field_of_the_chunk_to_the_batch_engine(fig12, monkeypatch):
    from wheelbot_cas.sim import batch

    seen = {}

    def fake(scenario, starts, **kw):
        seen.update(kw, scenario=scenario, starts=starts)
        m = starts.shape[0]
        metrics = {k: np.arange(m) + 0.5 for k in RESULT_KEYS[1:]}
        metrics["steps"] = np.arange(m)
        return SimpleNamespace(status=np.array([1, 2][:m]), metrics=metrics)

    monkeypatch.setattr(batch, "simulate_batch", fake)
    P, R, Ob = np.zeros((2, 3)), np.array([1.0, 2.0]), np.zeros((2, 2, 2))
    (c,) = make_chunks([Block(fig12, _starts(2), P, R, Ob, stall=(0.1, 2.0, 0.3))], 4, None, "avx2", "single")
    out = run_chunk(c, threads=3)
    assert seen["scenario"] is fig12 and seen["starts"] is c.starts
    assert seen["params"] is c.params and seen["collision_radius"] is c.collision_radius
    assert seen["obstacles"] is c.obstacles and seen["stall"] == (0.1, 2.0, 0.3)
    assert (seen["threads"], seen["simd"], seen["precision"]) == (3, "avx2", "single")
    assert out["status"].dtype == np.int8 and out["status"].tolist() == [1, 2]
    assert out["steps"].dtype == np.int32 and out["steps"].tolist() == [0, 1]
    assert all(out[k].dtype == np.float64 and out[k].tolist() == [0.5, 1.5] for k in RESULT_KEYS[2:])
    (c,) = make_chunks([Block(fig12, _starts(1))], 4, None)
    run_chunk(c)
    assert (seen["threads"], seen["simd"], seen["precision"]) == (1, False, "double")  # the defaults


def test_warm_up_builds_each_blocks_library_for_its_driver(fig12, monkeypatch):
    from wheelbot_cas.sim import batch
    from wheelbot_cas.sim.problem import build_problem
    from wheelbot_cas.tape.vector_c import TARGETS

    calls = []
    monkeypatch.setattr(batch, "batch_library", lambda law, **kw: calls.append((law.name(), kw)))
    plant = _short(plant=PlantSettings(saturate=True))
    runner._warm_up([Block(fig12, _starts(1)), Block(plant, _starts(1))], "avx2", "single")
    p0, p1 = build_problem(fig12), build_problem(plant)
    assert calls == [
        (p0.law.name(), {"skip": True, "simd": TARGETS["avx2", "single"], "spec": p0.spec, "n": 1, "plant": None}),
        (p1.law.name(), {"skip": False, "simd": False, "spec": p1.spec, "n": 1, "plant": p1.plant}),
    ]
    calls.clear()
    runner._warm_up([Block(fig12, _starts(1))])
    assert calls == [(p0.law.name(), {"skip": True, "simd": False, "spec": p0.spec, "n": 1, "plant": None})]


def test_chunk_store_temporaries_are_hidden_beside_their_destination(tmp_path):
    st = ChunkStore(tmp_path, "k", 1, {})
    seen = []
    st._atomic(st.path(0), lambda tmp: (seen.append(tmp), tmp.write_bytes(b"x")))
    (tmp,) = seen
    assert tmp.parent == st.dir  # the same folder: os.replace is an atomic rename
    assert tmp.name.startswith(".chunk-00000.npz.") and tmp.name.endswith(".tmp")  # hidden, named after it
    assert not tmp.exists() and st.path(0).read_bytes() == b"x"


def test_progress_eta_is_the_remaining_chunks_at_this_runs_rate(monkeypatch, capsys):
    """A fake clock (no wall time): 1 chunk stored before, 1 run in 10 s -> 3 left at 0.1 chunk/s = 30 s."""
    monkeypatch.setitem(sys.modules, "tqdm", None)
    clock = iter([100.0, 110.0, 115.0])
    monkeypatch.setattr(runner.time, "perf_counter", lambda: next(clock))
    bar = runner._Progress(5, 1, "basin", True)
    capsys.readouterr()
    bar.update()
    assert capsys.readouterr().err == "basin: 2/5 chunks, ETA 30 s\n"
    bar.update()  # 2 run in 15 s: 2 left at 2/15 chunk/s = 15 s
    assert capsys.readouterr().err == "basin: 3/5 chunks, ETA 15 s\n"
