"""The classes of session 13's verify survivors (issue 17 item 5), each asserted whole.

Session 13's mutation sample (seed 6, ``tools/mutation-results/judgements-2026-12-24-s13.json``) left eight
non-equivalent mutants alive. Each test below is of the class a survivor named, not of the mutant's one line:

* ``_require_analytic`` on a box (the glue of ``check_smoothness``'s pieces) must show every operation inside
  its domain on the whole box, not at the breakpoint only: a pole inside the glue width left the claim
  *proved* (a false proof: ``f = [x > 0]·x² + 1/(x − c)`` is not C¹ on [−1, 1], it has a pole at c);
* ``_require_analytic`` on an |u| node of the variable: analytic where u ≠ 0 (the breakpoint's jump is then
  found), not a crash;
* ``_number_sign``'s reason per kind of number, ``sx_of``'s error naming the function, a tampered
  certificate's message naming the hash it carries, a stalled theorem-2 example's reason;
* ``check_bound_along`` reading its samples as doubles (None, ints beyond int64, int64 beyond 2⁵³);
* ``verify --threads N`` reaching every batch simulation of a search.
"""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.sim import batch
from wheelbot_cas.tape import intervals
from wheelbot_cas.verify import certificates, checkers, search

x = ca.SX.sym("x")
c = ca.SX.sym("c")


def _fn(expr, *, with_c=False):
    ins, names = ([x, c], ["x", "c"]) if with_c else ([x], ["x"])
    return ca.Function("f", ins, [expr], names, ["f"])


# --- _require_analytic on a box: an operation singular inside the glue width --------------------------------


@pytest.mark.parametrize("pole", [0.01, 0.03, 0.05, 0.0625, -0.01, -0.03])
def test_a_pole_beside_the_breakpoint_is_not_glued_over(pole):
    # f = [x > 0]·x² + 1/(x − pole): C¹ across 0 (x² has value and slope 0 there; 1/(x − pole) is analytic at
    # 0), but not even continuous on [−1, 1]: it has a pole at `pole`, inside the piece on its side of 0. The
    # claim "C¹ on [−1, 1]" is false; the checker may not prove it, and where it stops must contain the pole.
    f = _fn(ca.if_else(x > 0, x**2, 0) + 1 / (x - pole))
    r = checkers.check_smoothness(f, "x", [0.0], {}, 1, domain=(-1.0, 1.0))
    assert r.verdict == "inconclusive", r.evidence
    left, right = r.evidence["pieces"]
    bad, good = (right, left) if pole > 0 else (left, right)
    assert good["settled"] is True and bad["settled"] is False
    # the glue beside 0 stops short of the pole: the whole glued width is free of it
    (near,) = bad["near"]
    assert near["breakpoint"] == 0.0 and near["width"] < abs(pole)
    # and the undecided box is the pole's
    lo, hi = map(float, re.fullmatch(r"1 boxes: \[(\S+), (\S+)\]", bad["undecided"][0]["where"]).groups())
    assert lo <= pole <= hi and hi - lo < 1e-12
    assert r.evidence["not_proved"]["piece"] == bad["piece"]


def test_a_regular_box_is_still_glued_whole():
    # the same function with its pole outside [−1, 1]: every piece settled, and the claim proved (the glue is
    # not refused on a box where the division is regular)
    f = _fn(ca.if_else(x > 0, x**2, 0) + 1 / (x - 2.0))
    r = checkers.check_smoothness(f, "x", [0.0], {}, 1, domain=(-1.0, 1.0))
    assert r.verdict == "proved", r.evidence
    assert all(p["settled"] for p in r.evidence["pieces"])


# --- _require_analytic on |u| of the variable -------------------------------------------------------------


@pytest.mark.parametrize("domain", [None, (0.25, 1.0)])
def test_an_abs_of_the_variable_away_from_zero_is_analytic(domain):
    # √(c·x·x) with c = 4 is read by sympy (x real) as 2|x|: at the breakpoint 0.5, |x| is analytic (x ≠ 0)
    # f = [x > 0.5]·(x − 0.5) + 2|x|: f(0.5) = 1, f′ = 2 on the left, 2 + 1 = 3 on the right, f″ = 0
    f = _fn(ca.if_else(x > 0.5, x - 0.5, 0) + ca.sqrt(c * x * x), with_c=True)
    r = checkers.check_smoothness(f, "x", [0.5], {"c": 4.0}, 1, domain=domain)
    assert r.verdict == "refuted" and r.evidence["order_found"] == 0
    (bp,) = r.evidence["breakpoints"]
    assert bp["value"] == "1" and bp["left"] == ["1", "2", "0"] and bp["right"] == ["1", "3", "0"]
    assert bp["jump"]["derivative"] == 1 and (bp["jump"]["left"], bp["jump"]["right"]) == ("2", "3")


def test_an_abs_condition_is_decided_beside_its_breakpoint():
    # the branch condition √(4x²) > 1, i.e. 2|x| − 1 > 0, at 0.5: analytic there (x ≠ 0), increasing: the
    # branch x − 0.5 on the right, 0 on the left; f(0.5) = 0 and continuous, f′ jumps 0 → 1
    f = _fn(ca.if_else(ca.sqrt(c * x * x) > 1, x - 0.5, 0), with_c=True)
    r = checkers.check_smoothness(f, "x", [0.5], {"c": 4.0}, 0)
    assert r.verdict == "proved" and r.evidence["order_found"] == 0
    (bp,) = r.evidence["breakpoints"]
    assert (bp["left"], bp["right"]) == (["0", "0"], ["0", "1"])


# --- _number_sign's reasons, whole --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "number, text",
    [
        (sympy.nan, "nan"),
        (sympy.zoo, "zoo"),
        (sympy.oo, "oo"),
        (-sympy.oo, "-oo"),
        (sympy.I, "I"),
        (1 + sympy.I, "1 + I"),
        (sympy.Integer(2) + sympy.zoo, "zoo"),
    ],
)
def test_a_number_that_is_not_finite_and_real_says_so(number, text):
    assert checkers._number_sign(number) == (None, f"{text} is not a finite real number", None)


def test_a_number_with_symbols_names_them():
    y = sympy.Symbol("y", real=True)
    assert checkers._number_sign(y + 1) == (None, "y + 1 is not a number (free symbols ['y'])", None)


def test_a_number_without_an_enclosure_says_so():
    # log(0) unevaluated: no nan/zoo/oo/I atom, but arb has no enclosure of it
    e = sympy.log(0, evaluate=False)
    assert checkers._number_sign(e) == (
        None,
        "log(0) has no arb enclosure (not finite and real, or no arb rule)",
        None,
    )


# --- sx_of's error --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("fn", [sympy.gamma, sympy.zeta, sympy.erf])
def test_sx_of_names_the_function_it_cannot_translate(fn):
    s = sympy.Symbol("s", real=True)
    e = fn(s)
    if e.func in checkers._TO_CASADI:
        pytest.fail(f"{fn} has a CasADi translation now: pick another untranslatable function for this test")
    with pytest.raises(NotImplementedError) as err:
        checkers.sx_of(e, {s: ca.SX.sym("s")}, {})
    assert str(err.value) == str(e.func) and fn.__name__ in str(err.value)


# --- check_bound_along reads its samples as doubles ---------------------------------------------------------


def test_a_none_sample_is_a_clear_error():
    # None is no number: refused, naming the run (session 13 read it as NaN, inconclusive; review hunt10 made every
    # sample that is not exactly a double a ValueError)
    with pytest.raises(ValueError, match=r"run 'r': a sample = None is not a finite double"):
        checkers.check_bound_along({"r": [None, 0.5]}, {"r": 1.0})


def test_an_int_beyond_int64_is_a_double_over_the_bound():
    # 2⁷⁰ does not fit int64 (an object array if read as is); as a double it is 1.180591620717411e21
    r = checkers.check_bound_along({"r": [2**70, 1]}, {"r": 1.0})
    assert r.verdict == "refuted"
    assert r.evidence["counterexample"] == {"run": "r", "sample": 0, "value": checkers.num(2.0**70), "bound": 1.0}


@pytest.mark.parametrize("bound", [2**53, float(2**53)])
def test_int64_samples_are_compared_as_doubles(bound):
    # 2⁵³ + 1 is not a double: refused (review hunt10: read as one it was 2⁵³, the bound, and held); 2⁵³ and 2⁵³ + 2
    # are doubles and compared as such: 2⁵³ holds with margin 0, 2⁵³ + 2 is over the bound by 2
    with pytest.raises(ValueError, match=r"run 'r': a sample = np.int64\(9007199254740993\) is not a finite double"):
        checkers.check_bound_along({"r": np.array([2**53 + 1], np.int64)}, {"r": bound})
    r = checkers.check_bound_along({"r": np.array([2**53], np.int64)}, {"r": bound})
    assert r.verdict == "holds-numerically", r.evidence
    assert r.evidence["max_abs"] == checkers.num(2.0**53) and r.evidence["margin"] == 0.0
    r = checkers.check_bound_along({"r": np.array([1, 2**53 + 2], np.int64)}, {"r": bound})
    assert r.verdict == "refuted" and r.evidence["margin"] == -2.0 and r.evidence["worst_sample"] == 1


# --- a tampered certificate's message -----------------------------------------------------------------------


def test_a_tampered_tape_hash_is_named_in_the_refusal():
    # the prover's certificate of sin(3x)·y + 0.3xy − 1.2 ≤ 0 on [−2, 2] × [−1, 1] (as tests/test_certificates.py)
    y = ca.SX.sym("y")
    g = ca.Function("g", [x, y], [ca.sin(3 * x) * y + 0.3 * x * y - 1.2], ["x", "y"], ["g"])
    dom = checkers.Domain("toy", (("x", -2.0, 2.0), ("y", -1.0, 1.0)), lambda v: v, "toy box")
    with certificates.collect() as log:
        assert intervals.prove_inequality(g, dom)["proved"]
    (rec,) = log
    cert, G = certificates.certificate("toy", 0, rec), rec["function"]
    assert certificates.replay_certificate(cert, G, dom)["boxes"] == len(cert["boxes"])
    bad = dict(cert, tape_sha256="0" * 64)
    with pytest.raises(certificates.ReplayError) as err:
        certificates.replay_certificate(bad, G, dom)
    assert str(err.value) == f"certificate toy-0: tape hash {'0' * 64} is not that of {G.name()} rebuilt from the graph"


# --- the reason of a stalled theorem-2 example ---------------------------------------------------------------


@pytest.mark.parametrize("kind", ["stalled", "non-finite state", "ran all steps"])
def test_a_non_collision_theorem2_example_gives_the_saddle_reason(kind):
    # not a collision: the analytic reason is the field's equilibrium (the text printed in symbolic/README.md's
    # thm2-stalled and claims.json), whatever the run's parameters
    run = search.theorem2_runs(np.full((1, search.THM2.dim), 0.5))
    assert search._why_theorem2(run, 0, kind) == (
        "the field (20) has an equilibrium of (x_s, y_s) = 0 away from the target (a saddle of V)"
    )


# --- threads reach every batch simulation of a search -------------------------------------------------------


@pytest.mark.parametrize("theorem", ["search_theorem1", "search_theorem2"])
def test_the_threads_option_reaches_every_batch_simulation(monkeypatch, theorem):
    seen = []
    real = batch.simulate_batch

    def recording(*args, **kw):
        seen.append(kw.get("threads", "missing"))
        return real(*args, **kw)

    monkeypatch.setattr(batch, "simulate_batch", recording)
    getattr(search, theorem)(search.MIN_BUDGET, 1, threads=1)
    # the sampling stage, the local search, the dt check and the local search's best: at least four calls
    assert len(seen) >= 4 and set(seen) == {1}, seen
