"""The searches scaled out (``verify --dask``): chunks on a LocalCluster, a store that survives an interruption."""

import json

import numpy as np
import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.sim.ensembles.runner import EnsembleError
from wheelbot_cas.verify import search

KEYS = ("status", "min_clearance", "final_distance", "t_reach", "steps", "max_abs_u", "max_abs_omega")


@pytest.fixture(scope="module")
def sample():
    """Theorem 2 runs over every switch order and several horizons (groups with their own stall exits)."""
    run = search.theorem2_runs(np.random.default_rng(3).random((120, search.THM2.dim)))
    return run, search.simulate_runs(run, threads=1)


def _same(a, b):
    for k in KEYS:
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    assert a.steps_total == b.steps_total


def _verdict(r):
    return r.verdict, {k: v for k, v in r.evidence.items() if k != "seconds"}


def test_local_cluster_gives_the_local_outcomes_and_search(sample, tmp_path):
    pytest.importorskip("distributed")
    run, plain = sample
    assert len({tuple(g[2]) for g in search._groups(run)}) >= 3  # several stall exits, cut into chunks below
    want = _verdict(search.search_theorem2(300, 2))
    with search.scale_out("local:2", tmp_path, chunk_size=16, progress=False) as so:
        _same(search.simulate_runs(run), plain)
        got = _verdict(search.search_theorem2(300, 2))
        assert len(so.client.scheduler_info()["workers"]) == 2
    assert got == want
    assert "active" not in search._SCALE_OUT and so.client.status == "closed"
    manifests = [json.loads(p.read_text()) for p in tmp_path.glob("*/manifest.json")]
    assert manifests and all(len(m["done"]) == m["chunks"] for m in manifests)


class _Stop(Exception):
    pass


def test_interrupted_run_resumes_from_the_store(sample, tmp_path):
    run, plain = sample
    seen = []

    def stop_after_three(i):
        seen.append(i)
        if len(seen) == 3:
            raise _Stop

    interrupted = search.scale_out(store=tmp_path, chunk_size=16, progress=False, on_chunk=stop_after_three)
    with pytest.raises(_Stop), interrupted:
        search.simulate_runs(run)
    (key_dir,) = tmp_path.iterdir()
    manifest = json.loads((key_dir / "manifest.json").read_text())
    total = manifest["chunks"]
    assert total > 3
    # the store says what it holds: the search and its family (the store key hashes these settings)
    assert manifest["settings"] == {
        "kind": f"search {run.family.name}",
        "family": run.family.name,
        "runs": len(plain.status),
    }
    again = []
    with search.scale_out(store=tmp_path, chunk_size=16, progress=False, on_chunk=again.append):
        _same(search.simulate_runs(run), plain)
    assert len(again) == total - 3 and not set(again) & set(seen)  # only the chunks not stored ran


@pytest.mark.parametrize("spec", ["local:0", "local:two", "127.0.0.1:9", "tcp://127.0.0.1:notaport"])
def test_verify_refuses_a_bad_dask_before_any_work(spec, tmp_path, capsys):
    pytest.importorskip("distributed")
    out = tmp_path / "symbolic"
    assert main(["verify", "--out", str(out), "--dask", spec]) == 2
    err = capsys.readouterr().err
    assert "--dask" in err and ("local:N" in err or "scheduler" in err), err
    assert not out.exists()


def test_verify_dask_without_distributed_says_how_to_install(without_dask, tmp_path, capsys):
    assert main(["verify", "--out", str(tmp_path / "s"), "--dask", "local:2"]) == 2
    assert "pip install" in capsys.readouterr().err and not (tmp_path / "s").exists()
    with pytest.raises(EnsembleError, match="cluster"), search.scale_out("local"):
        pass


_KILL_SCRIPT = """
import json, sys
from wheelbot_cas.verify import search
ran = []
with search.scale_out(store=sys.argv[1], chunk_size=64, progress=False, on_chunk=ran.append):
    r = search.search_theorem2(3000, 4, threads=1)
doc = {"verdict": r.verdict, "evidence": {k: v for k, v in r.evidence.items() if k != "seconds"}, "ran": len(ran)}
open(sys.argv[2], "w").write(json.dumps(doc, sort_keys=True))
"""


@pytest.mark.slow
def test_killed_search_loses_only_chunks_in_flight(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    store, out = tmp_path / "store", tmp_path / "killed.json"
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(store), str(out)], start_new_session=True)
    deadline, done = time.time() + 300, []
    while time.time() < deadline and proc.poll() is None and len(done) < 3:
        for m in store.glob("*/manifest.json"):
            try:
                done = json.loads(m.read_text())["done"]
            except (ValueError, OSError):
                done = []
        time.sleep(0.05)
    assert proc.poll() is None, "the search finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not out.exists()
    subprocess.run([sys.executable, "-c", _KILL_SCRIPT, str(store), str(out)], check=True)
    fresh = tmp_path / "fresh.json"
    subprocess.run([sys.executable, "-c", _KILL_SCRIPT, str(tmp_path / "store2"), str(fresh)], check=True)
    a, b = json.loads(out.read_text()), json.loads(fresh.read_text())
    assert a["verdict"] == b["verdict"] and a["evidence"] == b["evidence"]
    assert a["ran"] <= b["ran"] - len(done) and len(done) >= 3  # the stored chunks did not run again
