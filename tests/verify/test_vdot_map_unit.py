"""The certified V̇ map's helpers and its per-order driver (verify/vdot_map.py) on a tiny budget.

Issue 17 item 5: the map was reached only by the committed-map regeneration (slow, byte-compared). The cells of
a bisection tile the domain's box exactly, so their volumes (exact dyadic fractions) add up to 1; the fractions
are rounded *down* to 6 significant digits (module docstring), so they add up to at most 1 and each is within
1e-6 relative of the exact volume below it.
"""

import math
from fractions import Fraction

import pytest
from mpmath import mpf

from wheelbot_cas.verify import vdot_map


def _raw(x):
    return mpf(float(x))._mpf_


def test_volume_and_centre_of_a_cell_are_exact():
    root = [(Fraction(-1), Fraction(9)), (Fraction(-1), Fraction(9)), (Fraction(-4), Fraction(4))]
    cell = [(_raw(-1), _raw(4)), (_raw(4), _raw(9)), (_raw(0), _raw(1))]  # the prover's raw mpmath ends
    # (5/10) · (5/10) · (1/8)
    assert vdot_map._volume(cell, root) == Fraction(1, 32)
    assert vdot_map._volume([(_raw(a), _raw(b)) for a, b in root], root) == 1
    assert vdot_map._q(_raw(0.75)) == Fraction(3, 4)
    dom = vdot_map._domain(1)
    full = [(_raw(float(lo)), _raw(float(hi))) for _, lo, hi in dom.box]
    centre = vdot_map._centre(full, dom)
    assert centre[:2] == [4.0, 4.0]  # the middle of [-1, 9]
    assert centre[2] == pytest.approx(0.0, abs=1e-15)
    assert centre[3:] == [lo for _, lo, _ in dom.box[3:]]  # fixed inputs as the domain fixes them


def test_the_domain_is_the_stated_box():
    for n in vdot_map.ORDERS:
        dom = vdot_map._domain(n)
        assert dom.name == f"plane-n{n}"
        names = [b[0] for b in dom.box[:3]]
        assert names == ["x", "y", "e_psi"]
        assert [float(v) for v in dom.box[0][1:]] == list(vdot_map.EXTENT) == [float(v) for v in dom.box[1][1:]]
        assert float(dom.box[2][1]) == -math.pi and float(dom.box[2][2]) == math.pi
        assert f"n = {n}" in dom.describe()["description"] and "x, y ∈ [-1, 9] m" in dom.describe()["description"]


@pytest.fixture(scope="module")
def maps():
    lines = []
    return vdot_map.vdot_maps(max_boxes=120, progress=lines.append), lines


def test_maps_per_order_with_progress_lines(maps):
    out, lines = maps
    assert [m["n"] for m in out] == list(vdot_map.ORDERS) == [1, 2]
    assert len(lines) == 2
    for m, line in zip(out, lines, strict=True):
        f = m["fractions"]
        assert line == (
            f"  n = {m['n']}: proved {f['proved']:.4f}, positive {f['positive']:.4f}, undecided {f['undecided']:.4f}"
        )


def test_cells_tile_the_box_and_fractions_are_rounded_outward(maps):
    out, _ = maps
    for m in out:
        assert m["prover"]["boxes"] <= 120 and m["prover"]["budget"]["max_boxes"] == 120
        assert m["prover"]["budget"]["max_work"] == 120 * 10**6
        cells = m["cells"]
        assert m["counts"] == {s: sum(c[6] == s for c in cells) for s in vdot_map.STATUSES}
        # exact volumes of the cells (their ends are dyadic doubles) add up to the whole box
        w = [(-1.0, 9.0), (-1.0, 9.0), (-math.pi, math.pi)]
        vol = {s: Fraction(0) for s in vdot_map.STATUSES}
        for c in cells:
            v = Fraction(1)
            for (lo, hi), (a, b) in zip(((c[0], c[1]), (c[2], c[3]), (c[4], c[5])), w, strict=True):
                v *= (Fraction(hi) - Fraction(lo)) / (Fraction(b) - Fraction(a))
            vol[c[6]] += v
        assert sum(vol.values()) == pytest.approx(1, abs=1e-12)
        for s in vdot_map.STATUSES:
            shown = Fraction(repr(m["fractions"][s]))  # the decimal the file shows
            if s == "undecided":  # rounded up: the undecided volume is not understated
                assert vol[s] <= shown <= vol[s] * (1 + Fraction(1, 10**5))
            else:  # rounded down: a proved or certified-positive volume is not overstated
                assert vol[s] * (1 - Fraction(1, 10**5)) <= shown <= vol[s]
        keys = [(c[4], c[2], c[0], c[5], c[3], c[1]) for c in cells]
        assert keys == sorted(keys)
        for c in cells:
            if c[6] == "positive":  # V̇ > 0 needs cos e_ψs < 0 (−tanh(K1 d_s p) d_s u_max cos e_ψs)
                assert abs((c[4] + c[5]) / 2) > math.pi / 2
        assert m["vdot"].startswith("dV/dt of the BLF (21) along the law (22)")
        assert m["domain"] == vdot_map._domain(m["n"]).describe()


def test_each_fraction_is_rounded_towards_its_safe_side(monkeypatch):
    """Proved and positive volumes are shown rounded down, the undecided volume up (found in review: the undecided
    one was rounded down too). Every cell is given a volume of 1/3 of the box, so each status' exact volume is
    (its cells)/3, whose decimal never ends: the direction shows in the 6th digit."""
    monkeypatch.setattr(vdot_map, "_volume", lambda cell, root: Fraction(1, 3))
    m = vdot_map.vdot_map(1, max_boxes=60)
    for s in vdot_map.STATUSES:
        exact = Fraction(m["counts"][s], 3)
        shown = Fraction(repr(m["fractions"][s]))
        if m["counts"][s] % 3 == 0:
            assert shown == exact
        elif s == "undecided":
            assert exact < shown <= exact * (1 + Fraction(1, 10**5))
        else:
            assert exact * (1 - Fraction(1, 10**5)) <= shown < exact
    assert m["counts"]["positive"] % 3 and m["counts"]["undecided"] % 3  # both directions are exercised


def test_cells_are_shown_inward_when_proved_and_outward_when_undecided():
    """A proved or positive cell is never shown larger than what was proved, an undecided one never smaller: an end
    that is no double (1 + 2⁻⁶⁰, as a bisection of non-dyadic-aligned ends can give) is rounded toward the inside,
    resp. the outside, of the cell."""
    from mpmath import libmp

    end = libmp.mpf_add(_raw(1.0), libmp.from_man_exp(1, -60), 80)  # 1 + 2⁻⁶⁰ exactly: not a double
    cell = [(_raw(0), _raw(1)), (_raw(0), _raw(1)), (_raw(0), end)]
    out_hi = vdot_map._floats(cell)[5]
    in_hi = vdot_map._floats(cell, inward=True)[5]
    assert in_hi == 1.0 and out_hi == math.nextafter(1.0, math.inf)
    assert vdot_map._floats(cell, inward=True)[:5] == vdot_map._floats(cell)[:5] == [0.0, 1.0, 0.0, 1.0, 0.0]
    # a range that holds no double (strictly between two neighbours) cannot be shown inward
    lo = libmp.mpf_add(_raw(1.0), libmp.from_man_exp(1, -60), 80)
    hi = libmp.mpf_add(_raw(1.0), libmp.from_man_exp(1, -59), 80)
    assert vdot_map._floats([(lo, hi), (_raw(0), _raw(1)), (_raw(0), _raw(1))], inward=True) is None


def test_the_domain_says_it_stops_at_the_doubles_of_pi():
    for n in vdot_map.ORDERS:
        dom = vdot_map._domain(n)
        box = {b[0]: (b[1], b[2]) for b in dom.box}
        assert box["e_psi"] == (-math.pi, math.pi) and "e_ψs ∈ [−fl(π), fl(π)]" in dom.description
