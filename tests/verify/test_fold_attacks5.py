"""Adversarial tests of the verifier's soundness (session 11 review ``hunt5``): replay's coverage, search verdicts.

Each test states an attack and asserts the sound outcome. Ground truth is set up by the test itself (a claims.json
that records a proved inequality, a batch outcome with a planted failure), never computed by the code under test.
"""

import json
from fractions import Fraction
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import certificates, check_identity, check_inequality, checkers, search


# -- replay: a proved inequality in claims.json whose run, rebuilt from the graph, proves nothing ----------------------
def _folder(tmp_path, claims_doc, docs=()):
    """An output folder with ``claims.json`` = ``claims_doc`` and the certificate documents ``docs``."""
    cdir = tmp_path / "certificates"
    cdir.mkdir()
    for d in docs:
        (cdir / f"{d['id']}.json").write_text(json.dumps(d))
    index = {"format": certificates.FORMAT, "certificates": [{"id": d["id"], "claim": d["claim"]} for d in docs]}
    (cdir / "index.json").write_text(json.dumps(index))
    (tmp_path / "claims.json").write_text(json.dumps(claims_doc))
    return tmp_path


def test_replay_rejects_a_proved_inequality_of_claims_json_that_no_certificate_stands_for(tmp_path, monkeypatch):
    """claims.json records claim ``toy`` as proved by the interval prover (``proof.proved`` true), but the claim's run
    rebuilt from the graph proves no inequality and there is no certificate: README "Certificates and replay", step 1
    ("every proved inequality recorded in claims.json has its certificate"). The replay compared the certificates
    with the *rebuilt* run's proved calls only, so a stale or edited claims.json (the graph changed, the certificate
    files were removed) replayed with exit 0."""
    claims_doc = {
        "claims": [
            {"id": "toy", "verdict": "proved", "evidence": {"proof": {"proved": True, "method": "interval arithmetic"}}}
        ]
    }
    folder = _folder(tmp_path, claims_doc)
    rebuilt_calls = [SimpleNamespace(function=None, domain=None, chain=None, claim_chain=None, proved=False)]
    monkeypatch.setattr(certificates, "rebuild", lambda claim_ids, pinning=None: {c: rebuilt_calls for c in claim_ids})
    with pytest.raises(certificates.ReplayError, match="toy"):
        certificates.replay(folder)


# -- search: a failure the vm did not confirm is dropped as soon as a failure of another kind is confirmed ------------
def _outcome(M, chi_b):
    """Every run reached the target with clearance 2·χ_b (status 1)."""
    return search.SearchOutcome(
        status=np.ones(M, int),
        min_clearance=2.0 * np.asarray(chi_b, float),
        final_distance=np.zeros(M),
        t_reach=np.ones(M),
        steps=np.full(M, 10),
        runs=M,
        steps_total=10 * M,
    )


def test_an_unconfirmed_stall_keeps_convergence_open_when_a_collision_is_confirmed(monkeypatch):
    """The sampled runs hold a collision (run 0) and a stall (run 1); the vm confirms the collision and not the stall.
    Convergence (STALL_KINDS) then rests on an unconfirmed failure of its own kind: that is *inconclusive* when no
    collision is confirmed (``part_against``'s ``others``), and must stay so when one is — the search dropped the
    unconfirmed examples from its evidence whenever some failure was confirmed, and convergence came back
    ``holds-numerically`` although the search had met a stall it could not settle."""
    calls = []

    def simulate_runs(run, threads=None):
        o = _outcome(run.U.shape[0], run.values["chi_b"])
        calls.append(run)
        if len(calls) == 1:  # the sampled runs
            o.status[0], o.min_clearance[0] = 2, 0.0
            o.status[1] = 4
        return o

    def confirm(run, i, o, name):
        return None, {"confirmed": int(o.status[i]) == 2}

    monkeypatch.setattr(search, "simulate_runs", simulate_runs)
    monkeypatch.setattr(search, "_confirm", confirm)
    full = search._search(search.THM2, search.theorem2_runs, search.MIN_BUDGET, 0, None, False, 1, "family")
    assert full.verdict == "refuted"  # the confirmed collision
    assert [e["kind"] for e in full.evidence["counterexamples"]] == ["collision"]
    assert search.part_against(full, search.COLLISION_KINDS).verdict == "refuted"
    convergence = search.part_against(full, search.STALL_KINDS)
    assert convergence.verdict == "inconclusive", convergence.evidence


# -- check_bound_along: a NaN sample hid the run's excess ------------------------------------------------------------
def test_a_nan_sample_does_not_hide_an_excess_of_the_bound():
    """|x| ≤ 1 along run a with samples (NaN, 100): sample 1 exceeds the bound by 99. ``np.argmax`` of |x| − 1 returned
    the NaN's index and ``NaN > excess`` is False, so the run was skipped and the claim held numerically on run b."""
    samples = {"a": np.array([np.nan, 100.0]), "b": np.array([0.1])}
    assert abs(samples["a"][1]) > 1.0  # the ground truth: a finite sample above the bound
    r = checkers.check_bound_along(samples, {"a": 1.0, "b": 1.0})
    assert r.verdict == "refuted"
    assert r.evidence["counterexample"] == {"run": "a", "sample": 1, "value": 100.0, "bound": 1.0}


def test_nan_samples_within_the_bound_are_not_holds_numerically():
    """Run a's other samples are within the bound, but at sample 0 |x| is NaN: nothing shows |x| ≤ 1 there (it
    raised a TypeError when every sample of every run was NaN)."""
    r = checkers.check_bound_along({"a": np.array([np.nan, 0.5]), "b": np.array([0.1])}, {"a": 1.0, "b": 1.0})
    assert r.verdict == "inconclusive" and r.evidence["non_finite_samples"] == {"a": 1}
    r = checkers.check_bound_along({"a": np.array([np.nan, np.nan])}, {"a": 1.0})
    assert r.verdict == "inconclusive" and r.evidence["non_finite_samples"] == {"a": 2}


def test_a_nan_bound_is_a_clear_error():
    with pytest.raises(ValueError, match="'b'"):
        checkers.check_bound_along({"a": np.array([0.5]), "b": np.array([1.0])}, {"a": 1.0, "b": float("nan")})


# -- check_runs: a NaN clearance passed as clear of the obstacle -------------------------------------------------------
@pytest.mark.parametrize("order", [1, -1])
def test_a_run_with_a_nan_clearance_is_not_collision_free(order):
    """Collision-freedom (``need_reach=False``, as thm2's hand-picked runs) over a run whose minimum clearance is NaN:
    ``NaN < χ_b`` is False, so the run counted as clear and the claim held numerically (and the reported minimum
    clearance depended on the runs' order: ``min`` with a NaN)."""
    runs = [
        checkers.RunOutcome("a", True, False, float("nan"), 0.0, {}),
        checkers.RunOutcome("b", True, False, 0.5, 0.0, {}),
    ][::order]
    r = checkers.check_runs(runs, clearance=0.2, need_reach=False)
    assert r.verdict == "inconclusive", r.evidence
    assert r.evidence["min_clearance"] == 0.5 and r.evidence["open_runs"][0]["run"] == "a"


def test_replay_requires_the_chain_certificate_of_a_claim_its_rebuilt_run_proves_from_lemmas(tmp_path, monkeypatch):
    """The claim's run rebuilt from the graph is a proved chain of lemmas (a claim-chain record), but neither
    claims.json (here: no such claim) nor the index has ``toy-chain``: the chain's list of steps not replayed was
    never checked or printed, and the replay passed (it required the chain certificate only of chains claims.json
    records)."""
    folder = _folder(tmp_path, {"claims": []})
    chain = SimpleNamespace(
        function=None, domain=None, chain=([], "rule"), claim_chain={"not_replayed": []}, proved=False
    )
    monkeypatch.setattr(certificates, "rebuild", lambda claim_ids, pinning=None: {"toy": [chain]})
    with pytest.raises(certificates.ReplayError, match="toy-chain"):
        certificates.replay(folder)


# -- box ends that are not doubles: read as their nearest double, so the verdict was about another box -----------------
def _g_below_two_to_53():
    x = ca.SX.sym("x")
    return ca.Function("g", [x], [x - 2.0**53], ["x"], ["out"])


def test_an_integer_box_end_that_is_no_double_is_a_clear_error():
    """x − 2⁵³ ≤ 0 on x ∈ [0, 2⁵³ + 1] is false (x = 2⁵³ + 1, an integer of the box); the box end 2⁵³ + 1 is no double
    and was read as 2⁵³, and the claim was *proved*. Ground truth: exact integer arithmetic."""
    end = 2**53 + 1
    assert end - 2**53 > 0 and float(end) == 2.0**53  # g(end) = 1 > 0, and the end's double is 2⁵³
    with pytest.raises(ValueError, match="not a double"):
        check_inequality(_g_below_two_to_53(), {"x": (0, end)})
    with pytest.raises(ValueError, match=r"'x': hi = 9007199254740993 is not a finite double \(between two doubles"):
        checkers.check_inequality(_g_below_two_to_53(), checkers.Domain("d", (("x", 0, end),), lambda v: v))


def test_an_identity_on_a_box_with_a_long_double_end_is_a_clear_error():
    """if_else(x > 1, 1, 0) ≡ 0 on [0, 1 + 2⁻⁶⁰]: false on (1, 1 + 2⁻⁶⁰]; a long double end 1 + 2⁻⁶⁰ (on x86-64 Linux:
    64-bit mantissa) was read as 1.0, and the identity proved."""
    end = np.longdouble(1) + np.longdouble(2.0**-60)
    if end == 1:
        pytest.skip("np.longdouble is a double on this platform")
    x = ca.SX.sym("x")
    lhs = ca.Function("l", [x], [ca.if_else(x > 1, 1, 0)], ["x"], ["out"])
    rhs = ca.Function("r", [x], [ca.SX(0)], ["x"], ["out"])
    with pytest.raises(ValueError, match="not a double"):
        check_identity(lhs, rhs, {"x": (0.0, end)})


def test_an_integer_box_end_beyond_the_doubles_is_a_clear_error():
    with pytest.raises(ValueError, match="double range"):
        check_inequality(_g_below_two_to_53(), {"x": (0, 10**400)})
    with pytest.raises(ValueError, match=r"'x': hi = 10+ is not a finite double \(beyond the double range\)"):
        checkers.Domain("d", (("x", 0, 10**400),), lambda v: v)


# -- a prover certificate turned into a chain of no lemmas -----------------------------------------------------------
def test_a_certificate_with_an_empty_lemma_list_does_not_replay():
    """A true g ≤ 0's certificate with its boxes replaced by ``"lemmas": []``: the replay took the lemma path, resolved
    the (no) lemmas and accepted a certificate with no box and no lemma — any tape's certificate could be emptied so.
    Ground truth: nothing in the document stands for g ≤ 0."""
    x = ca.SX.sym("x")
    dom = checkers.Domain("toy", (("x", 0.0, 1.0),), lambda v: v, "toy")
    g = ca.Function("g", [x], [x - 2], ["x"], ["g"])
    with certificates.collect() as log:
        assert intervals.prove_inequality(g, dom)["proved"]
    cert = json.loads(json.dumps(certificates.certificate("toy", 0, log[0])))
    certificates.replay_certificate(cert, log[0]["function"], dom)  # the untampered certificate replays
    cert["boxes"], cert["lemmas"] = [], []
    with pytest.raises(certificates.ReplayError, match="no lemmas"):
        certificates.replay_certificate(cert, log[0]["function"], dom)


def test_a_dyadic_text_with_a_huge_exponent_is_malformed():
    """``0x1p-3000000000`` in a hand-made certificate made the replay build 2^(3·10⁹) (it hung); a certificate's
    numbers are doubles and bisection midpoints of them, far inside 2^±65536. (Exponent 10⁶ here: the old code
    parsed it, slowly.)"""
    assert certificates.parse_dyadic("-0x1p-1074") == -Fraction(1, 2**1074)  # the least double still parses
    with pytest.raises(ValueError, match="beyond"):
        certificates.parse_dyadic("0x1p-1000000")


def test_a_numpy_integer_box_end_that_is_no_double_is_a_clear_error():
    """numpy compares ``np.int64(2**53 + 1)`` with a float as a rounded float64 (equal to 2.0**53), so a check
    ``float(v) != v`` let it through and x − 2⁵³ ≤ 0 was proved on [0, 2⁵³ + 1] again."""
    end = np.int64(2**53 + 1)
    assert int(end) - 2**53 == 1 and float(end) == end  # the ground truth, and numpy's rounded comparison
    with pytest.raises(ValueError, match="not a double"):
        check_inequality(_g_below_two_to_53(), {"x": (0, end)})
    with pytest.raises(ValueError, match=r"hi = .*9007199254740993.* is not a finite double \(between two doubles"):
        checkers.Domain("d", (("x", 0, end),), lambda v: v)
    assert checkers.box_end_double(np.int64(2**53)) == 2.0**53 and checkers.box_end_double(np.float32(0.1)) is not None


def test_a_hidden_zero_end_is_not_ordered_by_its_double():
    """hunt5's open item, fixed by the lead: an ExactConstant's double comes from a 30-digit evaluation, so
    atan ½ + atan ⅓ − π/4 (exactly 0) is 2.2e-165 as a double; the box [1e-170, c] is empty (c = 0 < 1e-170) but was
    accepted because the doubles were ordered. Now an exact end is ordered by arb enclosures, then sympy, else a
    clear error — never by its double."""
    import sympy

    from wheelbot_cas.tape import interpreter

    c = interpreter.ExactConstant(
        "hidden0", sympy.atan(sympy.Rational(1, 2)) + sympy.atan(sympy.Rational(1, 3)) - sympy.pi / 4
    )
    assert float(c) > 1e-170  # the trap: its double says c > 1e-170
    x = ca.SX.sym("x")
    g = ca.Function("g", [x], [x - 1], ["x"], ["g"])
    with pytest.raises(ValueError, match="cannot order the box ends"):
        check_inequality(g, {"x": (1e-170, c)})
    # ends the enclosures separate are still ordered: [−1, c] and [c, 1] are boxes
    assert checkers._exact_le(-1.0, c) and checkers._exact_le(c, 1.0) and not checkers._exact_le(c, -1.0)
