"""Branch pinning in ``check_identity``: branch combinations only a clamp's ties can hold.

A clamp ``fmin(fmax(χ², χ_b²), χ_a²)`` read on χ = χ_b + s·w has branch conditions such as
s·w·(2χ_b + s·w) ≥ 0 whose boundary (s = 0) crosses the boxes of the branch cover forever; a
combination of outcomes that only the tie s = 0 can hold (``χ ≥ χ_b`` true and ``χ > χ_b`` false)
has a difference that is not 0 as a formula. Pinning divides out the factors of known strict sign
(w > 0, 2χ_b + s·w > 0 on a sub-box), finds s = 0 and reduces the difference on that slice. These
tests check that true identities with that structure are proved and false ones — wrong exactly on
the tie — never are (they are refuted at a point of the slice), and pin the verdict of the paper's
``dh_lambda`` (below (20)) for n = 1, 2, 3.
"""

from fractions import Fraction

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import branches
from wheelbot_cas.verify import check_identity

#: the switch domain's shape (χ = χ_b + s·w): the ties s = 0 and s = 1 are inside the box, not at a
#: sampled corner or face centre, so only the branch analysis can find them
BOX = {"chi_b": (0.5, 1.5), "w": (0.25, 2.0), "s": (-0.4, 1.3)}
TIES = [(1.0, 1.0, 0.0), (1.0, 1.125, 0.0), (0.75, 0.5, 1.0), (1.25, 1.5, 1.0)]


def _pair(build):
    v = {n: ca.SX.sym(n) for n in BOX}
    lhs, rhs = build(v["chi_b"], v["w"], v["chi_b"] + v["s"] * v["w"])
    syms = [v[n] for n in BOX]
    return (
        ca.Function("lhs", syms, [ca.SX(lhs)], list(BOX), ["out"]),
        ca.Function("rhs", syms, [ca.SX(rhs)], list(BOX), ["out"]),
    )


def _strict_vs_closed(one):
    def build(cb, w, chi):
        d2 = (chi - cb) ** 2 if not one else 1
        return ca.if_else(chi > cb, d2, 0), ca.if_else(chi >= cb, d2, 0)

    return build


def _switch_like(g_of, gp_of):
    """lhs: the band formula 2χ g'(χ²) on χ_b ≤ |χ| ≤ χ_a (0 outside); rhs: AD of g(clamp(χ²)) as (19) is built."""

    def build(cb, w, chi):
        ca_ = cb + w
        x = ca.SX.sym("x")
        u = ca.fmin(ca.fmax(x**2, cb**2), ca_**2)
        h = ca.if_else(x**2 >= ca_**2, 0, g_of(u, cb, ca_))
        rhs = ca.substitute(ca.jacobian(h, x), x, chi)
        a = ca.fabs(chi)
        lhs = ca.if_else(ca.logic_and(a >= cb, a <= ca_), 2 * chi * gp_of(chi**2, cb, ca_), 0)
        return lhs, rhs

    return build


#: g'(χ_b²) = g'(χ_a²) = 0, as for the paper's h: the band formula and AD agree also at the ties
SMOOTH = _switch_like(
    lambda u, b, a: (u - b**2) ** 2 * (a**2 - u) ** 2,
    lambda u, b, a: 2 * (u - b**2) * (a**2 - u) ** 2 - 2 * (u - b**2) ** 2 * (a**2 - u),
)
#: a linear ramp: at the ties AD takes half of fmax's derivative (CasADi) and if_else's 0, the band formula all
RAMP = _switch_like(lambda u, b, a: (a**2 - u) / (a**2 - b**2), lambda u, b, a: -1 / (a**2 - b**2) + 0 * u)


def _differs_at_a_tie(lhs, rhs) -> bool:
    return any(abs(float(lhs(*t)) - float(rhs(*t))) > 1e-12 for t in TIES)


def _really_differs(lhs, rhs, point) -> bool:
    p = [point[n] for n in BOX]
    return abs(float(lhs(*p)) - float(rhs(*p))) > 1e-12


def test_ground_truth_of_the_cases():
    """The false cases differ at a tie (and only the branch analysis can reach it); the true ones agree there."""
    assert not _differs_at_a_tie(*_pair(_strict_vs_closed(False)))
    assert _differs_at_a_tie(*_pair(_strict_vs_closed(True)))
    assert not _differs_at_a_tie(*_pair(SMOOTH))
    assert _differs_at_a_tie(*_pair(RAMP))


def test_a_tie_pinned_to_a_slice_where_the_difference_vanishes_is_proved():
    lhs, rhs = _pair(_strict_vs_closed(False))
    r = check_identity(lhs, rhs, BOX)
    assert r.verdict == "proved", r.evidence
    pin = r.evidence["branch_pinning"]
    assert pin["settled"] == pin["combinations"] >= 1
    assert any("s = 0" in d["pinned"] for d in pin["detail"])


def test_a_false_identity_wrong_only_on_the_tie_is_refuted_on_the_slice():
    lhs, rhs = _pair(_strict_vs_closed(True))  # 1 for χ > χ_b vs 1 for χ ≥ χ_b: differ exactly at s = 0
    r = check_identity(lhs, rhs, BOX)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["s"] == 0.0 and _really_differs(lhs, rhs, r.counterexample)
    assert r.evidence["branch_pinning"]["settled"] < r.evidence["branch_pinning"]["combinations"]


def test_switch_like_identity_true_at_the_ties_is_proved():
    r = check_identity(*_pair(SMOOTH), BOX)
    assert r.verdict == "proved", r.evidence
    assert r.evidence["branch_pinning"]["undecided_volume_fraction"] == 0.0


def test_switch_like_identity_false_at_the_ties_is_never_proved():
    """Same branch structure as dh_lambda (clamp, if_else, |χ| band); wrong only at χ = χ_b and χ = χ_a."""
    lhs, rhs = _pair(RAMP)
    r = check_identity(lhs, rhs, BOX)
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["s"] in (0.0, 1.0) and _really_differs(lhs, rhs, r.counterexample)


# -- the reduction of conditions by strict signs ------------------------------------------------------------
x, y, s, w, cb = sympy.symbols("x y s w chi_b", real=True)
NEG, NONPOS, ZERO, NONNEG, POS = (
    branches._NEG,
    branches._NONPOS,
    branches._ZERO,
    branches._NONNEG,
    branches._POS,
)


def test_factors_of_strict_sign_on_the_box_are_divided_out():
    signs = {w: 1, 2 * cb + s * w: 1}
    out = branches.sign_reduced([(s * w * (2 * cb + s * w), NONNEG), (-s * w, NONPOS)], lambda f: signs.get(f))
    assert branches.keyed(out) == {s: (0, True, sympy.oo, False)}


def test_a_factor_only_known_nonnegative_is_not_divided_out():
    """On a box where 2χ_b + s·w ≥ 0 may be 0 (a corner tie) its sign is unknown: the condition must stay."""
    cond = [(s * w * (2 * cb + s * w), NEG)]
    out = branches.sign_reduced(cond, lambda f: 1 if f == w else None)
    assert sympy.expand(out[0][0]) == sympy.expand(s * (2 * cb + s * w)) and out[0][1] == NEG


def test_signs_the_conditions_require_reduce_the_others_but_not_themselves():
    out = branches.sign_reduced([(x * y, NONNEG), (x, NEG)], lambda f: None)
    assert (x, NEG) in out  # x < 0 is kept (not divided by its own sign into a tautology)
    assert branches.keyed(out) == {x: (-sympy.oo, False, 0, False), y: (-sympy.oo, False, 0, True)}


def test_a_strict_product_makes_its_factors_nonzero():
    """x·y < 0, x ≥ 0, y ≥ 0 is empty: x·y < 0 makes x ≠ 0, so x > 0 divides out and y < 0 contradicts y ≥ 0."""
    assert branches.keyed(branches.sign_reduced([(x * y, NEG), (x, NONNEG), (y, NONNEG)], lambda f: None)) is None
    # without the strict product nothing is contradictory
    assert branches.keyed(branches.sign_reduced([(x * y, NONPOS), (x, NONNEG), (y, NONNEG)], lambda f: None))


# -- the paper's claim ----------------------------------------------------------------------------------------
@pytest.mark.slow
def test_dh_lambda_is_proved_for_n_1_2_3():
    from wheelbot_cas.verify import claims

    r = claims.by_id("dh_lambda").run(claims.Context())
    assert r.verdict == "proved", r.evidence
    for n in (1, 2, 3):
        ev = r.evidence[f"n={n}"]
        assert ev["verdict"] == "proved"
        pin = ev["branch_pinning"]
        assert pin["settled"] == pin["combinations"] and pin["undecided_volume_fraction"] == 0.0
        pinned = {k for d in pin["detail"] for k in d["pinned"]}
        assert {"s = 0", "s = 1"} <= pinned  # the clamp's ties χ = χ_b and χ = χ_a


# -- the branch-pinning certificate and its replay in arb ------------------------------------------------------
def _certified(build):
    import json

    from wheelbot_cas.verify import certificates

    with certificates.collect() as log:
        r = check_identity(*_pair(build), BOX)
    assert r.verdict == "proved"
    (doc,) = certificates.documents({"toy": log}).values()
    return json.loads(json.dumps(doc)), log.pinning[0]


def test_pinning_certificate_replays_in_arb():
    from wheelbot_cas.verify import certificates

    doc, rec = _certified(_strict_vs_closed(False))
    assert doc["format"] == certificates.PIN_FORMAT and doc["id"] == "toy-pin0"
    out = certificates.replay_pinning(doc, rec)
    assert out["boxes"] == sum(len(c["leaves"]) for c in doc["combinations"]) >= 1
    assert any(e["by"] == "pinned: s = 0" for c in doc["combinations"] for e in c["leaves"])


def test_tampered_pinning_certificates_are_rejected():
    import copy

    from wheelbot_cas.verify import certificates

    doc, rec = _certified(_strict_vs_closed(False))
    k = next(i for i, c in enumerate(doc["combinations"]) if any(e["by"].startswith("pinned") for e in c["leaves"]))

    def rejected(change) -> bool:
        d = copy.deepcopy(doc)
        change(d)
        try:
            certificates.replay_pinning(d, rec)
        except certificates.ReplayError:
            return True
        return False

    def drop_cell(d):
        leaves = d["combinations"][k]["leaves"]
        leaves.pop(next(j for j, e in enumerate(leaves) if e["by"].startswith("pinned")))

    def other_slice(d):
        e = next(e for e in d["combinations"][k]["leaves"] if e["by"].startswith("pinned"))
        e["by"] = "pinned: s = 1"

    def shrink_cell(d):
        e = d["combinations"][k]["leaves"][0]
        lo, hi = (certificates.parse_dyadic(t) for t in e["cell"]["2"])
        e["cell"]["2"][1] = certificates.dyadic_text((lo + hi) / 2)

    def hide_a_step(d):
        d["not_replayed"] = d["not_replayed"][1:]

    def other_tape(d):
        d["tape_sha256"] = "0" * 64

    def wider_hull(d):
        d["combinations"][k]["hull"]["2"][1] = certificates.dyadic_text(Fraction(3, 2))

    for change in (drop_cell, other_slice, shrink_cell, hide_a_step, other_tape, wider_hull):
        assert rejected(change), change.__name__
    assert not rejected(lambda d: None)
    # another identity's record (the smooth switch) is not this certificate's
    _, other = _certified(SMOOTH)
    try:
        certificates.replay_pinning(doc, other)
        raise AssertionError("a certificate replayed against another identity")
    except certificates.ReplayError:
        pass
