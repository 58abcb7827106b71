"""The certified V̇ map (verify/vdot_map.py, reporting/vdot_map.py): sound statuses, committed output regenerates."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wheelbot_cas.verify import claims, vdot_map
from wheelbot_cas.verify.claims import common

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def small():
    return vdot_map.vdot_map(1, max_boxes=1500)


def _vdot_at(points):
    """V̇ of the graph in double precision at (x, y, e_psi) rows (through the map's own domain)."""
    dom = vdot_map._domain(1)
    G = dom.compose(common.fn("vdot_n1", claims.vdot_law(1)))
    cols = [points[:, 0], points[:, 1], points[:, 2]] + [np.full(len(points), float(lo)) for _, lo, _ in dom.box[3:]]
    return np.array(G.map(len(points))(*cols)).ravel()


def test_fractions_cover_the_box(small):
    f = small["fractions"]
    assert set(f) == set(vdot_map.STATUSES)
    assert 1 - 1e-5 <= sum(f.values()) <= 1
    assert f["proved"] > 0 and f["positive"] > 0
    assert sum(small["counts"].values()) == len(small["cells"])


def test_statuses_agree_with_the_graph_at_points(small):
    rng = np.random.default_rng(0)
    for x0, x1, y0, y1, e0, e1, status in small["cells"]:
        pts = np.column_stack([rng.uniform(a, b, 8) for a, b in ((x0, x1), (y0, y1), (e0, e1))])
        v = _vdot_at(pts)
        if status == "proved":
            assert (v <= 1e-12).all(), (x0, y0, e0, v.max())
    positive = [c for c in small["cells"] if c[6] == "positive"]
    centres = np.array([[(c[0] + c[1]) / 2, (c[2] + c[3]) / 2, (c[4] + c[5]) / 2] for c in positive])
    assert (np.abs(centres[:, 2]) > math.pi / 2).all()  # V̇ = −tanh(K1 d_s p) d_s u_max cos e_ψs > 0 needs cos < 0


@pytest.mark.slow
def test_committed_vdot_map_is_what_the_code_regenerates(tmp_path):
    from wheelbot_cas.reporting.vdot_map import write_vdot_map

    write_vdot_map(tmp_path)
    committed = ROOT / "symbolic" / "vdot-map" / "vdot-map.json"
    assert json.loads(committed.read_text()) == json.loads((tmp_path / "vdot-map" / "vdot-map.json").read_text())
    assert committed.read_text() == (tmp_path / "vdot-map" / "vdot-map.json").read_text()
