"""Eq. (30) in the variables ∇V, ∇²V: the law on its derivatives, the Hessian lemmas, the abstract identity."""

import casadi as ca
import pytest

from wheelbot_cas.graph import laws
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims import avoidance as A
from wheelbot_cas.verify.claims.common import TABLE1_N


def test_law_functions_unchanged_by_the_hessian_variant():
    plain = laws.avoidance(TABLE1_N, 1, pi_input=True)
    with_h = laws.avoidance_with_hessian(TABLE1_N, 1, pi_input=True)
    assert with_h.name_out()[:-1] == plain.name_out() and with_h.name_out()[-1] == "hess_V"
    args = with_h.sx_in()
    a = ca.Function("a", args, with_h.call(args)[: plain.n_out()], {"cse": True})
    b = ca.Function("b", args, plain.call(args), {"cse": True})
    assert A.decompose.same_tape(a, b)


def test_hessian_tape_lemmas_true_and_false():
    _, o = A._law_with_hessian()
    hess, jac = o[6], ca.jacobian(o[3], A.q_state()[:2])
    assert A._tape_equal_lemma("ok", "", hess[0, 0], jac[0, 0]).proved
    assert A._tape_equal_lemma("ok", "", hess[0, 1], jac[0, 1]).proved
    # a wrong Hessian entry is not the Jacobian's
    assert not A._tape_equal_lemma("wrong", "", hess[0, 1], jac[0, 0]).proved
    assert not A._tape_equal_lemma("wrong", "", hess[1, 1], jac[0, 0]).proved


def test_abstract_identity_30_proved():
    lhs, rhs = A._law_abstract_fns()
    assert checkers.check_identity(lhs, rhs, A._law_abstract_domain()).verdict == "proved"


@pytest.mark.parametrize(
    "entries", [("H00", "H01", "H00", "H11"), ("H00", "H10", "H10", "H11"), ("H11", "H01", "H10", "H00")]
)
def test_abstract_identity_with_a_wrong_hessian_entry_in_the_rate_refuted(entries):
    """The rate of ∇V read through other entries than the law's ω uses: (30) does not hold, never proved."""
    lhs, rhs = A._law_abstract_fns(rate_entries=entries)
    r = checkers.check_identity(lhs, rhs, A._law_abstract_domain())
    assert r.verdict == "refuted"


def test_abstract_domain_below_eps_refuted():
    """Below |∇V|² = EPS the law's max(·, EPS) is not x_s² + y_s²: (30) fails there, and the checker says so."""
    lhs, rhs = A._law_abstract_fns()
    d = A._law_abstract_domain()
    box = tuple(("r", 1e-8, 5e-7) if b[0] == "r" else b for b in d.box)
    r = checkers.check_identity(lhs, rhs, checkers.Domain("tiny-grad", box, d.inputs, "r below sqrt(EPS)"))
    assert r.verdict == "refuted"


def test_schwarz_lemma_false_variant_not_proved():
    """∂x_s/∂y ≡ ∂y_s/∂x is proved on the domain; ∂x_s/∂y against ∂x_s/∂x is not."""
    _, o = A._law_with_hessian()
    jac = ca.jacobian(o[3], A.q_state()[:2])
    r = A.ident2(jac[0, 1], jac[0, 0], A.obstacle_domain(), "schwarz_false")
    assert r.verdict == "refuted"


def test_eq30_chain_proved_with_its_assumption():
    r = A._eq30_chain(A.obstacle_domain(), None)
    assert r.verdict == "proved"
    assert f"|∇V| ≥ {A.LAW_GRAD_MIN:g}" in r.evidence["conclusion"]
    assert all(line.endswith("proved") or "proved (uses" in line for line in r.evidence["chain"])


@pytest.mark.parametrize("verdict", ["proved", "inconclusive", "holds-numerically"])
def test_lemma_by_reference_keeps_the_verdict(verdict):
    lem = A.decompose.Lemma("r", "a range", checkers.Result(verdict, {"proof": {"proved": verdict == "proved"}}))
    ref = A._same_as(lem, "first form")
    assert ref.result.verdict == verdict and ref.proved == (verdict == "proved")
    assert "proof" not in ref.result.evidence  # counted (and certified) once, in the first chain
