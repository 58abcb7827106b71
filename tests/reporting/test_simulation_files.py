"""The files of one simulation: the CSV holds the exact doubles, every file the documented mode."""

from __future__ import annotations

import csv
import dataclasses
import os
import stat

import numpy as np

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.reporting.simulation_files import CSV_COLUMNS, write_simulation
from wheelbot_cas.simulation import simulate


def _short_run():
    sc = load_scenario("fig06-start1")
    return simulate(dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, t_final=3.0)))


def test_csv_round_trips_every_sample_to_the_same_doubles(tmp_path):
    res = _short_run()
    write_simulation(res, tmp_path)
    with open(tmp_path / f"{res.scenario.name}.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == CSV_COLUMNS
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    tr = res.trajectory
    want = np.column_stack([getattr(tr, c) for c in CSV_COLUMNS])
    assert data.shape == want.shape and data.shape[0] == 301
    assert np.array_equal(data, want)  # bit for bit: 17 significant digits round-trip a double


def test_output_files_get_mode_0666_minus_the_umask(tmp_path):
    res = _short_run()
    old = os.umask(0o027)
    try:
        paths = write_simulation(res, tmp_path / "out")
    finally:
        os.umask(old)
    for p in paths:
        assert stat.S_IMODE(p.stat().st_mode) == 0o640, p.name  # 0o666 & ~0o027
