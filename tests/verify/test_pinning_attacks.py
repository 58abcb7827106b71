"""Adversarial tests of branch pinning in ``check_identity`` and of its certificate replay.

Each identity below is false exactly on a tie set (a set of measure zero, or a face of the box) that only
the branch analysis can reach, or is undefined on one side exactly there; branch pinning must never make
one of them ``proved``. The true companions check that the attack is about the tie and not about an
identity the checker cannot prove anyway. The replay tests tamper with branch-pinning certificates.
"""

import copy
import json

import casadi as ca
import pytest

from wheelbot_cas.verify import certificates, check_identity

#: the switch domain of test_pinning (χ = χ_b + s·w): the tie s = 0 is inside the box, not at a sample's centre
SWITCH = {"chi_b": (0.5, 1.5), "w": (0.25, 2.0), "s": (-0.4, 1.3)}
#: two variables whose ties x = 0, y = 0, x = y lie inside the box, off the centres of halvings
XY = {"x": (-0.7, 1.1), "y": (-0.6, 1.3)}


def _pair(box, build):
    v = {n: ca.SX.sym(n) for n in box}
    lhs, rhs = build(v)
    syms = [v[n] for n in box]
    return (
        ca.Function("lhs", syms, [ca.SX(lhs)], list(box), ["out"]),
        ca.Function("rhs", syms, [ca.SX(rhs)], list(box), ["out"]),
    )


def _chi(v):
    return v["chi_b"] + v["s"] * v["w"]


def _value(f, box, point):
    return float(f(*[point[n] for n in box]))


def _differs(lhs, rhs, box, point) -> bool:
    a, b = _value(lhs, box, point), _value(rhs, box, point)
    return not (a == b or abs(a - b) <= 1e-12)  # NaN on one side counts as a difference


def _not_proved_and_honest(box, build, tie_point):
    """The identity differs at ``tie_point`` (ground truth); the checker must not prove it, and a refutation
    must come with a real counterexample."""
    lhs, rhs = _pair(box, build)
    assert _differs(lhs, rhs, box, tie_point), "ground truth: the attack must be a false identity"
    r = check_identity(lhs, rhs, box)
    assert r.verdict != "proved", r.evidence
    if r.verdict == "refuted":
        assert _differs(lhs, rhs, box, r.counterexample), r.evidence
    return r


# -- ties in two variables, and ties on the box's face ---------------------------------------------------------
def test_product_tie_on_two_crossing_lines_is_not_proved():
    """x·y > 0 vs x·y ≥ 0: the tie x·y = 0 is two crossing lines; no single linear pin holds on a box."""
    r = _not_proved_and_honest(
        XY,
        lambda v: (ca.if_else(v["x"] * v["y"] > 0, 1, 0), ca.if_else(v["x"] * v["y"] >= 0, 1, 0)),
        {"x": 0.0, "y": 0.5},
    )
    assert r.verdict == "refuted", r.evidence


def test_tie_on_a_diagonal_slice_x_equals_y_is_not_proved():
    """(x − y)·w > 0 vs ≥ 0 with w > 0: pinning divides w out and pins the non-numeric slice x = y."""
    box = {"x": (-0.7, 1.1), "y": (-0.6, 1.3), "w": (0.25, 2.0)}
    r = _not_proved_and_honest(
        box,
        lambda v: (
            ca.if_else((v["x"] - v["y"]) * v["w"] > 0, 1, 0),
            ca.if_else((v["x"] - v["y"]) * v["w"] >= 0, 1, 0),
        ),
        {"x": 0.3, "y": 0.3, "w": 1.0},
    )
    assert r.verdict == "refuted", r.evidence


def test_difference_on_the_box_face_where_a_factor_vanishes_is_not_proved():
    """x·y > 0 vs y > 0 on x ∈ [0, 1]: equal wherever x > 0, differ on the face x = 0 (y > 0), where the
    factor x that pinning would divide out vanishes: no sub-box touching the face has x of strict sign."""
    box = {"x": (0.0, 1.0), "y": (-0.6, 1.1)}
    _not_proved_and_honest(
        box,
        lambda v: (ca.if_else(v["x"] * v["y"] > 0, 1, 0), ca.if_else(v["y"] > 0, 1, 0)),
        {"x": 0.0, "y": 0.5},
    )


def test_factor_vanishing_on_a_face_true_and_false():
    """s·w ≥ 0 vs s ≥ 0: true where w > 0 on the whole box (pinning may prove it), false with w = 0 on a face."""
    build = lambda v: (ca.if_else(v["s"] * v["w"] >= 0, 1, 0), ca.if_else(v["s"] >= 0, 1, 0))  # noqa: E731
    r = check_identity(*_pair({"s": (-1.0, 1.3), "w": (0.25, 2.0)}, build), {"s": (-1.0, 1.3), "w": (0.25, 2.0)})
    assert r.verdict in ("proved", "holds-numerically", "inconclusive"), r.evidence  # true: never refuted
    _not_proved_and_honest({"s": (-1.0, 1.3), "w": (0.0, 2.0)}, build, {"s": -0.5, "w": 0.0})


def test_tie_on_the_face_of_the_box_is_not_proved():
    """The strict-vs-closed identity of test_pinning with the tie s = 0 on the box's face instead of inside."""
    box = dict(SWITCH, s=(0.0, 1.3))
    _not_proved_and_honest(
        box,
        lambda v: (ca.if_else(_chi(v) > v["chi_b"], 1, 0), ca.if_else(_chi(v) >= v["chi_b"], 1, 0)),
        {"chi_b": 1.0, "w": 1.0, "s": 0.0},
    )


# -- signs the conditions require -----------------------------------------------------------------------------
def test_a_non_strict_product_does_not_make_its_factor_nonzero():
    """x·y ≤ 0 and x ≥ 0 do not give x > 0 (only a strict product would): the identities differ at x = 0."""
    _not_proved_and_honest(
        XY,
        lambda v: (
            ca.if_else(v["x"] * v["y"] <= 0, ca.if_else(v["x"] >= 0, 1, 0), 0),
            ca.if_else(v["x"] * v["y"] <= 0, ca.if_else(v["x"] > 0, 1, 0), 0),
        ),
        {"x": 0.0, "y": 0.5},
    )


def test_a_strict_product_with_the_tie_in_the_other_factor_is_not_proved():
    """x·y < 0 makes x ≠ 0, but the identities differ at the tie y = 0 of the other condition."""
    _not_proved_and_honest(
        XY,
        lambda v: (
            ca.if_else(v["x"] * (v["y"] - 0.3) < 0, ca.if_else(v["x"] * v["y"] >= 0, 1, 0), 0),
            ca.if_else(v["x"] * (v["y"] - 0.3) < 0, ca.if_else(v["x"] * v["y"] > 0, 1, 0), 0),
        ),
        {"x": 0.5, "y": 0.0},
    )


# -- the difference on the pinned slice --------------------------------------------------------------------------
def test_slice_difference_nonzero_on_part_of_the_slice_is_refuted():
    """On the tie s = 0 the difference is max(w − 1, 0): zero on half the slice, not on the other half."""
    r = _not_proved_and_honest(
        SWITCH,
        lambda v: (
            ca.if_else(_chi(v) > v["chi_b"], 0, ca.if_else(_chi(v) >= v["chi_b"], ca.fmax(v["w"] - 1, 0), 0)),
            ca.SX(0),
        ),
        {"chi_b": 1.0, "w": 1.5, "s": 0.0},
    )
    assert r.verdict == "refuted", r.evidence
    assert r.counterexample["s"] == 0.0


def test_sign_squared_is_not_one_at_its_tie():
    """sign(s·w)² = 1 except at s = 0 (sign = 0 there)."""
    r = _not_proved_and_honest(
        SWITCH, lambda v: (ca.sign(v["s"] * v["w"]) ** 2, ca.SX(1)), {"chi_b": 1.0, "w": 1.0, "s": 0.0}
    )
    assert r.verdict == "refuted", r.evidence


def test_fabs_tie_is_not_proved():
    """|χ − χ_b| > 0 is false exactly at the tie s = 0."""
    r = _not_proved_and_honest(
        SWITCH,
        lambda v: (ca.if_else(ca.fabs(_chi(v) - v["chi_b"]) > 0, 1, 0), ca.SX(1)),
        {"chi_b": 1.0, "w": 1.0, "s": 0.0},
    )
    assert r.verdict == "refuted", r.evidence


def test_fmax_derivative_at_its_tie_is_not_proved():
    """d/dχ fmax(χ, χ_b) by AD vs the step χ > χ_b: CasADi's AD takes half at the tie, the step 0."""

    def build(v):
        c = ca.SX.sym("c")
        d = ca.substitute(ca.jacobian(ca.fmax(c, v["chi_b"]), c), c, _chi(v))
        return d, ca.if_else(_chi(v) > v["chi_b"], 1, 0)

    r = _not_proved_and_honest(SWITCH, build, {"chi_b": 1.0, "w": 1.0, "s": 0.0})
    assert r.verdict == "refuted", r.evidence


def test_equality_test_at_its_tie_is_not_proved():
    """(s·w == 0) is true only at the tie s = 0 (w > 0 divides out): 5 there, 1 elsewhere."""
    r = _not_proved_and_honest(
        SWITCH, lambda v: (ca.if_else(v["s"] * v["w"] == 0, 5, 1), ca.SX(1)), {"chi_b": 1.0, "w": 1.0, "s": 0.0}
    )
    assert r.verdict == "refuted", r.evidence


def test_if_else_on_a_non_boolean_is_not_proved_at_its_zero():
    """if_else(s·w, 1, 0): its taken side records no condition (s·w ≠ 0 is no interval); false at s = 0."""
    _not_proved_and_honest(
        SWITCH, lambda v: (ca.if_else(v["s"] * v["w"], 1, 0), ca.SX(1)), {"chi_b": 1.0, "w": 1.0, "s": 0.0}
    )


# -- undefined on the tie --------------------------------------------------------------------------------------
#: found by review (pre-existing): ``checkers.joint`` built the tape it checks with ``{"cse": True}``; CasADi's
#: common subexpression elimination merged w·(s·w) and (s·w)·w into one node and the quotient became x/x, which SX
#: simplifies to 1: the checked tape was 1 where the user's lhs is 0/0 = NaN, and a false identity was proved.
#: joint is built without cse now; these are its regression tests


def test_nan_at_the_tie_nonlinear_denominator_is_not_proved():
    """(s·w·w)/(w·(χ − χ_b)) is 1 off the tie and 0/0 = NaN on it: lhs is undefined where rhs = 1."""
    _not_proved_and_honest(
        SWITCH,
        lambda v: (
            # (s·w·w)/(w·(χ − χ_b)): two SX nodes, so that CasADi does not cancel them to 1
            ca.if_else(_chi(v) >= v["chi_b"], (v["s"] * v["w"] * v["w"]) / (v["w"] * (_chi(v) - v["chi_b"])), 1),
            ca.SX(1),
        ),
        {"chi_b": 1.0, "w": 1.0, "s": 0.0},
    )


def test_nan_at_the_tie_linear_denominator_is_not_proved():
    """(s/2)/(s/2) on the branch s·w ≥ 0: NaN exactly at the tie s = 0, where the branch conditions pin s = 0."""

    def build(v):
        s, w = v["s"], v["w"]
        half = (s * w - (0.5 * s) * w) / w  # s/2 as another SX node than 0.5·s (CasADi would cancel x/x)
        return ca.if_else(s * w >= 0, half / (0.5 * s), 1), ca.SX(1)

    _not_proved_and_honest(
        SWITCH,
        build,
        {"chi_b": 1.0, "w": 1.0, "s": 0.0},
    )


def test_nan_on_a_line_without_any_branch_is_not_proved():
    """The smallest reproducer: no branch at all; (x·y·y)/(y·(x·y)) is NaN on the line x = 0, rhs is 1."""
    box = {"x": (-0.7, 1.1), "y": (0.5, 2.0)}
    _not_proved_and_honest(
        box, lambda v: ((v["x"] * v["y"] * v["y"]) / (v["y"] * (v["x"] * v["y"])), ca.SX(1)), {"x": 0.0, "y": 1.0}
    )


def test_the_checked_joint_tape_has_the_values_of_lhs():
    """The diagnosis: the joint tape the checker works on is not the lhs it was given (NaN vs 1 at x = 0)."""
    from wheelbot_cas.verify import checkers

    lhs, rhs = _pair({"x": 0, "y": 0}, lambda v: ((v["x"] * v["y"] * v["y"]) / (v["y"] * (v["x"] * v["y"])), ca.SX(1)))
    joint_lhs = float(checkers.joint(lhs, rhs)(0.0, 1.0)[0])
    own = float(lhs(0.0, 1.0))
    assert own != own  # lhs is NaN there (ground truth)
    assert joint_lhs != joint_lhs, f"the joint tape gives {joint_lhs} where lhs is NaN"


def test_division_by_the_pinned_variable_cancelled_by_sympy_is_not_proved():
    """(s·w + s)/s on the branch χ ≥ χ_b: sympy reduces it to w + 1, the tape is 0/0 = NaN on the tie s = 0."""
    _not_proved_and_honest(
        SWITCH,
        lambda v: (ca.if_else(_chi(v) >= v["chi_b"], (v["s"] * v["w"] + v["s"]) / v["s"], v["w"] + 1), v["w"] + 1),
        {"chi_b": 1.0, "w": 1.0, "s": 0.0},
    )


# -- the certificate replay --------------------------------------------------------------------------------------
def _strict_vs_closed_true(v):
    d2 = (_chi(v) - v["chi_b"]) ** 2
    return ca.if_else(_chi(v) > v["chi_b"], d2, 0), ca.if_else(_chi(v) >= v["chi_b"], d2, 0)


def _strict_vs_closed_true_other(v):
    d3 = (_chi(v) - v["chi_b"]) ** 3
    return ca.if_else(_chi(v) > v["chi_b"], d3, 0), ca.if_else(_chi(v) >= v["chi_b"], d3, 0)


@pytest.fixture(scope="module")
def two_pinned():
    """One claim ``toy`` with two identities proved by branch pinning: its log and its certificate documents."""
    with certificates.collect() as log:
        for build in (_strict_vs_closed_true, _strict_vs_closed_true_other):
            r = check_identity(*_pair(SWITCH, build), SWITCH)
            assert r.verdict == "proved", r.evidence
    docs = json.loads(json.dumps(certificates.documents({"toy": log})))
    assert sorted(docs) == ["toy-pin0", "toy-pin1"]
    return log, docs


def _replay_folder(tmp_path, monkeypatch, log, docs):
    """``certificates.replay`` of a folder with ``docs``, the claim's run rebuilt as ``log`` (no claim registry)."""
    cdir = tmp_path / "certificates"
    cdir.mkdir()
    for cid, d in docs.items():
        (cdir / f"{cid}.json").write_text(json.dumps(d))
    index = {
        "format": certificates.FORMAT,
        "certificates": [{"id": cid, "claim": d["claim"], "boxes": 0} for cid, d in docs.items()],
    }
    (cdir / "index.json").write_text(json.dumps(index))

    def rebuild(claim_ids, pinning=None):
        if pinning is not None:
            pinning["toy"] = list(log.pinning)
        return {"toy": []}

    monkeypatch.setattr(certificates, "rebuild", rebuild)
    return certificates.replay(tmp_path)


def test_replay_of_untampered_pinning_certificates_passes(two_pinned, tmp_path, monkeypatch):
    log, docs = two_pinned
    out = _replay_folder(tmp_path, monkeypatch, log, docs)
    assert [o["id"] for o in out] == ["toy-pin0", "toy-pin1"]


def test_replay_rejects_a_missing_pinning_certificate(two_pinned, tmp_path, monkeypatch):
    log, docs = two_pinned
    with pytest.raises(certificates.ReplayError) as err:
        _replay_folder(tmp_path, monkeypatch, log, {"toy-pin0": docs["toy-pin0"]})
    assert (
        str(err.value)
        == "claim toy: its run proves 2 identities by branch pinning, pinning certificates for identities [0]"
    )


def test_replay_rejects_a_duplicate_standing_in_for_another_identity(two_pinned, tmp_path, monkeypatch):
    log, docs = two_pinned
    fake = copy.deepcopy(docs["toy-pin0"])
    fake["id"] = "toy-pin1"  # the index (and file name) say toy-pin1; "index" stays 0
    with pytest.raises(certificates.ReplayError):
        _replay_folder(tmp_path, monkeypatch, log, {"toy-pin0": docs["toy-pin0"], "toy-pin1": fake})


def test_replay_rejects_a_duplicate_file_with_its_own_id(two_pinned, tmp_path, monkeypatch):
    log, docs = two_pinned
    with pytest.raises(certificates.ReplayError):
        _replay_folder(
            tmp_path, monkeypatch, log, {"toy-pin0": docs["toy-pin0"], "toy-pin1": copy.deepcopy(docs["toy-pin0"])}
        )


def test_replay_rejects_a_certificate_of_the_other_identity_with_swapped_index(two_pinned):
    """pin1's cells against record 0 (its index changed to 0): a different tape."""
    log, docs = two_pinned
    fake = copy.deepcopy(docs["toy-pin1"])
    fake["index"] = 0
    with pytest.raises(certificates.ReplayError):
        certificates.replay_pinning(fake, log.pinning[0])


def test_replay_accepts_a_pinned_cell_split_in_two(two_pinned):
    """A pinned cell replaced by its two halves is a finer tiling whose every cell arb dismisses again (one
    half pinned to the slice, or both if it lies on their common face): a valid certificate, accepted."""
    log, docs = two_pinned
    doc = docs["toy-pin0"]
    rec = log.pinning[0]
    k = next(i for i, c in enumerate(doc["combinations"]) if any(e["by"].startswith("pinned") for e in c["leaves"]))
    d = copy.deepcopy(doc)
    leaves = d["combinations"][k]["leaves"]
    j = next(i for i, e in enumerate(leaves) if e["by"].startswith("pinned"))
    e = leaves.pop(j)
    s_lo, s_hi = (certificates.parse_dyadic(t) for t in e["cell"]["2"])
    mid = certificates.dyadic_text((s_lo + s_hi) / 2)
    lo_half, hi_half = copy.deepcopy(e), copy.deepcopy(e)
    lo_half["cell"]["2"][1] = mid
    hi_half["cell"]["2"][0] = mid
    leaves.extend([lo_half, hi_half])
    out = certificates.replay_pinning(d, rec)  # a finer tiling whose cells arb dismisses is a valid certificate
    assert out["boxes"] == sum(len(c["leaves"]) for c in doc["combinations"]) + 1


def _claims_with_pinned_toy(tmp_path):
    """claims.json recording the claim ``toy`` as proved, its identity settled by branch pinning."""
    doc = {
        "claims": [
            {
                "id": "toy",
                "verdict": "proved",
                "evidence": {"identity": {"verdict": "proved", "branch_pinning": {"settled": True}}},
            }
        ]
    }
    (tmp_path / "claims.json").write_text(json.dumps(doc))


def test_replay_rejects_a_pinned_claim_whose_certificates_were_all_removed(two_pinned, tmp_path, monkeypatch):
    """claims.json says ``toy`` was proved by branch pinning and the folder has none of its certificates: the claim
    is rebuilt anyway (claims.json names it) and refused, naming it (session 14's mutation sample: with the claims
    of claims.json not read as pinned, this folder replayed with no error)."""
    log, _ = two_pinned
    _claims_with_pinned_toy(tmp_path)
    with pytest.raises(certificates.ReplayError) as err:
        _replay_folder(tmp_path, monkeypatch, log, {})
    assert (
        str(err.value)
        == "claim toy: its run proves 2 identities by branch pinning, pinning certificates for identities []"
    )


def test_replay_rejects_a_missing_pinning_certificate_naming_the_ones_left(two_pinned, tmp_path, monkeypatch):
    log, docs = two_pinned
    _claims_with_pinned_toy(tmp_path)
    with pytest.raises(certificates.ReplayError) as err:
        _replay_folder(tmp_path, monkeypatch, log, {"toy-pin1": docs["toy-pin1"]})
    assert (
        str(err.value)
        == "claim toy: its run proves 2 identities by branch pinning, pinning certificates for identities [1]"
    )


@pytest.mark.parametrize(
    "doc, pinned",
    [
        ({"claims": [{"id": "a", "verdict": "proved", "evidence": {"branch_pinning": {"settled": True}}}]}, ["a"]),
        # nested under a proved identity, or in a list of parts
        (
            {"claims": [{"id": "a", "verdict": "proved", "evidence": {"p": [{"branch_pinning": {"settled": True}}]}}]},
            ["a"],
        ),  # fmt: skip
        # not settled, or under an identity that is not proved, or a claim that is not proved: no pinning to replay
        ({"claims": [{"id": "a", "verdict": "proved", "evidence": {"branch_pinning": {"settled": False}}}]}, []),
        (
            {
                "claims": [
                    {
                        "id": "a",
                        "verdict": "proved",
                        "evidence": {"i": {"verdict": "refuted", "branch_pinning": {"settled": True}}},
                    }
                ]
            },
            [],
        ),  # fmt: skip
        ({"claims": [{"id": "a", "verdict": "refuted", "evidence": {"branch_pinning": {"settled": True}}}]}, []),
        # a proved correction is its own certificate claim
        (
            {
                "claims": [
                    {
                        "id": "a",
                        "verdict": "refuted",
                        "correction_verdict": "proved",
                        "correction_evidence": {"branch_pinning": {"settled": True}},
                    }
                ]
            },
            [certificates.correction_id("a")],
        ),  # fmt: skip
    ],
)
def test_the_pinned_claims_of_claims_json(doc, pinned):
    assert certificates._pinned_claims(doc) == pinned


def test_a_pinned_cell_the_rebuilt_identity_no_longer_vanishes_on_is_refused_naming_it(two_pinned):
    """The graph changed under a committed certificate: the rebuilt identity's difference on the pinned slice is
    no longer 0 (here −s²w² + 1, which is 1 on s = 0). arb does not dismiss the cell; the refusal names the
    certificate, the combination, the cell and the reason the certificate stated."""
    log, docs = two_pinned
    rec = copy.deepcopy(log.pinning[0])
    (diff,) = rec["combinations"][0]["diffs"]
    rec["combinations"][0]["diffs"] = [diff + 1]
    doc = docs["toy-pin0"]
    stated = doc["combinations"][0]["leaves"][0]["by"]
    assert stated.startswith("pinned")
    with pytest.raises(certificates.ReplayError) as err:
        certificates.replay_pinning(doc, rec)
    msg = str(err.value)
    head = f"certificate toy-pin0: combination 0 ({doc['combinations'][0]['outcomes']}) cell 0 "
    assert msg.startswith(head) and msg.endswith(f": arb does not dismiss it (stated: {stated})"), msg
    assert certificates.replay_pinning(doc, log.pinning[0])["boxes"] >= 1  # the untampered record replays
