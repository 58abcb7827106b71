"""A certificate's box that rests on a lemma (``{"cell": …, "lemma": "<id>"}``, certificates module docstring item 4):
each of the replay's four refusals, with its message, and the boundary of the containment check (a lemma whose
domain is exactly the box's cell is accepted; one end of the cell a dyadic step outside it is refused).

Session 18 (issue 17): session 17's sample left ``certificates._replay`` 189 with no covering test — no selected
test reached the refusal of a lemma whose domain does not contain the box — and none reached the other three.
"""

import copy
import re
from fractions import Fraction

import casadi as ca
import pytest

from tests.verify import test_evidence_whole_certificates as whole
from tests.verify import test_paths_certificates as paths
from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import certificates, checkers

ineq = whole.ineq  # x(1 − x) − 0.3 ≤ 0 on [0, 1], proved in several boxes (a module fixture, built once)

X, Y, A = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("a")
#: g = sin(3x) y + 0.3 x y − a ≤ 0 on x ∈ [−2, 2], y ∈ [−1, 1] with the fixed input a = 1.2 (max ≈ −0.05): the prover
#: bisects, so box 0 is a proper sub-cell of the domain
BOX = (("x", -2.0, 2.0), ("y", -1.0, 1.0), ("a", 1.2, 1.2))


@pytest.fixture(scope="module")
def proved():
    g = ca.Function("g", [X, Y, A], [ca.sin(3 * X) * Y + 0.3 * X * Y - A], ["x", "y", "a"], ["g"])
    dom = checkers.Domain("toy", BOX, lambda v: v, "toy box")
    with certificates.collect() as log:
        ev = intervals.prove_inequality(g, dom)
    assert ev["proved"], ev
    (rec,) = log
    cert = certificates.certificate("toy", 0, rec)
    assert len(cert["boxes"]) > 1 and "upper" in cert["boxes"][0]
    return cert, rec["function"], dom


def _chained(cert):
    """toy-1: toy-0 with its box 0 resting on the lemma toy-0 (its cell kept, its bound dropped)."""
    c = copy.deepcopy(cert)
    c["id"] = "toy-1"
    c["boxes"][0] = {"cell": c["boxes"][0]["cell"], "lemma": "toy-0"}
    return c


def _box0(cert, G, dom):
    """Box 0's cell as exact ends per free input, and the text the replay names it by."""
    root, free = certificates._box_fractions(cert, dom)
    cells = certificates._cells(cert, root, free)
    return cells[0], free, f"box 0 {certificates._describe(cells[0], free)}"


def _refused(chained, G, dom, resolve, message):
    with pytest.raises(certificates.ReplayError) as e:
        certificates.replay_certificate(chained, G, dom, resolve)
    assert str(e.value) == f"certificate toy-1: {message}"


def test_a_lemma_box_replays_when_its_lemma_is_about_the_same_tape_and_contains_the_box(proved):
    cert, G, dom = proved
    out = certificates.replay_certificate(_chained(cert), G, dom, lambda cid: {"toy-0": cert}.get(cid))
    assert out == {"id": "toy-1", "boxes": len(cert["boxes"]), "refined": 0}


@pytest.mark.parametrize("resolve", [None, lambda cid: None], ids=["no resolver", "unknown id"])
def test_a_lemma_that_cannot_be_resolved_is_refused(proved, resolve):
    cert, G, dom = proved
    _, _, where = _box0(cert, G, dom)
    _refused(_chained(cert), G, dom, resolve, f"{where}: lemma 'toy-0' cannot be resolved")


def test_a_lemma_about_another_tape_is_refused(proved):
    cert, G, dom = proved
    _, _, where = _box0(cert, G, dom)
    other = dict(copy.deepcopy(cert), tape_sha256="0" * 64)
    _refused(_chained(cert), G, dom, lambda cid: other, f"{where}: lemma toy-0 is about another tape")


@pytest.mark.parametrize(
    "tamper",
    [
        lambda d: d[2].__setitem__(1, certificates.dyadic_text(Fraction(2))),  # a ∈ [2, 1.2]: another fixed value
        lambda d: d[2].__setitem__(2, certificates.dyadic_text(Fraction(2))),
        lambda d: d[1].__setitem__(0, "z"),  # an input renamed
        lambda d: d.pop(),  # the fixed input dropped
    ],
    ids=["fixed lower end", "fixed upper end", "renamed input", "dropped input"],
)
def test_a_lemma_about_other_fixed_inputs_is_refused(proved, tamper):
    cert, G, dom = proved
    _, _, where = _box0(cert, G, dom)
    other = copy.deepcopy(cert)
    tamper(other["domain"])
    _refused(
        _chained(cert), G, dom, lambda cid: other, f"{where}: lemma toy-0 is about other values of the fixed inputs"
    )


def _lemma_on(cert, cell, free):
    """toy-0's document with its free inputs' domain set to ``cell`` (exact dyadic ends)."""
    lemma = copy.deepcopy(cert)
    for i in free:
        lemma["domain"][i][1:] = [certificates.dyadic_text(cell[i][0]), certificates.dyadic_text(cell[i][1])]
    return lemma


def test_a_lemma_whose_domain_is_the_box_exactly_is_accepted(proved):
    cert, G, dom = proved
    cell, free, _ = _box0(cert, G, dom)
    lemma = _lemma_on(cert, cell, free)
    assert lemma["domain"] != cert["domain"]  # box 0 is a proper sub-cell
    certificates.replay_certificate(_chained(cert), G, dom, lambda cid: lemma)


@pytest.mark.parametrize("end", [0, 1], ids=["lower", "upper"])
@pytest.mark.parametrize("var", [0, 1], ids=["x", "y"])
def test_a_lemma_whose_domain_misses_an_end_of_the_box_is_refused(proved, var, end):
    cert, G, dom = proved
    cell, free, where = _box0(cert, G, dom)
    narrow = [list(c) for c in cell]
    step = (cell[var][1] - cell[var][0]) / 1024
    narrow[var][end] += step if end == 0 else -step  # the lemma's domain one 1/1024 of the cell inside
    lemma = _lemma_on(cert, narrow, free)
    _refused(_chained(cert), G, dom, lambda cid: lemma, f"{where}: lemma toy-0's domain does not contain the box")


def test_the_box_is_named_by_its_index_and_its_free_inputs_ends(proved):
    cert, G, dom = proved
    cell, free, where = _box0(cert, G, dom)
    assert free == [0, 1]  # a is fixed: not a coordinate of a cell
    lo_x, hi_x = (float(v) for v in cell[0])
    assert re.fullmatch(r"box 0 \{0: \[-?[\d.e-]+, -?[\d.e-]+\], 1: \[-?[\d.e-]+, -?[\d.e-]+\]\}", where), where
    assert where.startswith(f"box 0 {{0: [{lo_x:.9g}, {hi_x:.9g}], 1: [")


def test_the_replay_of_a_folder_refuses_a_lemma_that_is_not_in_its_index(tmp_path, monkeypatch, ineq):
    """certificates.replay (``verify --replay``) resolves a box's lemma in the folder's index: an id that is not
    there is refused by name (the crafted folder of test_mutation_classes_s16's circular-chain test)."""
    message = paths._replay_with_box0_resting_on(tmp_path, monkeypatch, "ineq", ineq, "ineq-9")
    assert message == "certificate 'ineq-9' is referenced but not in the index"
