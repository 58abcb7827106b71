"""Chain certificates: a claim proved from lemmas rests on its lemmas' certificates; tampering is rejected.

A chain (:func:`decompose.chain`) that is proved gets a ``<claim>-chain`` certificate listing every proved
prover call of the claim's run, the other claims it uses and the steps no certificate stands for (the link
identity, facts): the replay rebuilds the chain and requires the same lists, so a dropped or renamed lemma,
or a hidden step, is rejected; the steps it does not replay are printed.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import pytest

from wheelbot_cas.verify import audit, certificates, checkers, claims, decompose

ROOT = Path(__file__).resolve().parents[2]
SYMBOLIC = ROOT / "symbolic"
X = ca.SX.sym("x")
FAST = {"n_samples": 100, "n_starts": 1}


@pytest.fixture(scope="module")
def toy_chain():
    """g = (x − 3)(x² + 1) ≤ 0 on [0.5, 2] from x − 3 ≤ 0, x² + 1 ≥ 0 and the link identity."""
    dom = checkers.Domain("toy", (("x", 0.5, 2.0),), lambda v: dict(v), "toy")
    g = ca.Function("g", [X], [(X - 3) * (X * X + 1)], ["x"], ["g"])
    f0 = decompose.Factor("x - 3", ca.Function("f0", [X], [X - 3], ["x"], ["g"]), -1)
    f1 = decompose.Factor("x^2 + 1", ca.Function("f1", [X], [X * X + 1], ["x"], ["g"]), 1)
    with certificates.collect() as log:
        r = decompose.factor_bound(g, [f0, f1], dom, inequality_options=FAST)
    assert r.verdict == "proved"
    certificates.add_claim_chain("toy", r, log)
    docs = certificates.documents({"toy": log})
    return docs, log


def _resolver(docs, log):
    def resolve(cid):
        if isinstance(cid, tuple):
            raise certificates.ReplayError(f"no claim {cid[1]}")
        if cid not in docs:
            raise certificates.ReplayError(f"certificate {cid!r} is not in the index")
        rec = log[docs[cid]["index"]]
        certificates.replay_certificate(docs[cid], rec["function"], rec["domain"], resolve, rec)
        return docs[cid]

    return resolve


def test_a_proved_chain_has_a_certificate_resting_on_its_lemmas(toy_chain):
    docs, log = toy_chain
    chain = docs["toy-chain"]
    assert chain["lemmas"] == ["toy-0", "toy-1"]  # the two sign lemmas, proved by the interval prover
    assert len(chain["not_replayed"]) == 1 and chain["not_replayed"][0].startswith("g = (x - 3) · (x^2 + 1)")
    out = certificates.replay_certificate(chain, None, None, _resolver(docs, log), log[chain["index"]])
    assert out["lemmas"] == ["toy-0", "toy-1"] and out["not_replayed"] == chain["not_replayed"]


@pytest.mark.parametrize(
    "tamper, message",
    [
        (lambda d: d["lemmas"].pop(), "lemmas"),  # a lemma dropped
        (lambda d: d["lemmas"].__setitem__(0, "toy-5"), "lemmas"),  # a lemma id changed
        (lambda d: d["not_replayed"].clear(), "not replayed"),  # the unreplayed link hidden
        (lambda d: d.__setitem__("claims", ["eq16"]), "claims"),  # a claim it does not use
    ],
)
def test_a_tampered_chain_is_rejected(toy_chain, tamper, message):
    docs, log = toy_chain
    bad = copy.deepcopy(docs["toy-chain"])
    tamper(bad)
    with pytest.raises(certificates.ReplayError, match=message):
        certificates.replay_certificate(bad, None, None, _resolver(docs, log), log[bad["index"]])


def test_a_chain_whose_lemma_does_not_replay_is_rejected(toy_chain):
    docs, log = toy_chain
    docs = copy.deepcopy(docs)
    docs["toy-0"]["boxes"][0]["upper"] = "-0x1p40"
    with pytest.raises(certificates.ReplayError, match="toy-0"):
        certificates.replay_certificate(docs["toy-chain"], None, None, _resolver(docs, log), log[-1])


def test_an_unproved_chain_gets_no_certificate():
    r = decompose.chain("c", [decompose.Lemma("l", "l", checkers.Result("holds-numerically", {}))])
    assert certificates.claim_chain("toy", r, []) is None


def test_a_claim_run_inside_another_keeps_its_own_certificates():
    """eq11's chain asks for eq16's result: eq16's prover calls go to eq16, with its chain certificate."""
    ctx = claims.Context()
    first = audit.run_claim(claims.by_id("eq11_omega_bound"), ctx)
    assert "eq16" in ctx.results and ctx.proofs["eq16"]
    second = audit.run_claim(claims.by_id("eq16"), ctx)
    assert second["proofs"] is ctx.proofs["eq16"] and second["proofs"][-1].get("claim_chain") is not None
    own = [r for r in first["proofs"] if r.get("leaves") is not None]
    eq16 = [r for r in second["proofs"] if r.get("leaves") is not None]
    assert not {id(r) for r in own} & {id(r) for r in eq16}
    assert first["proofs"][-1]["claim_chain"]["claims"] == ["eq16"]


def test_committed_chains_replay_and_say_what_they_do_not_replay():
    index = json.loads((SYMBOLIC / "certificates" / "index.json").read_text())
    ids = {e["id"] for e in index["certificates"]}
    assert {"eq16-chain", "eq11_omega_bound-chain"} <= ids
    r = subprocess.run(
        [sys.executable, "-m", "wheelbot_cas", "verify", "--replay"], capture_output=True, text=True, cwd=ROOT
    )
    assert r.returncode == 0, r.stderr
    assert "eq16-chain" in r.stdout and "NOT replayed" in r.stdout
    assert "claim eq16" in r.stdout  # eq11's chain rests on eq16's certificates


def test_not_replayed_lists_every_uncertified_lemma_after_a_certified_one():
    # hand-made chain evidence: lemma a carries an interval proof (replayed), b and c do not
    ev = {
        "chain": ["a", "b", "c"],
        "conclusion": "g <= 0",
        "lemma: a": {"verdict": "proved", "proof": {"proved": True}},
        "lemma: b": {"verdict": "proved", "symbolic": "sympy: 0", "statement": "x - x = 0"},
        "lemma: c": {"verdict": "proved", "by": "exact cover"},
    }
    assert certificates._not_replayed(ev) == ["b: proved — x - x = 0 [sympy: 0]", "c: proved [exact cover]"]


def test_claim_proofs_of_a_proved_inequality_is_its_one_prover_record():
    """certificates.claim_proofs runs one claim in a fresh context and returns its prover calls: remark3_bounded
    (an inequality proved directly, not from lemmas) gives one record, every leaf a proved cell, no chain."""
    log = certificates.claim_proofs(claims.by_id("remark3_bounded"))
    (rec,) = log
    assert rec["domain"].name == "obstacle-all"
    assert rec["leaves"] and len(rec["proved_cells"]) == len(rec["leaves"])
    assert rec["violated_cells"] == [] and rec["open_cells"] == []


@pytest.fixture(scope="module")
def eq11_chain():
    """eq11_omega_bound's run (its chain uses eq16's result): its certificate documents, eq16's left out."""
    ctx = claims.Context()
    proofs = audit.run_claim(claims.by_id("eq11_omega_bound"), ctx)["proofs"]
    assert proofs[-1]["claim_chain"]["claims"] == ["eq16"]
    return certificates.documents({"eq11_omega_bound": proofs}), proofs


def test_a_chain_whose_used_claim_does_not_replay_is_rejected(eq11_chain):
    docs, proofs = eq11_chain
    chain = docs["eq11_omega_bound-chain"]

    def resolve(cid):  # every lemma of eq11's own replays; eq16 has none that does
        return None if isinstance(cid, tuple) else docs[cid]

    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay_certificate(chain, None, None, resolve, proofs[-1])
    assert str(e.value) == "certificate eq11_omega_bound-chain: claim 'eq16' it uses has no certificate that replays"


def test_the_folder_replay_rejects_a_chain_whose_used_claim_has_no_certificate(eq11_chain, tmp_path, monkeypatch):
    """``verify --replay`` on a folder holding eq11's certificates but none of eq16's: the chain's used claim is
    named, not skipped."""
    from tests.verify import test_paths_certificates as paths

    docs, proofs = eq11_chain
    paths._write(tmp_path, docs)
    monkeypatch.setattr(certificates, "rebuild", paths._rebuild_from({"eq11_omega_bound": proofs}))
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay(tmp_path)
    assert str(e.value) == "claim 'eq16' is used by a chain but has no certificate"
