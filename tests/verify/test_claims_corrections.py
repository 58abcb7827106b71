"""The corrected forms of refuted formulas, checked by the same checkers (the audit's ``correct`` step).

Issue 17 item 5: a claim's ``correct`` runs only when the audit refutes it, so only the byte-compared audit
reached these. Each expected verdict follows from the correction's mathematics, not from a run:

* (7) corrected is −∇ of the graph's Khatib potential (6) written out: an identity, so *proved*;
* h of (19) with n ≥ 2 has continuous first and second derivatives at χ_b and χ_a (its derivatives of order < n
  vanish at both ends of the band), so the C² claim holds for n = 2 and 3: *proved*;
* e_ψ = wrap(α − ψ) = atan2(sin, cos) lies in [−π, π] by the range of atan2: neither bound can be refuted;
* (17)'s corrected bound on |e_ψ| ≤ π/4: not refuted (the correction's derivation).
"""

from wheelbot_cas.verify.claims import fields, positioning


def test_eq7_corrected_force_is_the_gradient_identity():
    r = fields._eq7_correct(None)
    assert r.verdict == "proved"
    assert r.evidence["symbolic"].startswith("difference reduced to 0 by sympy")


def test_h_is_c2_for_n_2_and_3():
    r = fields._h_smooth_correct(None)
    assert r.verdict == "proved" and list(r.evidence) == ["n=2", "n=3"]
    for n in (2, 3):
        ev = r.evidence[f"n={n}"]
        assert ev["verdict"] == "proved"
        assert ev["claimed_order"] == 2 and ev["order_found"] >= 2 and ev["variable"] == "chi"
        assert [b["breakpoint"] for b in ev["breakpoints"]] == [1.0, 2.0]  # χ_b, χ_a of Table 1


def test_wrapped_heading_error_is_within_pi():
    r = positioning._eq4_correct(None)
    assert list(r.evidence) == ["upper", "lower"]
    for ev in r.evidence.values():
        assert ev["verdict"] in ("proved", "holds-numerically")
        assert ev["max_g"] <= 0 and "counterexample" not in ev


def test_eq17_corrected_bound_is_not_refuted():
    r = positioning._eq17_correct(None)
    assert r.verdict in ("proved", "holds-numerically")
    # tight at |e_ψ| = π/4 (max g = 0 there): the double screen sees rounding, the high-precision value is ≤ 0
    assert float(r.evidence["max_g_hp"]) <= 0 and "counterexample" not in r.evidence
    assert r.evidence["domain"]["box"]["e_psi"] == [-0.785398, 0.785398]
