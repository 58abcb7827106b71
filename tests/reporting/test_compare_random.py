"""compare --suite random (wheelbot_cas.reporting.compare_random): statistics, consistency of the
committed files, determinism of a reduced suite, bad input."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest

from wheelbot_cas.cli import main
from wheelbot_cas.reporting import compare_random as cr

REPORTS = Path(__file__).resolve().parents[2] / "reports"


def test_wilson_interval_known_values():
    lo, hi = cr.wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.27753, abs=1e-5)  # the textbook value for 0/10
    lo, hi = cr.wilson(5, 10)
    assert lo == pytest.approx(0.23659, abs=1e-5) and hi == pytest.approx(0.76341, abs=1e-5)
    assert cr.wilson(0, 0) == (0.0, 1.0)


def test_mcnemar_exact_known_values():
    assert cr.mcnemar_exact(0, 5) == 2 / 32
    assert cr.mcnemar_exact(3, 3) == 1.0
    assert cr.mcnemar_exact(1, 9) == pytest.approx(2 * 11 / 1024)
    assert cr.mcnemar_exact(0, 0) == 1.0


def test_bootstrap_interval_is_seeded_and_brackets_the_mean():
    d = np.array([1.0, 2.0, 3.0, 10.0])
    a, b = cr.bootstrap_mean_ci(d, 7), cr.bootstrap_mean_ci(d, 7)
    assert a == b and a[0] <= d.mean() <= a[1] and a[0] >= d.min() and a[1] <= d.max()
    assert cr.bootstrap_mean_ci(np.full(5, 2.5), 1) == (2.5, 2.5)
    assert all(math.isnan(v) for v in cr.bootstrap_mean_ci(np.zeros(0), 1))


def test_random_cases_keep_obstacles_off_start_and_target_and_apart():
    cases = cr.random_cases(40, 3)
    assert cases == cr.random_cases(40, 3) and cases != cr.random_cases(40, 4)
    for c in cases:
        assert 1 <= len(c.obstacles) <= 5
        for o in c.obstacles:
            for p in (c.start[:2], c.target):
                assert math.dist(o, p) > 2.3  # chi_a + 0.3: neither inside an obstacle's influence
        assert all(math.dist(a, b) > 2.3 for i, a in enumerate(c.obstacles) for b in c.obstacles[:i])
    tuning, test = cr.split(cases)
    assert len(tuning) + len(test) == 40 and not set(tuning) & set(test)


def test_committed_random_comparison_is_consistent():
    """reports/compare-random.*: statistics recomputed from the per-run rows, markdown of the JSON, the
    cases those of the default seed, one row per test case and controller, the figure written."""
    obj = json.loads((REPORTS / "compare-random.json").read_text())
    cr.validate_random(obj)  # includes: statistics == statistics(results)
    s = obj["settings"]
    assert (s["cases"], s["seed"]) == (cr.DEFAULT_CASES, cr.DEFAULT_SEED)
    regenerated = cr.random_cases(s["cases"], s["seed"])
    assert [c["name"] for c in obj["cases"]] == [c.name for c in regenerated]
    assert [tuple(c["start"]) for c in obj["cases"]] == [c.start for c in regenerated]
    assert [tuple(map(tuple, c["obstacles"])) for c in obj["cases"]] == [c.obstacles for c in regenerated]
    tuning = [c for c in obj["cases"] if c["split"] == "tuning"]
    assert all(t["of"] == len(tuning) for t in obj["tuning"].values())
    assert (REPORTS / "compare-random.md").read_text() == cr.random_markdown(obj)
    assert (REPORTS / "compare-random.png").stat().st_size > 0


def test_validation_rejects_tampered_statistics_and_rows():
    obj = json.loads((REPORTS / "compare-random.json").read_text())
    bad = copy.deepcopy(obj)
    bad["statistics"]["controllers"][obj["controllers"][0]["name"]]["success_rate"] = 0.123
    with pytest.raises(ValueError, match="statistics"):
        cr.validate_random(bad)
    bad = copy.deepcopy(obj)
    bad["results"].pop()
    with pytest.raises(ValueError, match="one entry per test case"):
        cr.validate_random(bad)
    bad = copy.deepcopy(obj)
    bad["results"][0]["t_reach"] = None if bad["results"][0]["outcome"] == "reached" else 1.0
    with pytest.raises(ValueError, match="t_reach exactly when reached"):
        cr.validate_random(bad)


@pytest.mark.slow
def test_reduced_suite_is_deterministic(tmp_path):
    """Three cases (one tunes, two test), twice: the same bytes, and files consistent with each other."""
    a = cr.write_random(tmp_path / "a", cases=3, seed=5, bars=False)
    b = cr.write_random(tmp_path / "b", cases=3, seed=5, bars=False)
    for pa, pb in zip(a[:2], b[:2], strict=True):
        assert pa.read_bytes() == pb.read_bytes(), pa.name
    obj = json.loads(a[0].read_text())
    cr.validate_random(obj)
    assert a[1].read_text() == cr.random_markdown(obj)
    assert {r["controller"] for r in obj["results"]} == {k["name"] for k in obj["controllers"]}
    assert len(obj["controllers"]) == 2 * len(cr.LAWS) + len(cr.MPC_VARIANTS)


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--suite", "random", "--cases", "2"], "--cases"),
        (["--suite", "random", "--cases", "100000"], "--cases"),
        (["--suite", "random", "--seed", "-1"], "--seed"),
        (["--cases", "30"], "--cases"),  # the named suite has fixed cases
        (["--seed", "3"], "--seed"),
        (["--suite", "random", "--mpc", "mpc-nope"], "--mpc"),
        (["--suite", "random", "--mpc", "mpc-rti-blf,mpc-rti-blf"], "--mpc"),
        (["--mpc", "mpc-rti-blf"], "--mpc"),
        (["--suite", "random", "--dask", "local:0"], "--dask"),
        (["--suite", "random", "--dask", "local:two"], "--dask"),
        (["--dask", "local:2"], "--dask"),  # the named suite runs in the process
        (["--suite", "random", "--dask", "127.0.0.1:9"], "--dask"),  # refused at once (runner.check_dask)
    ],
)
def test_cli_refuses_bad_random_settings_before_any_work(argv, option, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["compare", *argv, "--out", str(out)]) == 2
    assert f"[{option}]" in capsys.readouterr().err
    assert not out.exists()


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    """The reduced suite (3 cases: one tunes, two test) run here, without a store."""
    out = tmp_path_factory.mktemp("reduced")
    cr.write_random(out, cases=3, seed=5, bars=False, store=False)
    assert not (out / cr.STORE).exists()
    return out


@pytest.mark.slow
def test_dask_local_cluster_matches_local_run(reduced, tmp_path):
    """--dask local:2 (a LocalCluster of 2 workers): the law chunks and MPC runs on the workers, the same results.

    The laws (and so the tuning) are bit-identical: the same scalar C code per run; so are the MPC runs,
    which no wall-clock limit ends (``[mpc] max_solve_time = 0``: iteration limits only), however loaded
    the 2 workers are: every row and both files equal the local run's.
    """
    pytest.importorskip("distributed")
    cr.write_random(tmp_path, cases=3, seed=5, bars=False, dask="local:2")
    a, b = (json.loads((d / cr.FILES[0]).read_text()) for d in (reduced, tmp_path))
    assert a["cases"] == b["cases"] and a["tuning"] == b["tuning"] and a["controllers"] == b["controllers"]
    sa, sb = a["saturating"], b["saturating"]
    assert sa["tuning"] == sb["tuning"] and sa["controllers"] == sb["controllers"]

    def rows(o):  # every run: the ideal plant's, the saturating plant's, each noise seed's
        out = {("ideal", r["case"], r["controller"]): r for r in o["results"]}
        out |= {("saturating", r["case"], r["controller"]): r for r in o["saturating"]["results"]}
        return out | {("noisy", r["case"], r["controller"], r["seed"]): r for r in o["saturating"]["noisy_results"]}

    rows_a, rows_b = rows(a), rows(b)
    assert rows_a.keys() == rows_b.keys()
    for key, ra in rows_a.items():
        assert ra == rows_b[key], key
    assert (tmp_path / cr.FILES[1]).read_bytes() == (reduced / cr.FILES[1]).read_bytes()
    assert list((tmp_path / cr.STORE).glob("mpc-*.json")), "the MPC runs were not stored"


@pytest.mark.slow
def test_killed_run_resumes_from_its_store(reduced, tmp_path, monkeypatch):
    """A run interrupted after its first MPC run writes no report but keeps its finished runs; the rerun
    runs only the rest (no law chunk again) and writes the same bytes as an uninterrupted run."""
    from wheelbot_cas.sim.ensembles import runner

    real_row, calls = cr._mpc_row, []

    def interrupted(*job):
        if calls:
            raise KeyboardInterrupt
        calls.append(job[0].name)
        return real_row(*job)

    monkeypatch.setattr(cr, "_mpc_row", interrupted)
    with pytest.raises(KeyboardInterrupt):
        cr.write_random(tmp_path, cases=3, seed=5, bars=False)
    assert not any((tmp_path / f).exists() for f in cr.FILES)
    assert len(list((tmp_path / cr.STORE).glob("mpc-*.json"))) == 1
    chunks, mpc_runs = [], []
    real_chunk = runner.run_chunk
    monkeypatch.setattr(runner, "run_chunk", lambda c, threads=1: chunks.append(c) or real_chunk(c, threads))
    monkeypatch.setattr(cr, "_mpc_row", lambda *job: mpc_runs.append(job) or real_row(*job))
    cr.write_random(tmp_path, cases=3, seed=5, bars=False)
    # the ideal plant's chunks and its first MPC run are not run again (the saturating section had not started)
    assert all(not c.scenario.plant.ideal for c in chunks)
    ideal = [job[0].name for job in mpc_runs if len(job) == 2]
    assert len(ideal) == 1 and ideal[0] != calls[0]
    for name in cr.FILES[:2]:
        assert (tmp_path / name).read_bytes() == (reduced / name).read_bytes(), name


def test_mpc_store_ignores_torn_and_foreign_files(tmp_path):
    case = cr.random_cases(1, 0)[0]
    st = cr._MPCStore(tmp_path)
    job = (case, "mpc-rti-blf")
    assert st.load(job) is None
    row = {k: None for k in cr.RESULT_KEYS[2:]}
    st.save(job, row)
    assert st.load(job) == row and st.load((case, "mpc-ipopt-blf")) is None
    # a plant is part of the key, and its rows carry the plant keys
    sat = (case, "mpc-rti-blf", {"saturate": True})
    assert st.load(sat) is None
    st.save(sat, row)
    assert st.load(sat) is None  # the ideal plant's keys only: foreign for a plant run
    st.save(sat, {**row, **{k: 0.0 for k in cr.PLANT_ROW_KEYS}})
    assert set(st.load(sat)) == set(cr.RESULT_KEYS[2:] + cr.PLANT_ROW_KEYS) and st.load(job) == row
    path = st._path(job)
    path.write_text('{"outcome": ')  # torn
    assert st.load(job) is None
    path.write_text('{"other": 1}')  # foreign
    assert st.load(job) is None
