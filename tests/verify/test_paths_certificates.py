"""The replay's refusals the mutmut selection did not reach (issue 17 item 5, session 13: branch coverage).

Each test takes a certificate the code under test wrote for a crafted run (the fixtures of
``test_evidence_whole_certificates.py``, read back through JSON), changes one thing a tampered or stale file could,
and asserts the replay refuses it with the message naming the certificate and what is wrong — never a summary. The
folder-level checks (index, file names, claims.json against the certificates) run on files written here, with the
claims' runs rebuilt from the same crafted logs instead of the graph.
"""

from __future__ import annotations

import json

import pytest

from tests.verify import test_evidence_whole_certificates as whole
from wheelbot_cas.verify import certificates
from wheelbot_cas.verify.certificates import FORMAT, PIN_FORMAT, ReplayError

# the crafted runs of the whole-certificate tests (module-scoped fixtures, built once here too)
ineq, link, toy, pin = whole.ineq, whole.link, whole.toy, whole.pin
_json = whole._json


def _refused(call, *args, **kw) -> str:
    with pytest.raises(ReplayError) as e:
        call(*args, **kw)
    return str(e.value)


# -- one certificate ---------------------------------------------------------------------------------------------
def test_a_certificate_that_is_no_json_object_is_refused(pin):
    (rec,) = pin[0].pinning
    got = "certificate: expected a JSON object, got list"
    assert _refused(certificates.replay_certificate, [], None, None) == got
    assert _refused(certificates.replay_pinning, [], rec) == got


def test_an_inequality_certificate_of_another_format_is_refused(ineq):
    rec = ineq[0]
    doc = _json(certificates.certificate("ineq", 0, rec)) | {"format": "other 1"}
    msg = _refused(certificates.replay_certificate, doc, rec["function"], rec["domain"])
    assert msg == f"certificate ineq-0: format must be {FORMAT!r}, got 'other 1'"


def test_a_chain_certificate_for_a_prover_call_is_refused(link):
    # link-2 states lemmas; the call rebuilt for it here is link-0's record, a prover call (no chain)
    docs = {k: _json(v) for k, v in certificates.documents({"link": link}).items()}
    msg = _refused(certificates.replay_certificate, docs["link-2"], None, None, rebuilt=link[0])
    assert msg == "certificate link-2: states lemmas, but the call rebuilt from the graph is a prover call, not a chain"


def test_a_chain_certificate_whose_lemmas_cannot_be_resolved_is_refused(link):
    # no rebuilt record and no resolver: the format, tape and domain agree, the first lemma has nothing to resolve it
    rec = link[2]
    docs = {k: _json(v) for k, v in certificates.documents({"link": link}).items()}
    msg = _refused(certificates.replay_certificate, docs["link-2"], rec["function"], rec["domain"])
    assert msg == "certificate link-2: lemma 'link-0' cannot be resolved"


def test_a_claim_chain_certificate_is_checked_for_format_rebuilt_chain_and_lemmas(toy):
    log, _ = toy
    doc = _json(certificates.documents({"toy": log})["toy-chain"])
    chain_rec = next(r for r in log if r.get("claim_chain") is not None)
    bad_format = doc | {"format": "other 1"}
    assert _refused(certificates.replay_certificate, bad_format, None, None) == (
        f"certificate toy-chain: format must be {FORMAT!r}, got 'other 1'"
    )
    # the id ends in -chain, so it is a claim chain; nothing rebuilt stands for it
    assert _refused(certificates.replay_certificate, doc, None, None) == (
        "certificate toy-chain: the claim's run rebuilt from the graph is no proved chain of lemmas"
    )
    # rebuilt as it is, but no resolver for its lemmas
    assert _refused(certificates.replay_certificate, doc, None, None, rebuilt=chain_rec) == (
        "certificate toy-chain: lemma 'toy-0' cannot be resolved"
    )


def test_a_pinning_certificate_is_checked_before_any_cell(pin):
    (rec,) = pin[0].pinning
    doc = _json(certificates.pinning_certificate("pin", 0, rec))
    head = "certificate pin-pin0: "
    # another format
    assert _refused(certificates.replay_pinning, doc | {"format": "x"}, rec) == (
        f"{head}format must be {PIN_FORMAT!r}, got 'x'"
    )
    # no record rebuilt for it
    assert _refused(certificates.replay_pinning, doc, None) == (
        f"{head}the claim's run rebuilt from the graph proves no identity by branch pinning with this index"
    )
    # another domain (the first variable renamed)
    domain = [["other", *doc["domain"][0][1:]], *doc["domain"][1:]]
    assert _refused(certificates.replay_pinning, doc | {"domain": domain}, rec) == (
        f"{head}domain differs from the claim's domain rebuilt from the graph"
    )
    # a combination dropped
    assert _refused(certificates.replay_pinning, doc | {"combinations": doc["combinations"][1:]}, rec) == (
        f"{head}its branch combinations are not those of the identity rebuilt from the graph"
    )
    # no combinations at all: a KeyError inside, reported as malformed
    bare = {k: v for k, v in doc.items() if k != "combinations"}
    assert _refused(certificates.replay_pinning, bare, rec) == f"{head}malformed (KeyError: 'combinations')"


def test_a_pinning_cell_outside_its_hull_is_refused(pin):
    (rec,) = pin[0].pinning
    doc = _json(certificates.pinning_certificate("pin", 0, rec))
    combo = doc["combinations"][0]
    hull, cell = combo["hull"], combo["leaves"][0]["cell"]
    # the first leaf's cell widened past the hull in its first variable: the hull's upper end + 1 (dyadic text)
    name = sorted(cell)[0]
    hi = certificates.parse_dyadic(hull[name][1]) + 1
    wide = dict(cell) | {name: [cell[name][0], certificates.dyadic_text(hi)]}
    leaves = [combo["leaves"][0] | {"cell": wide}, *combo["leaves"][1:]]
    tampered = doc | {"combinations": [combo | {"leaves": leaves}, *doc["combinations"][1:]]}
    assert _refused(certificates.replay_pinning, tampered, rec) == (
        f"certificate pin-pin0: combination 0 ({combo['outcomes']}) cell 0: not inside the hull"
    )


# -- a folder ----------------------------------------------------------------------------------------------------
def _write(folder, docs, index=None):
    cdir = folder / "certificates"
    cdir.mkdir(parents=True, exist_ok=True)
    for i, d in docs.items():
        (cdir / f"{i}.json").write_text(json.dumps(d))
    ids = list(docs) if index is None else index
    (cdir / "index.json").write_text(json.dumps({"certificates": [{"id": i} for i in ids]}))


def _rebuild_from(logs):
    """certificates.rebuild for crafted logs: per claim, each record as the graph's rebuilt call would be."""

    def rebuild(claim_ids, pinning=None):
        out = {}
        for cid in claim_ids:
            log = logs.get(cid, [])
            out[cid] = [
                certificates._Rebuilt(
                    r["function"], r["domain"], r.get("chain"), r.get("claim_chain"), r.get("leaves") is not None
                )
                for r in log
            ]
            if pinning is not None:
                pinning[cid] = list(getattr(log, "pinning", []))
        return out

    return rebuild


def test_a_folder_without_an_index_or_with_one_that_is_no_json(tmp_path):
    path = tmp_path / "certificates" / "index.json"
    with pytest.raises(FileNotFoundError) as e:
        certificates.replay(tmp_path)
    assert str(e.value) == f"{path}: not found (run wheelbot-cas verify first)"
    path.parent.mkdir(parents=True)
    path.write_text("{not json")
    with pytest.raises(json.JSONDecodeError) as err:  # the decoder's own words for this text, in the message
        json.loads("{not json")
    with pytest.raises(ValueError) as e:
        certificates.replay(tmp_path)
    assert str(e.value) == f"{path}: not JSON ({err.value})"


@pytest.mark.parametrize(
    ("doc", "why"),
    [
        ([1, 2], "not a JSON object"),
        ({"claim": "x", "index": True}, "'claim' 'x' / 'index' True is not a claim id / an index"),  # bool: no index
        ({"claim": 3, "index": 0}, "'claim' 3 / 'index' 0 is not a claim id / an index"),
        ({"claim": "x", "index": -1}, "'claim' 'x' / 'index' -1 is not a claim id / an index"),
    ],
)
def test_a_certificate_file_that_names_no_claim_and_index_is_refused(tmp_path, doc, why):
    _write(tmp_path, {"a": doc})
    assert _refused(certificates.replay, tmp_path) == f"certificate a.json: {why}"


def test_a_chain_in_claims_json_needs_its_chain_certificate(tmp_path, monkeypatch):
    # claims.json says toy is proved from lemmas (its evidence is a chain: 'chain' and 'conclusion' keys); the index
    # lists no certificate at all, so toy-chain is missing (a proof of a part, in a list, is counted on the way)
    _write(tmp_path, {})
    evidence = {"chain": ["x"], "conclusion": "g <= 0", "parts": [{"proof": {"proved": False}}]}
    claims = {"claims": [{"id": "toy", "verdict": "proved", "evidence": evidence}]}
    (tmp_path / "claims.json").write_text(json.dumps(claims))
    monkeypatch.setattr(certificates, "rebuild", _rebuild_from({}))
    assert _refused(certificates.replay, tmp_path) == (
        "claim toy: proved from lemmas in claims.json, but no certificate toy-chain"
    )


def test_a_chain_certificate_with_an_index_past_the_claims_calls_is_refused(tmp_path, monkeypatch, link):
    # link's run makes 3 calls (two prover calls, one chain); a copy of its chain certificate as call 5 (id link-5,
    # as _check_ids wants) is not one of the prover calls the certificate count compares, so the replay reaches it
    docs = {k: _json(v) for k, v in certificates.documents({"link": link}).items()}
    docs["link-5"] = docs.pop("link-2") | {"id": "link-5", "index": 5}
    _write(tmp_path, docs)
    monkeypatch.setattr(certificates, "rebuild", _rebuild_from({"link": link}))
    assert _refused(certificates.replay, tmp_path) == "certificate link-5: claim link makes no prover call 5"


def test_progress_without_chains_has_no_closing_line(tmp_path, monkeypatch, ineq):
    # one inequality certificate: its box line, and no chain summary (there is no chain)
    doc = _json(certificates.certificate("ineq", 0, ineq[0]))
    _write(tmp_path, {"ineq-0": doc})
    monkeypatch.setattr(certificates, "rebuild", _rebuild_from({"ineq": ineq}))
    lines: list[str] = []
    out = certificates.replay(tmp_path, progress=lines.append)
    assert out == [{"id": "ineq-0", "boxes": len(doc["boxes"]), "refined": 0}]
    assert lines == [f"  {'ineq-0':28s} replayed: {len(doc['boxes'])} boxes (0 refined in arb)"]
