"""Every certificate kind, built and replayed, as whole documents and summaries (issue 17 item 5, verify/ part A).

Four kinds from crafted runs: an inequality proved by the interval prover, a chain of one claim's prover calls
(record_chain), a claim proved from lemmas (decompose.factor_bound + add_claim_chain) and an identity proved by
branch pinning. For each: the document's complete key set and every value that follows from the run, the
replay's complete summary, and the cross-field invariant that the replay reproduces the document (its box and
cell counts, its lemmas, its unreplayed steps). Then ``replay`` of a folder holding all four, its progress lines
worded from the summaries (seed-4 survivor replay_pinning 237: a renamed summary key broke that line).
The folder's claims are not rebuilt from the graph (that is the audit's minutes): ``rebuild`` is replaced by the
records of the crafted runs, which is what it returns for a claim.
"""

from __future__ import annotations

import json
from fractions import Fraction

import casadi as ca
import pytest

from wheelbot_cas.verify import certificates, check_identity, checkers, decompose
from wheelbot_cas.verify.certificates import FORMAT, PIN_FORMAT, PIN_NOT_REPLAYED, parse_dyadic, tape_hash

X = ca.SX.sym("x")
FAST = {"n_samples": 100, "n_starts": 1}
#: the keys every certificate of a tape has (an inequality's adds its prover, a pinning one its combinations)
DOC_KEYS = {"format", "id", "claim", "index", "function", "statement", "tape_sha256", "domain", "boxes"}
INEQ_STATEMENT = "g <= 0 on the domain's box: the tape's output over the box variables (its constants exact)"


def _dom(lo, hi, name="toy"):
    return checkers.Domain(name, (("x", lo, hi),), lambda v: dict(v), name)


def _g(expr, name="g"):
    return ca.Function(name, [X], [expr], ["x"], ["g"])


def _json(doc):
    return json.loads(json.dumps(doc))  # as read back from its file


# ---------------------------------------------------------------------------
# the crafted runs (module scope: each is built once)
@pytest.fixture(scope="module")
def ineq():
    # x(1 − x) − 0.3 ≤ 0 on [0, 1] (max 1/4 − 0.3 = −0.05 at x = 1/2): the interval x·(1 − x) ⊂ [0, 1] on the whole
    # box does not prove it, so the prover bisects and leaves several boxes
    with certificates.collect() as log:
        r = checkers.check_inequality(_g(X * (1 - X) - 0.3), _dom(0.0, 1.0), **FAST)
    assert r.verdict == "proved"
    return log


@pytest.fixture(scope="module")
def link():
    # two proved calls on [0.5, 2] (x − 3 ≤ 0, −x² − 1 ≤ 0) and a chain of the product resting on both
    dom = _dom(0.5, 2.0)
    with certificates.collect() as log:
        for e in (X - 3, -(X * X) - 1):
            assert checkers.check_inequality(_g(e), dom, **FAST).verdict == "proved"
        certificates.record_chain(_g((X - 3) * (X * X + 1), "prod"), dom, [0, 1], "a crafted link")
    return log


@pytest.fixture(scope="module")
def toy():
    # g = (x − 3)(x² + 1) ≤ 0 on [0.5, 2] from x − 3 ≤ 0 and x² + 1 ≥ 0 (decompose.factor_bound)
    dom = _dom(0.5, 2.0)
    f0 = decompose.Factor("x - 3", _g(X - 3, "f0"), -1)
    f1 = decompose.Factor("x^2 + 1", _g(X * X + 1, "f1"), 1)
    with certificates.collect() as log:
        r = decompose.factor_bound(_g((X - 3) * (X * X + 1)), [f0, f1], dom, inequality_options=FAST)
    assert r.verdict == "proved"
    certificates.add_claim_chain("toy", r, log)
    return log, r


PIN_BOX = {"chi_b": (0.5, 1.5), "w": (0.25, 2.0), "s": (-0.4, 1.3)}


@pytest.fixture(scope="module")
def pin():
    # if_else(χ > χ_b, 1, 0)·(χ − χ_b)² against the same with χ ≥ χ_b on χ = χ_b + s·w: the branches differ only on
    # the tie s = 0 (inside the box), where (χ − χ_b)² = 0 on both: proved by pinning the combination to s = 0
    v = {n: ca.SX.sym(n) for n in PIN_BOX}
    chi = v["chi_b"] + v["s"] * v["w"]
    d2 = (chi - v["chi_b"]) ** 2
    syms = [v[n] for n in PIN_BOX]
    lhs = ca.Function("lhs", syms, [ca.if_else(chi > v["chi_b"], d2, 0)], list(PIN_BOX), ["out"])
    rhs = ca.Function("rhs", syms, [ca.if_else(chi >= v["chi_b"], d2, 0)], list(PIN_BOX), ["out"])
    with certificates.collect() as log:
        r = check_identity(lhs, rhs, PIN_BOX)
    assert r.verdict == "proved"
    return log, r


# ---------------------------------------------------------------------------
# an inequality certificate
def test_inequality_certificate_whole_document(ineq):
    (rec,) = ineq
    doc = _json(certificates.certificate("ineq", 0, rec))
    assert set(doc) == DOC_KEYS | {"prover"}
    assert doc["format"] == FORMAT and doc["id"] == "ineq-0" and doc["claim"] == "ineq" and doc["index"] == 0
    assert doc["function"] == rec["function"].name()
    assert doc["statement"] == INEQ_STATEMENT
    assert doc["tape_sha256"] == tape_hash(rec["function"])
    assert doc["domain"][0][0] == "x" and [parse_dyadic(t) for t in doc["domain"][0][1:]] == [0, 1]  # exact ends
    assert doc["prover"] == {"arithmetic": "mpmath libmpi (intervals.IntervalArithmetic)", "prec": rec["prec"]}
    # g' = 1 − 2x: the prover splits [0, 1] at 1/2 and fixes x at the end where g is largest, by monotonicity: the
    # upper end of [0, 1/2], the lower end of [1/2, 1]; on both the bound is g(1/2) = 1/4 − fl(0.3), rounded up
    assert len(doc["boxes"]) == len(rec["leaves"]) == 2
    cells = [{k: [parse_dyadic(t) for t in v] for k, v in e["cell"].items()} for e in doc["boxes"]]
    assert cells == [{"0": [0, Fraction(1, 2)]}, {"0": [Fraction(1, 2), 1]}]
    assert [e["monotone"] for e in doc["boxes"]] == [[[[0, "hi"]]], [[[0, "lo"]]]]
    exact = Fraction(1, 4) - Fraction(0.3)
    for e in doc["boxes"]:
        assert set(e) == {"cell", "monotone", "upper"}
        assert exact <= parse_dyadic(e["upper"]) <= 0 and float(parse_dyadic(e["upper"]) - exact) < 1e-17


def test_inequality_certificate_replay_summary(ineq):
    (rec,) = ineq
    doc = _json(certificates.certificate("ineq", 0, rec))
    out = certificates.replay_certificate(doc, rec["function"], rec["domain"])
    # the summary is exactly: its id, every box replayed, none needing arb's refinement (the prover's bound is a
    # 100-bit enclosure rounded up to a double: arb on the same box is no wider)
    assert out == {"id": "ineq-0", "boxes": len(doc["boxes"]), "refined": 0}


def test_inequality_certificate_with_a_bound_below_g_is_rejected(ineq):
    # box 0's bound stated as −1/16 < g(1/2) = −0.05: arb's enclosure at x = 1/2 (after the monotone step) is −0.05,
    # no refinement of a point can lower it: rejected, naming the box, both numbers (.6g)
    (rec,) = ineq
    doc = _json(certificates.certificate("ineq", 0, rec))
    doc["boxes"][0]["upper"] = certificates.dyadic_text(Fraction(-1, 16))
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay_certificate(doc, rec["function"], rec["domain"])
    msg = str(e.value)
    assert msg.startswith("certificate ineq-0: box 0 ")
    assert msg.endswith(": arb encloses g with upper bound -0.05 > stated -0.0625")
    # a bound above 0 is no proof, whatever arb finds
    doc["boxes"][0]["upper"] = certificates.dyadic_text(Fraction(1, 8))
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay_certificate(doc, rec["function"], rec["domain"])
    assert str(e.value).endswith(": stated upper bound 0.125 > 0 is no proof of g <= 0")


# ---------------------------------------------------------------------------
# a chain of one claim's prover calls
def test_link_chain_whole_document_and_replay(link):
    rec = link[2]
    doc = _json(certificates.certificate("link", 2, rec))
    assert doc == {
        "format": FORMAT,
        "id": "link-2",
        "claim": "link",
        "index": 2,
        "function": "prod",
        "statement": "g <= 0 on the domain's box, from the lemmas by the link",
        "tape_sha256": tape_hash(rec["function"]),
        "domain": [["x", "1/2", "2"]] if doc["domain"][0][1] == "1/2" else doc["domain"],
        "lemmas": ["link-0", "link-1"],
        "link": "a crafted link",
        "boxes": [],
    }
    assert [parse_dyadic(t) for t in doc["domain"][0][1:]] == [0.5, 2]
    seen = []
    out = certificates.replay_certificate(
        doc, rec["function"], rec["domain"], lambda c: seen.append(c) or {"id": c}, rec
    )
    # no box of its own; its lemmas resolved, each once, in order; the link returned as stated
    assert out == {"id": "link-2", "boxes": 0, "refined": 0, "lemmas": ["link-0", "link-1"], "link": "a crafted link"}
    assert seen == ["link-0", "link-1"]


def test_link_chain_with_other_lemmas_is_rejected(link):
    rec = link[2]
    doc = _json(certificates.certificate("link", 2, rec))
    doc["lemmas"] = ["link-0"]
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay_certificate(doc, rec["function"], rec["domain"], lambda c: {"id": c}, rec)
    assert str(e.value) == (
        "certificate link-2: lemmas ['link-0'] are not those of the chain rebuilt from the graph (['link-0', 'link-1'])"
    )


# ---------------------------------------------------------------------------
# a claim proved from lemmas
def test_claim_chain_whole_document_and_replay(toy):
    log, r = toy
    assert len(log) == 3  # the two factor lemmas and the claim chain appended
    rec = log[2]
    doc = _json(certificates.certificate("toy", 2, rec))
    assert set(doc) == {
        "format",
        "id",
        "claim",
        "index",
        "statement",
        "lemmas",
        "claims",
        "link",
        "not_replayed",
        "boxes",
    }
    assert doc["format"] == FORMAT and doc["id"] == "toy-chain" and doc["claim"] == "toy" and doc["index"] == 2
    assert doc["statement"] == f"claim toy (proved from lemmas): {rec['claim_chain']['conclusion']}"
    assert doc["lemmas"] == ["toy-0", "toy-1"]  # the two proved calls of the run, in order
    assert doc["claims"] == [] and doc["boxes"] == []  # no other claim used
    assert doc["link"] == r.evidence["rule"]
    assert doc["not_replayed"] == rec["claim_chain"]["not_replayed"] and len(doc["not_replayed"]) == 1
    seen = []
    out = certificates.replay_certificate(doc, None, None, lambda c: seen.append(c) or {"id": c}, rec)
    assert out == {
        "id": "toy-chain",
        "boxes": 0,
        "refined": 0,
        "lemmas": ["toy-0", "toy-1"],
        "claims": [],
        "link": doc["link"],
        "not_replayed": doc["not_replayed"],
    }
    assert seen == ["toy-0", "toy-1"]


# ---------------------------------------------------------------------------
# branch pinning
def test_pinning_evidence_counts_add_up(pin):
    _, r = pin
    bp = r.evidence["branch_pinning"]
    assert set(bp) == {"combinations", "settled", "sub_boxes", "undecided_volume_fraction", "detail"}
    assert bp["combinations"] == len(bp["detail"]) >= 1
    assert bp["settled"] == sum(d["settled"] for d in bp["detail"]) == bp["combinations"]  # proved: all settled
    assert bp["sub_boxes"] == sum(d["sub_boxes"] for d in bp["detail"])
    assert bp["undecided_volume_fraction"] == 0.0
    for d in bp["detail"]:
        assert set(d) == {
            "outcomes",
            "from",
            "undecided_boxes",
            "settled",
            "sub_boxes",
            "empty",
            "pinned",
            "undecided_volume_fraction",
        }
        assert d["from"] in ("boundary", "sampled") and d["undecided_volume_fraction"] == 0.0
        # the bisection is a binary tree whose leaves are each empty or pinned (settled: none left): every split
        # adds two sub-boxes to the hull, so sub_boxes = 2·leaves − 1 (seed-4 survivor: "empty" counted from 1)
        leaves = d["empty"] + sum(d["pinned"].values())
        assert d["sub_boxes"] == 2 * leaves - 1
        assert set(d["pinned"]) <= {"s = 0"} and d["pinned"].get("s = 0", 0) >= 0
    assert any(d["pinned"].get("s = 0") for d in bp["detail"])  # the tie itself


def test_pinning_certificate_whole_document_and_replay(pin):
    log, r = pin
    (rec,) = log.pinning
    doc = _json(certificates.pinning_certificate("pin", 0, rec))
    assert set(doc) == DOC_KEYS | {"combinations", "not_replayed"}
    assert doc["format"] == PIN_FORMAT and doc["id"] == "pin-pin0" and doc["claim"] == "pin" and doc["index"] == 0
    assert doc["tape_sha256"] == tape_hash(rec["function"]) and doc["function"] == rec["function"].name()
    assert doc["not_replayed"] == list(PIN_NOT_REPLAYED) and doc["boxes"] == []
    assert [p for p, *_ in doc["domain"]] == list(PIN_BOX)
    # the document's combinations are the evidence's, leaf by leaf: as many leaves as empty + pinned sub-boxes,
    # as many "pinned: s = 0" leaves as the evidence's pinned count
    detail = r.evidence["branch_pinning"]["detail"]
    assert [c["outcomes"] for c in doc["combinations"]] == [d["outcomes"] for d in detail]
    for c, d in zip(doc["combinations"], detail, strict=True):
        assert set(c) == {"outcomes", "hull", "leaves"}
        assert len(c["leaves"]) == d["empty"] + sum(d["pinned"].values())
        assert sum(e["by"] == "pinned: s = 0" for e in c["leaves"]) == d["pinned"].get("s = 0", 0)
        assert all(set(e) == {"cell", "by"} for e in c["leaves"])
    out = certificates.replay_pinning(doc, rec)
    # the summary: every leaf of every combination re-checked in arb, nothing refined, the unreplayed steps
    n = sum(len(c["leaves"]) for c in doc["combinations"])
    assert out == {"id": "pin-pin0", "boxes": n, "refined": 0, "not_replayed": list(PIN_NOT_REPLAYED)}


# ---------------------------------------------------------------------------
# replay of a folder: the progress lines worded from the summaries
def _write(folder, docs):
    cdir = folder / "certificates"
    cdir.mkdir(parents=True)
    for i, d in docs.items():
        (cdir / f"{i}.json").write_text(json.dumps(d))
    (cdir / "index.json").write_text(json.dumps({"certificates": [{"id": i} for i in docs]}))


def test_replay_of_every_kind_with_its_progress_lines(tmp_path, monkeypatch, ineq, link, toy, pin):
    logs = {"ineq": ineq, "link": link, "toy": toy[0], "pin": pin[0]}
    docs = certificates.documents(logs)
    assert sorted(docs) == sorted(["ineq-0", "link-0", "link-1", "link-2", "toy-0", "toy-1", "toy-chain", "pin-pin0"])
    _write(tmp_path, docs)

    def rebuild(claim_ids, pinning=None):
        out = {}
        for cid in claim_ids:
            log = logs[cid]
            out[cid] = [
                certificates._Rebuilt(
                    r["function"], r["domain"], r.get("chain"), r.get("claim_chain"), r.get("leaves") is not None
                )
                for r in log
            ]
            if pinning is not None:
                pinning[cid] = list(log.pinning)
        return out

    monkeypatch.setattr(certificates, "rebuild", rebuild)
    lines: list[str] = []
    out = certificates.replay(tmp_path, progress=lines.append)
    ids = [e["id"] for e in json.loads((tmp_path / "certificates" / "index.json").read_text())["certificates"]]
    assert [d["id"] for d in out] == ids  # one summary per certificate, in the index's order
    by = {d["id"]: d for d in out}
    # each summary is the one its kind's replay returns (the tests above)
    assert by["ineq-0"] == {"id": "ineq-0", "boxes": len(docs["ineq-0"]["boxes"]), "refined": 0}
    assert by["pin-pin0"]["not_replayed"] == list(PIN_NOT_REPLAYED)
    assert by["link-2"]["lemmas"] == ["link-0", "link-1"] and by["toy-chain"]["lemmas"] == ["toy-0", "toy-1"]

    def box_line(i):
        return f"  {i:28s} replayed: {by[i]['boxes']} boxes ({by[i]['refined']} refined in arb)"

    pad = f"  {'':28s}   "
    # a lemma is replayed (and reported) when first resolved, before the chain resting on it
    expected = []
    for i in ids:
        if i in ("link-2",):
            for lemma in ("link-0", "link-1"):
                if box_line(lemma) not in expected:
                    expected.append(box_line(lemma))
            expected += [
                f"  {i:28s} replayed: rests on link-0, link-1",
                f"{pad}NOT replayed (algebraic step): a crafted link",
            ]
        elif i == "toy-chain":
            for lemma in ("toy-0", "toy-1"):
                if box_line(lemma) not in expected:
                    expected.append(box_line(lemma))
            expected.append(f"  {i:28s} replayed: rests on toy-0, toy-1")
            expected += [f"{pad}NOT replayed: {s}" for s in docs["toy-chain"]["not_replayed"]]
        elif i == "pin-pin0":
            expected.append(f"  {i:28s} replayed: {by[i]['boxes']} branch-pinning cells in arb")
            expected += [f"{pad}NOT replayed: {s}" for s in PIN_NOT_REPLAYED]
        elif box_line(i) not in expected:
            expected.append(box_line(i))
    # the closing line: 2 chain certificates; steps = the claim chain's unreplayed steps (1) + the link chain's 1
    steps = len(docs["toy-chain"]["not_replayed"]) + 1
    expected.append(
        f"  2 chain certificate(s): their inequality lemmas replayed in arb; {steps} step(s) NOT replayed (identities"
        " reduced by sympy, facts, tape cuts, exact covers: their evidence is in claims.json, not re-checked here)"
    )
    assert lines == expected


def test_replay_refuses_a_certificate_under_another_name(tmp_path, monkeypatch, ineq):
    doc = certificates.certificate("ineq", 0, ineq[0])
    _write(tmp_path, {"ineq-1": doc})
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay(tmp_path)
    assert str(e.value) == (
        "certificate ineq-1.json: its 'id' 'ineq-0' and its file name must both be 'ineq-0'"
        " (its claim 'ineq' and index 0)"
    )


def test_a_box_arb_proves_only_after_refinement_is_counted(ineq):
    # one cell, the whole [0, 1], no monotone step, stated bound 0: arb's plain enclosure of x(1 − x) − 0.3 on [0, 1]
    # is [0, 1] − 0.3, upper 0.7 > 0, so the replay bisects (REFINE_DEPTH levels): on 16 cells of width 1/16 the
    # product x·(1 − x) is at most 1/2 · 9/16 = 0.28125 < 0.3 (the cells beside 1/2 are the worst), so g ≤ 0 there:
    # replayed, with that one box counted as refined
    (rec,) = ineq
    doc = _json(certificates.certificate("ineq", 0, rec))
    doc["boxes"] = [{"cell": {}, "upper": certificates.dyadic_text(Fraction(0))}]
    assert certificates.REFINE_DEPTH == 4
    out = certificates.replay_certificate(doc, rec["function"], rec["domain"])
    assert out == {"id": "ineq-0", "boxes": 1, "refined": 1}
