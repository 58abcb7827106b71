"""A certified map of where V̇ ≤ 0 along the avoidance law (22): the plane × heading error in boxes.

The paper's final step after (30), V̇ = −tanh[K₁ d_s p(e_ψs)] d_s u_max cos e_ψs ≤ 0, is refuted for
|e_ψs| > π/2 (claim ``eq_vdot_final``). This map shows where it does hold, certified: V̇ is the
closed-loop derivative of the BLF (21) along the law (22) taken from the graph
(:func:`claims.vdot_law`, as the claims build it), Table 1 with one obstacle at (4, 4), target at the
origin, n = 1 and 2. The box x, y ∈ :data:`EXTENT`, e_ψs ∈ [−fl(π), fl(π)] (heading ψ = ψ_s − e_ψs, ψ_s from
the graph) is bisected by the interval prover (:func:`intervals.prove_inequality`, breadth first, a
fixed box budget); each final box is

* ``proved`` — V̇ ≤ 0 on the whole box (interval arithmetic),
* ``positive`` — V̇ > 0 at a certified point of the box (interval arithmetic shows V̇ > 0 on the whole
  box, or at its centre by :func:`intervals.certify_positive`),
* ``undecided`` — neither, within the budget (boxes across V̇ = 0, e.g. |e_ψs| = π/2, and around the
  singular points: the obstacle's centre, the target and the saddle of V where ψ_s is undefined).

Volume fractions are exact from the bisection, rounded to 6 digits: down for ``proved`` and ``positive``, up for
``undecided`` (a proved or positive share is never overstated, an undecided one never understated).
Deterministic: the prover is pure-Python multiple precision and its budget counts boxes, not seconds.
"""

from __future__ import annotations

import math
from fractions import Fraction

from mpmath import libmp

from wheelbot_cas.base.directed import round_down, round_up
from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import certificates, checkers, claims
from wheelbot_cas.verify.claims import common

__all__ = ["EXTENT", "MAX_BOXES", "ORDERS", "STATUSES", "vdot_map", "vdot_maps"]

#: the plane's square (m): target at the origin, obstacle at (4, 4)
EXTENT = (-1.0, 9.0)
#: bisection budget per switch order n (evaluated boxes)
MAX_BOXES = 6000
#: switch orders mapped (Table 1 has n = 1; n = 2 as asked by the issue)
ORDERS = (1, 2)
STATUSES = ("proved", "positive", "undecided")


def _domain(n: int) -> checkers.Domain:
    psi_s = common.fn("psi_s", common.avoidance_outputs(n)[4])
    xi, yi = common.OBSTACLE

    def inputs(v):
        out = {**common.TABLE1, "x_i": xi, "y_i": yi, **v}
        out["psi"] = psi_s(*[out[psi_s.name_in(i)] for i in range(psi_s.n_in())]) - v["e_psi"]
        return out

    box = (("x", *EXTENT), ("y", *EXTENT), ("e_psi", -math.pi, math.pi))
    text = (
        f"robot anywhere in x, y ∈ [{EXTENT[0]:g}, {EXTENT[1]:g}] m with heading error e_ψs ∈ [−fl(π), fl(π)] "
        f"(ψ = ψ_s − e_ψs); Table 1, n = {n}, obstacle at (4, 4), target at the origin. Excluded: nothing; "
        "boxes around the singular points stay undecided; not mapped: the 1.2e-16 between fl(π) and π at each end "
        "(the volume fractions are exact dyadic fractions of the double box)."
    )
    return checkers.Domain(f"plane-n{n}", common.with_exact_pi(box), inputs, text)


def _floats(cell, inward: bool = False) -> list[float] | None:
    """The cell's x, y, e_ψs ranges as doubles: outward (an undecided cell is never shown smaller), or ``inward``
    (a proved or positive cell is never shown larger than what was proved; None when a range holds no double)."""
    out = []
    for a, b in cell[:3]:
        r = intervals.to_floats_inward((a, b)) if inward else intervals.to_floats((a, b))
        if r is None:
            return None
        out += list(r)
    return out


def _q(v) -> Fraction:
    return Fraction(*libmp.to_rational(v))


def _volume(cell, root) -> Fraction:
    """The cell's volume as a fraction of the domain's box (exact: the endpoints are dyadic)."""
    v = Fraction(1)
    for (a, b), (lo, hi) in zip(cell[:3], root, strict=True):
        v *= (_q(b) - _q(a)) / (hi - lo)
    return v


def vdot_map(n: int, max_boxes: int = MAX_BOXES) -> dict:
    """The certified map for switch order ``n``: cells (x_lo, x_hi, y_lo, y_hi, e_lo, e_hi, status) and fractions."""
    dom = _domain(n)
    g = common.fn(f"vdot_n{n}", claims.vdot_law(n))
    with certificates.collect() as log:
        ev = intervals.prove_inequality(g, dom, max_boxes=max_boxes, max_work=max_boxes * 10**6, monotonicity=False)
    (rec,) = log
    G = rec["function"]
    root = [(Fraction(float(lo)), Fraction(float(hi))) for _, lo, hi in dom.box[:3]]
    cells, vol = [], dict.fromkeys(STATUSES, Fraction(0))
    groups = (("proved", rec["proved_cells"]), ("positive", rec["violated_cells"]), ("open", rec["open_cells"]))
    for status, group in groups:
        for cell in group:
            if status == "open":
                status_ = "positive" if intervals.certify_positive(G, _centre(cell, dom), precs=(200,)) else "undecided"
            else:
                status_ = status
            shown = _floats(cell, inward=status_ != "undecided")
            if shown is None:  # a proved/positive cell too thin to hold a double range: shown (and counted) undecided
                status_, shown = "undecided", _floats(cell)
            cells.append([*shown, status_])
            vol[status_] += _volume(cell, root)
    cells.sort(key=lambda c: (c[4], c[2], c[0], c[5], c[3], c[1]))
    return {
        "n": n,
        "domain": dom.describe(),
        "vdot": "dV/dt of the BLF (21) along the law (22), from the graph (claims.vdot_law)",
        "prover": {k: ev[k] for k in ("method", "boxes", "budget")},
        "fractions": {s: (round_up if s == "undecided" else round_down)(vol[s], 6) for s in STATUSES},
        "counts": {s: sum(c[6] == s for c in cells) for s in STATUSES},
        "cells": cells,
    }


def _centre(cell, dom) -> list:
    """The centre of a cell as doubles of the box variables, the fixed inputs (the exact π) as the domain fixes them."""
    out = []
    for (a, b), (_, lo, hi) in zip(cell, dom.box, strict=True):
        out.append(lo if lo == hi else float((_q(a) + _q(b)) / 2))
    return out


def vdot_maps(max_boxes: int = MAX_BOXES, progress=None) -> list[dict]:
    """:func:`vdot_map` for every n of :data:`ORDERS`."""
    out = []
    for n in ORDERS:
        m = vdot_map(n, max_boxes)
        if progress:
            f = m["fractions"]
            progress(
                f"  n = {n}: proved {f['proved']:.4f}, positive {f['positive']:.4f}, undecided {f['undecided']:.4f}"
            )
        out.append(m)
    return out
