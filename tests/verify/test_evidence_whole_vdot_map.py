"""The whole V̇ map record at a small box budget (issue 17 item 5, verify/ part A).

vdot_map(1, 40): every key, the prover's budget from the arguments, the counts equal to the cells listed per
status, the fractions equal to the cells' own volumes (rounded to the safe side), the cells inside the box and in
the documented order; vdot_maps' progress line built from the fractions.
"""

from __future__ import annotations

import math
from fractions import Fraction

import pytest

from wheelbot_cas.verify import vdot_map as vm

BOXES = 40


@pytest.fixture(scope="module")
def m1():
    return vm.vdot_map(1, BOXES)


def test_vdot_map_whole_record(m1):
    assert set(m1) == {"n", "domain", "vdot", "prover", "fractions", "counts", "cells"}
    assert m1["n"] == 1
    assert m1["domain"] == vm._domain(1).describe() and m1["domain"]["name"] == "plane-n1"
    assert m1["vdot"] == "dV/dt of the BLF (21) along the law (22), from the graph (claims.vdot_law)"
    assert set(m1["prover"]) == {"method", "boxes", "budget"}
    # the budget is the argument: 40 boxes, 40·10⁶ work; the prover stops at it
    assert m1["prover"]["budget"] == {"max_boxes": BOXES, "max_work": BOXES * 10**6}
    assert 1 <= m1["prover"]["boxes"] <= BOXES
    assert m1["prover"]["method"].startswith("interval arithmetic on the SX tape")
    cells = m1["cells"]
    assert all(len(c) == 7 and c[6] in vm.STATUSES for c in cells)
    # counts: the cells listed per status, all statuses present as keys
    assert m1["counts"] == {s: sum(c[6] == s for c in cells) for s in vm.STATUSES}
    assert sum(m1["counts"].values()) == len(cells)
    # cells inside the double box, each range non-empty
    (x0, x1), (y0, y1) = vm.EXTENT, vm.EXTENT
    for c in cells:
        assert x0 <= c[0] < c[1] <= x1 and y0 <= c[2] < c[3] <= y1 and -math.pi <= c[4] < c[5] <= math.pi
    # the documented order: e_ψs low end, then y, then x, then the high ends
    assert cells == sorted(cells, key=lambda c: (c[4], c[2], c[0], c[5], c[3], c[1]))
    # fractions: each status's cells' volume over the box's (the ends here are dyadic fractions of the doubles, so
    # the shown doubles are the exact ends), rounded down for proved/positive and up for undecided, to 6 digits
    root = (Fraction(x1) - Fraction(x0)) * (Fraction(y1) - Fraction(y0)) * 2 * Fraction(math.pi)
    for s in vm.STATUSES:
        vol = (
            sum(
                (
                    (Fraction(c[1]) - Fraction(c[0]))
                    * (Fraction(c[3]) - Fraction(c[2]))
                    * (Fraction(c[5]) - Fraction(c[4]))
                    for c in cells
                    if c[6] == s
                ),
                Fraction(0),
            )
            / root
        )
        f = m1["fractions"][s]
        if s == "undecided":
            assert vol <= Fraction(f) < vol + Fraction(1, 10**6)
        else:
            assert vol - Fraction(1, 10**6) < Fraction(f) <= vol
    total = sum(m1["fractions"].values())
    assert 1 - 3e-6 <= total <= 1 + 3e-6


def test_vdot_maps_progress_lines(monkeypatch):
    # each order's line: the three fractions to 4 decimals, in the order proved, positive, undecided
    calls = []

    def fake(n, max_boxes):
        calls.append((n, max_boxes))
        return {"n": n, "fractions": {"proved": 0.5 / n, "positive": 0.125, "undecided": 0.37501}}

    monkeypatch.setattr(vm, "vdot_map", fake)
    lines: list[str] = []
    out = vm.vdot_maps(7, progress=lines.append)
    assert calls == [(n, 7) for n in vm.ORDERS] and [o["n"] for o in out] == list(vm.ORDERS)
    assert lines == [f"  n = {n}: proved {0.5 / n:.4f}, positive 0.1250, undecided 0.3750" for n in vm.ORDERS]
    assert vm.vdot_maps(7) == out  # no progress: the same maps, nothing said
