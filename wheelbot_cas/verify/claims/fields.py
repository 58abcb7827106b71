"""The potential fields: the APF (6), (7), the switch h (19) and its printed derivatives (below (20)),
Fig. 5, and the BLF (21) (Remark 3)."""

from __future__ import annotations

import math
from functools import cache

import casadi as ca

from wheelbot_cas.graph import fields as graph_fields
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims.common import (
    ANY_ANGLE,
    BAND,
    PI,
    PI_EXACT,
    TABLE1,
    TABLE1_N,
    F,
    S,
    blf_V,
    chi_expr,
    d2h_sym,
    dh_sym,
    fn,
    ident,
    ident2,
    in_band,
    ineq,
    obstacle_domain,
    obstacle_pos,
    q_state,
    switch_domain,
    varpi_sigma,
    with_exact_pi,
)
from wheelbot_cas.verify.claims.record import Formula, claim


def lambda_printed(n, chi=None):
    """Printed dh/dχ = λ (below (20))."""
    chi = S["chi"] if chi is None else chi
    w, s = varpi_sigma(chi, n)
    lam = (
        -(PI**2 / 2)
        * n**2
        * ca.cos(s) ** (n - 1)
        * ca.sin(s)
        * ca.sin(w) ** (n - 1)
        * ca.cos(w)
        * chi
        / (S["chi_a"] ** 2 - S["chi_b"] ** 2)
    )
    return in_band(chi, lam)


def d2h_printed(n, chi=None):
    """Printed d²h/dχ² = −(Θ₁ + Θ₂ + Θ₃) (reading: no overall factor)."""
    chi = S["chi"] if chi is None else chi
    w, s = varpi_sigma(chi, n)
    rho = PI * chi**2 / (S["chi_b"] ** 2 - S["chi_a"] ** 2)
    t1 = (n - 1) * rho * ca.cos(w) ** 2 * (ca.cos(s) * ca.sin(s) - ca.sin(s) ** 2 * ca.sin(w) ** n)
    t2 = ca.sin(w) * ca.cos(s) * ca.sin(s) * (ca.cos(w) - (n - 1) * ca.sin(w) * rho)
    t3 = n * PI / 2 * ca.cos(s) ** 2 * ca.sin(w) ** n * ca.cos(w) ** 2 * rho
    return in_band(chi, -(t1 + t2 + t3))


def d2h_corrected(n, chi=None):
    """Corrected d²h/dχ² in the band (chain rule, written out; checked against AD).

    h = cosⁿς, ς = (π/2) sinⁿϖ, ϖ' = πγχ, γ = 1/(χ_a² − χ_b²):
    ς' = (π/2) n sinⁿ⁻¹ϖ cos ϖ ϖ',  ς'' = (π/2) n [((n−1) sinⁿ⁻²ϖ cos²ϖ − sinⁿϖ) ϖ'² + sinⁿ⁻¹ϖ cos ϖ πγ],
    h'' = n [(n−1) cosⁿ⁻²ς sin²ς − cosⁿς] ς'² − n cosⁿ⁻¹ς sin ς ς''.
    """
    chi = S["chi"] if chi is None else chi
    w, s = varpi_sigma(chi, n)
    gamma = 1 / (S["chi_a"] ** 2 - S["chi_b"] ** 2)
    w1 = PI * gamma * chi
    s1 = PI / 2 * n * ca.sin(w) ** (n - 1) * ca.cos(w) * w1
    s2 = (
        PI
        / 2
        * n
        * (
            ((n - 1) * ca.sin(w) ** (n - 2) * ca.cos(w) ** 2 - ca.sin(w) ** n) * w1**2
            + ca.sin(w) ** (n - 1) * ca.cos(w) * PI * gamma
        )
    )
    cn2 = ca.cos(s) ** (n - 2) * ca.sin(s) ** 2 if n >= 2 else 0
    h2 = n * ((n - 1) * cn2 - ca.cos(s) ** n) * s1**2 - n * ca.cos(s) ** (n - 1) * ca.sin(s) * s2
    return in_band(chi, h2)


BAND_INTERIOR = (1e-6, 1 - 1e-6)


def _d2h_correct(ctx):
    return checkers.combine(
        {
            f"n={n}": ident(d2h_corrected(n), d2h_sym(n), switch_domain(BAND_INTERIOR, "band"), f"d2hc_n{n}")
            for n in (1, 2, 3)
        }
    )


#: (19) with Table 1's χ_a, χ_b and π exact: the graph's switch with π as an input fixed to π (the paper's h is
#: about π; the graph that runs bakes in the double ``ca.pi``, whose branches meet only up to its rounding)
H_PARAMS = {"chi_a": TABLE1["chi_a"], "chi_b": TABLE1["chi_b"], "pi": PI_EXACT}
#: where (19) is claimed C²: χ ≥ 0 (a distance) up to 2χ_a, so the pieces below χ_b, the band and beyond χ_a are
#: each checked to be one analytic branch of the tape (check_smoothness's ``domain``), not only the breakpoints
H_DOMAIN = (0.0, 2 * TABLE1["chi_a"])


@cache  # the claim and its correction ask for n = 2, 3 alike
def _h_smoothness(n: int) -> checkers.Result:
    """check_smoothness of (19) for order n on 0 ≤ χ ≤ 2χ_a, breakpoints χ_b = 1 and χ_a = 2, C² claimed, π exact."""
    f = graph_fields.switch_h(n, pi_input=True)
    return checkers.check_smoothness(f, "chi", [1.0, 2.0], H_PARAMS, 2, domain=H_DOMAIN)


def _h_smooth_correct(ctx):
    return checkers.combine({f"n={n}": _h_smoothness(n) for n in (2, 3)})


def _tape_with_double_pi(n: int) -> dict:
    """What the graph's own switch (π the double ``ca.pi``) is, read exactly: the evidence that (19)'s verdict is
    for π exact, and that the tape's branches meet only up to the rounding of π."""
    params = {"chi_a": TABLE1["chi_a"], "chi_b": TABLE1["chi_b"]}
    r = checkers.check_smoothness(graph_fields.switch_h(n), "chi", [1.0, 2.0], params, 2)
    out = {"verdict": r.verdict, "order_found": r.evidence["order_found"]}
    if "counterexample" in r.evidence:
        cex = r.evidence["counterexample"]
        out["first_jump"] = {k: v for k, v in cex.items() if k in ("breakpoint", "at", "derivative") or "value" in k}
    return out


def _khatib_domain():
    def inputs(v):
        out = dict(v)
        out["chi"] = v["s"] * v["delta0"]
        out["x"] = v["x_i"] + out["chi"] * ca.cos(v["theta"])
        out["y"] = v["y_i"] + out["chi"] * ca.sin(v["theta"])
        out["mu"] = 0.0
        out["x_p"], out["y_p"] = 0.0, 0.0
        return out

    box = (
        ("s", 0.05, 0.95),
        ("theta", *ANY_ANGLE),
        ("delta0", 1.0, 5.0),
        ("beta", 1.0, 100.0),
        ("x_i", -2.0, 2.0),
        ("y_i", -2.0, 2.0),
    )
    return checkers.Domain(
        "khatib",
        with_exact_pi(box),
        inputs,
        "robot at χ = s δ₀, s ∈ [0.05, 0.95] (inside the influence distance, where the force is nonzero), any "
        "angle; δ₀ ∈ [1, 5], β ∈ [1, 100], obstacle in [−2, 2]². Excluded: χ = 0 (singular).",
    )


def _khatib_force():
    U = graph_fields.apf_potential(1)(
        q_state()[:2], ca.vertcat(S["x_p"], S["y_p"]), S["mu"], obstacle_pos(), S["beta"], S["delta0"]
    )
    return -ca.gradient(U, q_state()[:2])


def _eq7_printed(sign=None):
    chi = chi_expr()
    dchi = ca.vertcat((S["x"] - S["x_i"]) / chi, (S["y"] - S["y_i"]) / chi)
    b, d0 = S["beta"], S["delta0"]
    if sign is None:
        coef = b * 1 / (2 * (chi - d0) * chi**2)
    else:
        coef = b * (1 / chi - 1 / d0) / chi**2
    return [coef * dchi[0], coef * dchi[1]]


def _eq7_correct(ctx):
    return ident2(_eq7_printed(True), [_khatib_force()[0], _khatib_force()[1]], _khatib_domain(), "eq7c")


@claim(
    id="eq6_force",
    equation="(6)",
    kind="identity",
    statement="φ_f = ½ µ ‖q − q_g‖², F_f = −φ̇_f = −µ ‖q − q_g‖ (read as the signed length of −∇φ_f)",
    required=False,
    erratum="(6): |F_f| is not µ‖q − q_g‖.",
)
def _eq6(ctx):
    q2, qg = q_state()[:2], ca.vertcat(S["x_p"], S["y_p"])
    phi = graph_fields.attractive()(q2, qg, S["mu"])
    force = -ca.gradient(phi, q2)
    printed = -S["mu"] * ca.norm_2(q2 - qg)
    dom = checkers.Domain(
        "attractive",
        with_exact_pi((("x", -3.0, 3.0), ("y", -3.0, 3.0), ("x_p", -1.0, 1.0), ("y_p", -1.0, 1.0), ("mu", 0.1, 10.0))),
        lambda v: v,
        "robot in [−3, 3]², goal in [−1, 1]², µ ∈ [0.1, 10]",
    )
    # the print gives a signed magnitude; compare it with minus the length of the derived force vector
    return ident2(printed, -ca.norm_2(force), dom, "eq6")


@claim(
    id="eq7_force",
    equation="(7)",
    kind="identity",
    statement="F_r = −φ̇_r = β · 1/(2(χ − δ₀)χ²) · ∂χ/∂q for χ ≤ δ₀",
    printed=lambda: (F("printed F_r (x)", _eq7_printed()[0]),),
    derived=lambda: (F("derived -dU/dx", _khatib_force()[0], {"s": 0.5}),),
    correction=r"F_r = \beta\left(\frac{1}{\chi} - \frac{1}{\delta_0}\right)\frac{1}{\chi^2}\frac{\partial"
    r" \chi}{\partial q}",
    correct=_eq7_correct,
    corrected=lambda: (F("corrected F_r (x)", _eq7_printed(True)[0]),),
    erratum="(7): F_r = β/(2(χ − δ₀)χ²)·∂χ/∂q is not −∂φ_r/∂q; correct: F_r = β(1/χ − 1/δ₀)(1/χ²)·∂χ/∂q.",
)
def _eq7(ctx):
    return ident2(_eq7_printed(), [_khatib_force()[0], _khatib_force()[1]], _khatib_domain(), "eq7")


@claim(
    id="dh_lambda",
    equation="below (20)",
    kind="identity",
    statement="dh/dχ = λ = −(π²/2) n² cosⁿ⁻¹(ς) sin(ς) sinⁿ⁻¹(ϖ) cos(ϖ) χ/(χ_a² − χ_b²) in the band, 0 otherwise",
    printed=lambda: tuple(F(f"printed lambda n={n}", lambda_printed(n), BAND) for n in (1, 2)),
    derived=lambda: tuple(F(f"derived dh/dchi n={n}", dh_sym(n), BAND) for n in (1, 2)),
)
def _dh_lambda(ctx):
    res = {}
    for n in (1, 2, 3):
        res[f"n={n}"] = ident(lambda_printed(n), dh_sym(n), switch_domain(), f"dh_lambda_n{n}")
    return checkers.combine(res)


@claim(
    id="d2h_theta",
    equation="below (20)",
    kind="identity",
    statement="d²h/dχ² = −(Θ₁ + Θ₂ + Θ₃) in the band (reading: no overall factor)",
    printed=lambda: (F("printed d2h n=1", d2h_printed(1), BAND),),
    derived=lambda: (F("derived d2h/dchi2 n=1", d2h_sym(1), BAND),),
    correction=r"h'' = n\left[(n-1)\cos^{n-2}\varsigma\,\sin^2\varsigma - \cos^n\varsigma\right]\varsigma'^2"
    r" - n\cos^{n-1}\varsigma\,\sin\varsigma\,\varsigma'',\quad \varsigma' = \tfrac{\pi}{2} n"
    r" \sin^{n-1}\varpi"
    r"\cos\varpi\,\varpi',\ \varsigma'' = \tfrac{\pi}{2} n\left[\left((n-1)\sin^{n-2}\varpi\cos^2\varpi - "
    r"\sin^n\varpi\right)\varpi'^2 + \sin^{n-1}\varpi\cos\varpi\,\pi\gamma\right],\ \varpi' ="
    r" \pi\gamma\chi,"
    r"\ \gamma = \frac{1}{\chi_a^2-\chi_b^2}",
    correct=_d2h_correct,
    corrected=lambda: (F("corrected d2h n=1", d2h_corrected(1), BAND),),
    erratum="below (20): d²h/dχ² = −(Θ₁ + Θ₂ + Θ₃) is not the second derivative of (19); corrected form in the sheet.",
)
def _d2h_claim(ctx):
    return checkers.combine(
        {
            f"n={n}": ident(d2h_printed(n), d2h_sym(n), switch_domain(BAND_INTERIOR, "band"), f"d2h_n{n}")
            for n in (1, 2, 3)
        }
    )


@claim(
    id="h_smooth_c2",
    equation="(19)",
    kind="smoothness",
    statement="h is second-order continuously differentiable (C²)",
    printed=lambda: (Formula("h n=1 (band)", graph_fields.switch_h(1), BAND),),
    assumptions="χ_a = 2, χ_b = 1 (Table 1), π exact, on 0 ≤ χ ≤ 2χ_a = 4 (across χ_b and χ_a, and one analytic "
    "branch of the tape on each piece between and beside them); verdict for n = 1, evidence for n = 1, 2, 3",
    correct=_h_smooth_correct,
    correction=r"h \in C^1 \text{ for } n = 1 \text{ (} h'' \text{ jumps at } \chi_b \text{ and } \chi_a\text{)}; h"
    r" \in C^2 \text{ on } 0 \le \chi \le 2\chi_a \text{ for } n \ge 2 \text{ (checked across } \chi_b \text{ and }"
    r" \chi_a \text{, and on each piece (below } \chi_b \text{, the band, above } \chi_a \text{) one analytic branch of"
    r" the tape)}",
    erratum="(19): with n = 1 (Table 1) h is only C¹ — d²h/dχ² jumps at χ_b and at χ_a; n ≥ 2 is needed for C².",
)
def _h_smooth(ctx):
    per_n = {n: _h_smoothness(n) for n in (1, 2, 3)}
    r = per_n[TABLE1_N]
    ev = {"verdict_for": f"n = {TABLE1_N} (Table 1), π exact (the graph's switch with π as an input fixed to π)"}
    for n, x in per_n.items():
        ev[f"n={n}"] = {
            "verdict": x.verdict,
            "order_found": x.evidence["order_found"],
            "breakpoints": [
                {"chi": b["breakpoint"], "continuous_derivatives": b["continuous_derivatives"]}
                for b in x.evidence["breakpoints"]
            ],
            "pieces": [
                {"chi": p["piece"], "one_analytic_branch": p["settled"], **({} if p["settled"] else p["undecided"][0])}
                for p in x.evidence["pieces"]
            ],
            "scope": x.evidence["scope"],
        }
        if "counterexample" in x.evidence:
            ev[f"n={n}"]["first_jump"] = x.evidence["counterexample"]
    ev["graph tape with the double ca.pi"] = {
        "note": "the graph that runs uses the double ca.pi: read exactly, its band branch does not reach 0 at χ_a "
        "(cosⁿ((fl(π)/2)·sinⁿ(fl(π)/2)) ≠ 0), so the tape is continuous only up to the rounding of π; the verdict "
        "above is about (19), with π exact",
        **{f"n={n}": _tape_with_double_pi(n) for n in (1, 2, 3)},
    }
    return checkers.Result(r.verdict, ev)


@claim(
    id="fig5_order",
    equation="Fig. 5",
    kind="figure",
    statement="a larger n gives a smaller rate of change of dh/dχ at the switching node",
    erratum=(
        "Fig. 5: the rate of change of dh/dχ at the nodes does not decrease with n as claimed (values in the sheet)."
    ),
)
def _fig5_order(ctx):
    vals = {}
    d2 = {n: fn(f"d2h{n}", d2h_sym(n)) for n in (1, 2, 3)}
    for n in (1, 2, 3):
        f = graph_fields.switch_h(n, pi_input=True)  # (19) with π exact (H_PARAMS)
        at_b = checkers.one_sided_derivatives(f, "chi", 1.0, H_PARAMS, 2, +1)[2]
        at_a = checkers.one_sided_derivatives(f, "chi", 2.0, H_PARAMS, 2, -1)[2]
        vals[f"|h''(chi_b+)| n={n}"] = abs(float(at_b))
        vals[f"|h''(chi_a-)| n={n}"] = abs(float(at_a))
        vals[f"|h''(chi_b+0.05)| n={n}"] = abs(float(d2[n](1.05, 2.0, 1.0, math.pi)))
        vals[f"|h''(chi_a-0.05)| n={n}"] = abs(float(d2[n](1.95, 2.0, 1.0, math.pi)))
    rel = []
    for where in ("chi_b+", "chi_a-"):
        rel.append(
            (
                f"|h''({where})| non-increasing in n (at the node)",
                lambda v, w=where: v[f"|h''({w})| n=1"] >= v[f"|h''({w})| n=2"] >= v[f"|h''({w})| n=3"],
            )
        )
    for where in ("chi_b+0.05", "chi_a-0.05"):
        rel.append(
            (
                f"|h''({where})| strictly decreasing in n (next to the node)",
                lambda v, w=where: v[f"|h''({w})| n=1"] > v[f"|h''({w})| n=2"] > v[f"|h''({w})| n=3"],
            )
        )
    return checkers.check_relations(vals, rel)


@claim(
    id="remark3_bounded",
    equation="Remark 3",
    kind="inequality",
    statement="V does not grow to infinity near the obstacle: V ≤ (x² + y²)/2 + β",
    required=False,
    erratum="Remark 3: V exceeds (x² + y²)/2 + β near the obstacle.",
)
def _remark3(ctx):
    dom = obstacle_domain(region="all")
    V = blf_V(TABLE1_N)
    return ineq(V - (S["x"] ** 2 + S["y"] ** 2) / 2 - S["beta"], dom, "remark3")
