"""Certificates of proved inequalities and their replay in arb (python-flint): tampering is rejected."""

import copy
import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import pytest

from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import certificates, checkers

ROOT = Path(__file__).resolve().parents[1]
SYMBOLIC = ROOT / "symbolic"


def _domain(box):
    return checkers.Domain("toy", tuple(box), lambda v: v, "toy box")


def _proved(expr, xs, box):
    """A certificate of g ≤ 0 from the prover, with the composed tape and the domain."""
    g = ca.Function("g", xs, [expr], [x.name() for x in xs], ["g"])
    dom = _domain(box)
    with certificates.collect() as log:
        ev = intervals.prove_inequality(g, dom)
    assert ev["proved"], ev
    (rec,) = log
    return certificates.certificate("toy", 0, rec), rec["function"], dom


@pytest.fixture(scope="module")
def toy():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return _proved(ca.sin(3 * x) * y + 0.3 * x * y - 1.2, [x, y], [("x", -2.0, 2.0), ("y", -1.0, 1.0)])


@pytest.fixture(scope="module")
def monotone():
    """An inequality the prover closes with a monotone face (g increasing in x)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    g = x - x * x / 4 + 0.001 * ca.sin(y) - 0.76  # max -0.009 at x = 1; the plain enclosure is far above 0
    cert, G, dom = _proved(g, [x, y], [("x", 0.0, 1.0), ("y", -3.0, 3.0)])
    assert any("monotone" in b for b in cert["boxes"]), cert
    return cert, G, dom


def test_a_proved_inequality_replays_in_arb(toy):
    cert, G, dom = toy
    assert len(cert["boxes"]) > 4  # bisected: a real tiling is checked
    out = certificates.replay_certificate(cert, G, dom)
    assert out == {"id": "toy-0", "boxes": len(cert["boxes"]), "refined": 0}


def test_the_certificate_text_is_exact(toy):
    cert, _, _ = toy
    for b in cert["boxes"]:
        q = certificates.parse_dyadic(b["upper"])
        assert q <= 0 and certificates.dyadic_text(q) == b["upper"]
    assert certificates.parse_dyadic(certificates.dyadic_text(certificates.parse_dyadic("0x3p-5"))) * 32 == 3


def test_a_dropped_box_is_a_gap(toy):
    cert, G, dom = toy
    bad = copy.deepcopy(cert)
    del bad["boxes"][3]
    with pytest.raises(certificates.ReplayError, match=r"certificate toy-0: gap: no box covers"):
        certificates.replay_certificate(bad, G, dom)


def test_a_duplicated_box_is_an_overlap(toy):
    cert, G, dom = toy
    bad = copy.deepcopy(cert)
    bad["boxes"].append(bad["boxes"][0])
    with pytest.raises(certificates.ReplayError, match="overlap"):
        certificates.replay_certificate(bad, G, dom)


def test_a_changed_bound_is_rejected(toy):
    cert, G, dom = toy
    bad = copy.deepcopy(cert)
    bad["boxes"][2]["upper"] = certificates.dyadic_text(certificates.parse_dyadic(bad["boxes"][2]["upper"]) * 8)
    with pytest.raises(certificates.ReplayError, match=r"box 2 .*arb encloses g with upper bound"):
        certificates.replay_certificate(bad, G, dom)
    bad["boxes"][2]["upper"] = "0x1p-3"
    with pytest.raises(certificates.ReplayError, match=r"box 2 .*> 0 is no proof"):
        certificates.replay_certificate(bad, G, dom)


def test_another_tape_is_rejected(toy):
    cert, _, dom = toy
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    other = ca.Function("g", [x, y], [ca.sin(3 * x) * y + 0.3 * x * y - 1.1], ["x", "y"], ["g"])
    with pytest.raises(certificates.ReplayError, match="tape hash"):
        certificates.replay_certificate(cert, dom.compose(other), dom)


def test_another_domain_is_rejected(toy):
    cert, G, _ = toy
    with pytest.raises(certificates.ReplayError, match="domain differs"):
        certificates.replay_certificate(cert, G, _domain([("x", -2.0, 2.0), ("y", -1.0, 1.5)]))


def test_a_cell_outside_the_domain_is_rejected(toy):
    cert, G, dom = toy
    bad = copy.deepcopy(cert)
    bad["boxes"][0]["cell"]["1"] = ["-0x1p1", "0x1p0"]
    with pytest.raises(certificates.ReplayError, match="not inside the domain"):
        certificates.replay_certificate(bad, G, dom)


def test_monotone_faces_replay_and_a_wrong_side_is_rejected(monotone):
    cert, G, dom = monotone
    certificates.replay_certificate(cert, G, dom)
    bad = copy.deepcopy(cert)
    k = next(i for i, b in enumerate(bad["boxes"]) if "monotone" in b)
    step = bad["boxes"][k]["monotone"][0]
    step[0][1] = {"hi": "lo", "lo": "hi"}[step[0][1]]
    with pytest.raises(certificates.ReplayError, match=rf"box {k} .*has no sign for the monotone step"):
        certificates.replay_certificate(bad, G, dom)


def test_a_false_inequality_gets_no_certificate():
    x = ca.SX.sym("x")
    g = ca.Function("g", [x], [x - 0.5], ["x"], ["g"])
    with certificates.collect() as log:
        ev = intervals.prove_inequality(g, _domain([("x", 0.0, 1.0)]))
    assert not ev["proved"]
    assert certificates.documents({"toy": log}) == {}


def test_a_lemma_box_needs_its_certificate(toy):
    cert, G, dom = toy
    chained = copy.deepcopy(cert)
    chained["id"] = "toy-1"
    chained["boxes"][0] = {"cell": chained["boxes"][0]["cell"], "lemma": "toy-0"}
    docs = {"toy-0": cert}

    def resolve(cid):
        if cid not in docs:
            raise certificates.ReplayError(f"certificate {cid!r} is not in the index")
        certificates.replay_certificate(docs[cid], G, dom)
        return docs[cid]

    certificates.replay_certificate(chained, G, dom, resolve)
    chained["boxes"][0]["lemma"] = "toy-9"
    with pytest.raises(certificates.ReplayError, match="toy-9"):
        certificates.replay_certificate(chained, G, dom, resolve)


def _committed_ids():
    index = json.loads((SYMBOLIC / "certificates" / "index.json").read_text())
    return [e["id"] for e in index["certificates"]]


def test_committed_certificates_are_what_the_claims_regenerate(tmp_path):
    from wheelbot_cas.base.atomic import AtomicWriter
    from wheelbot_cas.verify import claims

    ids = _committed_ids()
    proofs = {}
    # the claims in the index's order (the audit's), each run in a fresh context
    order = dict.fromkeys(json.loads((SYMBOLIC / "certificates" / f"{i}.json").read_text())["claim"] for i in ids)
    for cid in order:
        proofs[cid] = certificates.claim_proofs(claims.by_id(cid))  # with its chain certificate, if a chain
    w = AtomicWriter()
    certificates.add_certificate_files(w, tmp_path, proofs)
    w.commit()
    for p in sorted(tmp_path.iterdir()):
        assert p.read_text() == (SYMBOLIC / "certificates" / p.name).read_text(), f"symbolic/certificates/{p.name}"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in (SYMBOLIC / "certificates").iterdir())


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "wheelbot_cas", *args], capture_output=True, text=True, cwd=ROOT)


def test_verify_replay_accepts_the_committed_certificates():
    r = _cli("verify", "--replay")
    assert r.returncode == 0, r.stderr
    assert "certificates replayed" in r.stdout


def test_verify_replay_names_the_tampered_certificate_and_box(tmp_path):
    import shutil

    shutil.copytree(SYMBOLIC / "certificates", tmp_path / "certificates")
    shutil.copy(SYMBOLIC / "claims.json", tmp_path / "claims.json")
    cid = max(
        _committed_ids(), key=lambda i: len(json.loads((tmp_path / "certificates" / f"{i}.json").read_text())["boxes"])
    )
    p = tmp_path / "certificates" / f"{cid}.json"
    doc = json.loads(p.read_text())
    doc["boxes"][1]["upper"] = "-0x1p40"
    p.write_text(json.dumps(doc))
    r = _cli("verify", "--replay", "--out", str(tmp_path))
    assert r.returncode == 1
    assert f"certificate {cid}: box 1" in r.stderr
    (tmp_path / "certificates" / "index.json").unlink()
    r = _cli("verify", "--replay", "--out", str(tmp_path))
    assert r.returncode == 2 and "index.json" in r.stderr


def test_a_chain_certificate_rests_on_its_lemmas():
    """g = f0 · f1 with f0 ≤ 0 and −f1 ≤ 0 proved: the chain lists both and replays when both do."""
    x = ca.SX.sym("x")
    dom = _domain([("x", 0.5, 2.0)])
    f0 = ca.Function("f0", [x], [x - 3], ["x"], ["g"])
    f1 = ca.Function("f1", [x], [-(x * x + 1)], ["x"], ["g"])
    g = ca.Function("g", [x], [(x - 3) * (x * x + 1)], ["x"], ["g"])
    with certificates.collect() as log:
        assert intervals.prove_inequality(f0, dom)["proved"]
        assert intervals.prove_inequality(f1, dom)["proved"]
        certificates.record_chain(dom.compose(g), dom, [0, 1], "g = f0 * (-f1), f0 <= 0, -f1 >= 0")
        with pytest.raises(ValueError, match="earlier proved calls"):
            certificates.record_chain(dom.compose(g), dom, [5], "no such lemma")
    docs = certificates.documents({"toy": log})
    assert sorted(docs) == ["toy-0", "toy-1", "toy-2"] and docs["toy-2"]["lemmas"] == ["toy-0", "toy-1"]

    def resolve(cid):
        if cid not in docs:
            raise certificates.ReplayError(f"certificate {cid!r} is not in the index")
        rec = log[docs[cid]["index"]]
        certificates.replay_certificate(docs[cid], rec["function"], rec["domain"], resolve)
        return docs[cid]

    out = certificates.replay_certificate(docs["toy-2"], log[2]["function"], dom, resolve)
    assert out["lemmas"] == ["toy-0", "toy-1"]
    docs["toy-0"]["boxes"][0]["upper"] = "-0x1p40"  # a lemma that no longer replays sinks the chain
    with pytest.raises(certificates.ReplayError, match="toy-0"):
        certificates.replay_certificate(docs["toy-2"], log[2]["function"], dom, resolve)


def test_a_malformed_certificate_is_a_replay_error(toy):
    cert, G, dom = toy
    bad = copy.deepcopy(cert)
    del bad["boxes"][0]["upper"]
    with pytest.raises(certificates.ReplayError, match=r"certificate toy-0: box 0 .*no exact upper bound"):
        certificates.replay_certificate(bad, G, dom)
    bad = copy.deepcopy(cert)
    bad["boxes"][0]["cell"] = {"0": ["not a number", "0x1p0"]}
    with pytest.raises(certificates.ReplayError, match=r"certificate toy-0: malformed \(ValueError"):
        certificates.replay_certificate(bad, G, dom)


def test_a_forged_monotone_step_across_a_kink_is_rejected():
    x = ca.SX.sym("x")
    cert, G, dom = _proved(ca.fabs(x) - 2, [x], [("x", -1.0, 1.0)])
    certificates.replay_certificate(cert, G, dom)
    bad = copy.deepcopy(cert)
    bad["boxes"][0]["monotone"] = [[[0, "hi"]]]  # |x| is not monotone on [-1, 1]: its derivative jumps at 0
    with pytest.raises(certificates.ReplayError, match="monotone step on a box where g may be undefined or"):
        certificates.replay_certificate(bad, G, dom)


@pytest.fixture(scope="module")
def two_proved():
    """One claim ``toy`` whose run proves two inequalities: its prover calls and their certificate documents."""
    from types import SimpleNamespace

    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    dom = _domain([("x", -2.0, 2.0), ("y", -1.0, 1.0)])
    with certificates.collect() as log:
        for g in (ca.sin(3 * x) * y - 1.2, 0.3 * x * y - 1):
            assert intervals.prove_inequality(ca.Function("g", [x, y], [g], ["x", "y"], ["g"]), dom)["proved"]
    docs = json.loads(json.dumps(certificates.documents({"toy": log})))
    assert sorted(docs) == ["toy-0", "toy-1"]
    calls = [
        SimpleNamespace(function=r["function"], domain=r["domain"], chain=None, claim_chain=None, proved=True)
        for r in log
    ]
    return calls, docs


def _replay(tmp_path, monkeypatch, calls, docs, files=None):
    """``certificates.replay`` of a folder with ``docs`` saved under ``files`` (default: their ids)."""
    cdir = tmp_path / "certificates"
    cdir.mkdir()
    names = files or list(docs)
    for name, d in zip(names, docs.values(), strict=True):
        (cdir / f"{name}.json").write_text(json.dumps(d))
    index = {"format": certificates.FORMAT, "certificates": [{"id": n, "claim": "toy", "boxes": 0} for n in names]}
    (cdir / "index.json").write_text(json.dumps(index))
    monkeypatch.setattr(certificates, "rebuild", lambda claim_ids, pinning=None: {"toy": calls})
    return certificates.replay(tmp_path)


def test_two_untampered_certificates_replay(two_proved, tmp_path, monkeypatch):
    calls, docs = two_proved
    assert [o["id"] for o in _replay(tmp_path, monkeypatch, calls, docs)] == ["toy-0", "toy-1"]


@pytest.mark.parametrize("rename_id", [True, False])
def test_a_copy_of_one_certificate_cannot_stand_in_for_another(two_proved, tmp_path, monkeypatch, rename_id):
    """toy-0's document saved as toy-1.json (its id changed to toy-1 or not): toy-1 would never be replayed."""
    calls, docs = two_proved
    fake = copy.deepcopy(docs["toy-0"])
    if rename_id:
        fake["id"] = "toy-1"
    with pytest.raises(certificates.ReplayError, match="toy-1"):
        _replay(tmp_path, monkeypatch, calls, {"toy-0": docs["toy-0"], "toy-1": fake})


def test_a_certificate_listed_twice_is_rejected(two_proved, tmp_path, monkeypatch):
    calls, docs = two_proved
    with pytest.raises(certificates.ReplayError, match="twice"):
        _replay(tmp_path, monkeypatch, calls, {"a": docs["toy-0"], "b": docs["toy-0"]}, files=["toy-0", "toy-0"])
