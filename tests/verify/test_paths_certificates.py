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


def _replay_with_box0_resting_on(folder, monkeypatch, claim, log, lemma) -> str:
    """The ReplayError message of ``verify --replay`` on a folder holding ``<claim>-0`` (the certificate of ``log``'s
    first record, read back from JSON) with its box 0 resting on the lemma id ``lemma`` (its cell kept, its bound
    dropped), the rebuild being ``log``'s own."""
    doc = json.loads(json.dumps(certificates.certificate(claim, 0, log[0])))
    assert len(doc["boxes"]) >= 2
    doc["boxes"][0] = {"cell": doc["boxes"][0]["cell"], "lemma": lemma}
    _write(folder, {f"{claim}-0": doc})
    monkeypatch.setattr(certificates, "rebuild", _rebuild_from({claim: log}))
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay(folder)
    return str(e.value)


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


def _with_first_leaf(doc, **change):
    """The pinning document with its first combination's first leaf changed (``cell`` / ``by``)."""
    combo = doc["combinations"][0]
    leaves = [combo["leaves"][0] | change, *combo["leaves"][1:]]
    return doc | {"combinations": [combo | {"leaves": leaves}, *doc["combinations"][1:]]}


def test_a_pinning_cell_of_other_variables_or_an_empty_range_is_refused(pin):
    (rec,) = pin[0].pinning
    doc = _json(certificates.pinning_certificate("pin", 0, rec))
    combo = doc["combinations"][0]
    cell = combo["leaves"][0]["cell"]
    where = f"certificate pin-pin0: combination 0 ({combo['outcomes']}) cell 0"
    free = sorted(int(k) for k in cell)  # the free variables' indices, as the document gives them
    first = sorted(cell)[0]
    # one variable left out
    fewer = {k: v for k, v in cell.items() if k != first}
    assert _refused(certificates.replay_pinning, _with_first_leaf(doc, cell=fewer), rec) == (
        f"{where}: the cell must give exactly the free variables {free}"
    )
    # the range of a variable reversed (its upper end below its lower end), when it has width
    key = next(k for k, (a, b) in cell.items() if certificates.parse_dyadic(a) < certificates.parse_dyadic(b))
    reversed_ = cell | {key: [cell[key][1], cell[key][0]]}
    assert _refused(certificates.replay_pinning, _with_first_leaf(doc, cell=reversed_), rec) == (
        f"{where}: empty range of variable {key}"
    )


def test_pinning_cells_that_do_not_tile_the_hull_are_refused(pin):
    """The first combination's leaves with its first leaf twice. The tiling is checked by cutting the hull where a
    cell ends strictly inside it; two copies of one cell go to the same side of every cut, so some (sub-)box is
    left with exactly those two cells, both the box itself, and no cut strictly inside: "cells [0, 1] overlap or
    leave a gap" in that box, named by the path of cuts from the combination's hull."""
    (rec,) = pin[0].pinning
    doc = _json(certificates.pinning_certificate("pin", 0, rec))
    combo = doc["combinations"][0]
    leaves = [combo["leaves"][0], *combo["leaves"]]
    twice = doc | {"combinations": [combo | {"leaves": leaves}, *doc["combinations"][1:]]}
    msg = _refused(certificates.replay_pinning, twice, rec)
    assert msg.startswith("certificate pin-pin0: cells [0, 1] overlap or leave a gap in {")
    assert f"(combination 0 ({combo['outcomes']})" in msg


def test_a_link_chain_with_another_link_is_refused(link):
    # link-2 rests on link-0 and link-1 by "a crafted link"; the same lemmas with another link text are refused
    docs = {k: _json(v) for k, v in certificates.documents({"link": link}).items()}
    doc = docs["link-2"] | {"link": "another link"}
    msg = _refused(certificates.replay_certificate, doc, None, None, rebuilt=link[2])
    assert msg == "certificate link-2: its link differs from the chain rebuilt from the graph"


def test_record_chain_outside_collect_records_nothing():
    # no proof log is active outside certificates.collect(): the call is a no-op (a claim run without certificates)
    import casadi as ca

    from wheelbot_cas.tape import intervals

    x = ca.SX.sym("x")
    assert intervals.PROOF_LOG.get() is None
    assert certificates.record_chain(ca.Function("g", [x], [x], ["x"], ["g"]), None, [0], "a link") is None
    assert intervals.PROOF_LOG.get() is None


def test_certificate_files_are_the_documents_and_their_index(tmp_path, ineq):
    # the writer receives each document under its id, then index.json listing id, claim and box count of each
    written: list = []

    class Writer:
        def json(self, path, doc):
            written.append((path, doc))

    certificates.add_certificate_files(Writer(), tmp_path, {"ineq": ineq})
    docs = certificates.documents({"ineq": ineq})
    assert written == [
        (tmp_path / "ineq-0.json", docs["ineq-0"]),
        (
            tmp_path / "index.json",
            {
                "format": FORMAT,
                "certificates": [{"id": "ineq-0", "claim": "ineq", "boxes": len(docs["ineq-0"]["boxes"])}],
            },
        ),
    ]


def test_an_inequality_with_a_fixed_exact_input_replays():
    """x − π ≤ 0 on x ∈ [0, 3] with π given to the input pi as the ExactConstant: Domain.exact appends pi as a fixed
    variable of width 0, which the certificate states by its exact value ('pi'), not by a dyadic range. The prover's
    enclosure on the whole box is [−π, 3 − π], below 0: one cell. The replay reads the fixed input as that exact
    number (the root box's range (π, π)) and arb's enclosure of the cell at its precision lies within the stated
    (double, outward-rounded) bound: replayed, one box, nothing refined."""
    import casadi as ca

    from wheelbot_cas.tape import interpreter
    from wheelbot_cas.verify import checkers

    x, p = ca.SX.sym("x"), ca.SX.sym("pi")
    g = ca.Function("g", [x, p], [x - p], ["x", "pi"], ["g"])
    dom = checkers.Domain("d", (("x", 0.0, 3.0),), lambda v: {"x": v["x"], "pi": interpreter.PI}, "")
    with certificates.collect() as log:
        assert checkers.check_inequality(g, dom, n_samples=100, n_starts=1).verdict == "proved"
    (rec,) = log
    doc = _json(certificates.certificate("c", 0, rec))
    assert doc["domain"] == [
        ["x", "0x0p0", "0x3p0"],
        ["pi", {"exact": "pi", "value": "pi"}, {"exact": "pi", "value": "pi"}],
    ]
    assert len(doc["boxes"]) == 1
    assert certificates.replay_certificate(doc, rec["function"], rec["domain"]) == {
        "id": "c-0",
        "boxes": 1,
        "refined": 0,
    }
