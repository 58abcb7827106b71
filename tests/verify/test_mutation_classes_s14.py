"""The classes of session 14's verify survivors (issue 17 item 5), each asserted whole.

Session 14's mutation sample (seed 7, ``tools/mutation-results/judgements-2026-12-24-s14.json``) left nine
non-equivalent mutants alive; the tests of the replay's two (a claims.json's branch-pinned claim, a pinned cell the
rebuilt identity no longer vanishes on) are in ``test_pinning_attacks.py``, the ideal-plant comparison's whole text
in ``test_claims_plant_unit.py``. Here:

* the default positioning domain is the gain **box** (a soundness class: with the Fig. 6 gain point as the default,
  "K1 ≤ 4 on the positioning domain" was *proved*), and an unknown ``gains`` is refused;
* :data:`checkers.RELATIONS_MAX`: more relations and no Gröbner basis is computed;
* the interface of the (30) abstract Functions, eq16's factor labels, the mutation page's full-mode line, the
  searches' ideal base scenarios.
"""

from __future__ import annotations

import pytest
import sympy

from wheelbot_cas.config.scenario import Field, Obstacle, Robot, Scenario, Sim
from wheelbot_cas.verify import checkers, claims, mutation, search
from wheelbot_cas.verify.claims import avoidance, common, positioning

# --- the positioning domain's gains -------------------------------------------------------------------------------


def test_the_default_positioning_domain_is_the_gain_box():
    box = {name: (lo, hi) for name, lo, hi in common.positioning_domain().box}
    assert (box["K1"], box["Kp"], box["Ki"], box["u_max"]) == ((0.1, 10.0), (0.1, 5.0), (1e-5, 1.0), (0.01, 1.0))
    assert common.positioning_domain().box == common.positioning_domain(gains="box").box


def test_a_statement_false_off_the_fig6_gains_is_not_proved_on_the_default_domain():
    # K1 ≤ 4 holds at Fig. 6's K1 = 4 and fails on the box's K1 ∈ (4, 10]: refuted on the default domain, proved
    # only where the gains are fixed to Fig. 6
    assert common.ineq(common.S["K1"] - 4.0, common.positioning_domain(), "k1_le_4").verdict == "refuted"
    assert common.ineq(common.S["K1"] - 4.0, common.positioning_domain(gains="fig6"), "k1_le_4").verdict == "proved"


@pytest.mark.parametrize("gains", ["Box", "fig-6", "", None])
def test_an_unknown_gains_choice_is_refused(gains):
    with pytest.raises(ValueError, match=r"positioning_domain: gains = .* must be one of 'box', 'eq11', 'fig6'"):
        common.positioning_domain(gains=gains)


# --- _zero_modulo_relations gives up beyond RELATIONS_MAX -----------------------------------------------------------


@pytest.mark.parametrize("n, bases", [(checkers.RELATIONS_MAX, 1), (checkers.RELATIONS_MAX + 1, 0)])
def test_more_relations_than_the_limit_compute_no_groebner_basis(monkeypatch, n, bases):
    # sin(x₁) + … + sin(xₙ): n atoms, n relations s² + c² = 1, and the numerator s₁ + … + sₙ is not 0 (False
    # either way); up to the limit one basis is computed, beyond it none (the documented give-up)
    calls = []
    real = sympy.groebner

    def spy(*args, **kw):
        calls.append(len(args[0]))
        return real(*args, **kw)

    monkeypatch.setattr(sympy, "groebner", spy)
    xs = sympy.symbols(f"x1:{n + 1}", real=True)
    assert checkers._zero_modulo_relations(sum(sympy.sin(x) for x in xs)) is False
    assert len(calls) == bases


# --- the interface of (30)'s abstract Functions -----------------------------------------------------------------


def test_the_eq30_abstract_functions_have_the_claim_functions_interface():
    lhs, rhs = avoidance._law_abstract_fns()
    names = ["Gx", "Gy", "H00", "H01", "H10", "H11", "psi", *avoidance._LAW_GAINS, "pi"]
    for f, label in ((lhs, "edot_law"), (rhs, "minus_Ks_tanh_e")):
        assert f.name() == f"f_{label}"
        assert f.name_in() == names and f.name_out() == ["out"]
        assert f.size_out(0) == (1, 1)


# --- eq16's / eq17's factor labels --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "piece, label, fname",
    [("middle", "e sin e", "factor_e_sin_e"), ("outer", "(pi - eta) sin eta", "factor_pi_eta_sin_eta")],
)
def test_the_e_sin_e_factor_is_labelled_as_the_sheet_prints_it(piece, label, fname):
    f = positioning._esin(piece)
    assert f.label == label and f.function.name() == fname and f.sign == 1


# --- the mutation page's line for this audit -----------------------------------------------------------------


@pytest.fixture(scope="module")
def small_score():
    return mutation.mutation_score([claims.by_id("eq10")], per_check=2)


def _this_audit(lines):
    k = lines.index("### This audit")
    return lines[k + 2]


def test_the_audit_line_names_the_mode(small_score):
    assert _this_audit(mutation.markdown(small_score)) == "Mutants: 2 per check."
    full = dict(small_score, mode="full")
    assert (
        _this_audit(mutation.markdown(full)) == "Mutants: every mutant of every check (`wheelbot-cas verify --deep`)."
    )


# --- the searches' ideal base scenarios ---------------------------------------------------------------------------


def test_the_ideal_base_scenarios_whole():
    # the per-run parameters override the gains, limits and geometry, but the base scenario is hashed into the chunk
    # store's key of verify --dask (ensemble_key hashes repr(scenario)): it is asserted whole
    far = search._FAR
    pos = search._ideal_base_scenario(search.THM1, 1)
    assert pos == Scenario(
        "search",
        "positioning",
        Robot(0.5, 10.0),
        (1.0, 0.0, 0.0),
        (0.0, 0.0),
        {"K1": 1.0, "Kp": 1.0, "Ki": 1e-4},
        Sim(10.0, search.THM1.dt, search.THM1.tol),
    )
    for n in (1, 2):
        avo = search._ideal_base_scenario(search.THM2, n)
        assert avo == Scenario(
            "search",
            "avoidance",
            Robot(0.5, 10.0),
            (1.0, 0.0, 0.0),
            (0.0, 0.0),
            {"K1": 0.1, "Ks": 1.0},
            Sim(10.0, search.THM2.dt, search.THM2.tol),
            field=Field(beta=1.0, delta=1.0, n=n, chi_a=2.0, chi_b=1.0),
            obstacles=tuple(Obstacle(far * (1 + j), far) for j in range(3)),
        )
