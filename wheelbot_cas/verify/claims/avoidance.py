"""Sec. 3.2, the avoidance law (22)-(24) on the BLF (21), n = 1 (Table 1): (23), (26)-(30), (25), Theorem 2."""

from __future__ import annotations

import math
import re

import casadi as ca
import sympy

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.graph import laws
from wheelbot_cas.graph.model import EPS
from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers, decompose, search
from wheelbot_cas.verify.claims.common import (
    ANY_ANGLE,
    BAND_REF,
    OBSTACLE,
    OMEGA_MAX,
    PI,
    PI_EXACT,
    TABLE1,
    TABLE1_N,
    F,
    S,
    avoidance_outputs,
    blf_V,
    chi_expr,
    ddt,
    dh_sym,
    fn,
    g_fn,
    h_sym,
    ident2,
    in_band,
    ineq,
    obstacle_domain,
    obstacle_inputs,
    obstacle_pos,
    p_printed,
    q_state,
    run_outcome,
    varpi_sigma,
    with_exact_pi,
    with_start,
)
from wheelbot_cas.verify.claims.fields import d2h_corrected, lambda_printed
from wheelbot_cas.verify.claims.record import claim


def sigma_expr():
    """σᵢ = ‖q − qᵢ‖²/δᵢ of (21)."""
    return ((S["x"] - S["x_i"]) ** 2 + (S["y"] - S["y_i"]) ** 2) / S["delta"]


def varrho_expr():
    """ϱ = (x − xᵢ) cos ψ + (y − yᵢ) sin ψ of (29)."""
    return (S["x"] - S["x_i"]) * ca.cos(S["psi"]) + (S["y"] - S["y_i"]) * ca.sin(S["psi"])


def delta_s_printed(n):
    """Δ_s = (dh/dχᵢ)(1/χᵢ), with the printed λ."""
    chi = chi_expr()
    return lambda_printed(n, chi) / chi


def xs_ys_printed(n, sign=-1):
    """(23) x_s = x + Σ β e^{−σ}(−2h/δ − Δ_s)(x − xᵢ) (``sign=+1``: the corrected +Δ_s)."""
    k = S["beta"] * ca.exp(-sigma_expr()) * (-2 * h_sym(n, chi_expr()) / S["delta"] + sign * delta_s_printed(n))
    return [S["x"] + k * (S["x"] - S["x_i"]), S["y"] + k * (S["y"] - S["y_i"])]


def hdot_printed(n, sign=-1):
    """(26) ḣ = −Δ_s [(x − xᵢ) u cos ψ + (y − yᵢ) u sin ψ] (``sign=+1``: corrected)."""
    c, s = ca.cos(S["psi"]), ca.sin(S["psi"])
    return sign * delta_s_printed(n) * ((S["x"] - S["x_i"]) * S["u"] * c + (S["y"] - S["y_i"]) * S["u"] * s)


def vdot_printed(n, hdot):
    """(26), first line, with a given ḣ."""
    c, s = ca.cos(S["psi"]), ca.sin(S["psi"])
    u = S["u"]
    inner = (
        -(2 * h_sym(n, chi_expr()) / S["delta"]) * ((S["x"] - S["x_i"]) * u * c + (S["y"] - S["y_i"]) * u * s) + hdot
    )
    return S["x"] * u * c + S["y"] * u * s + S["beta"] * ca.exp(-sigma_expr()) * inner


def delta_s_dot_printed(n, hdot=None):
    """Printed Δṡ of (29) (A, B, C, D, γ as printed; ḣ the print's (26) unless given)."""
    chi = chi_expr()
    w, s = varpi_sigma(chi, n)
    gamma = 1 / (S["chi_a"] ** 2 - S["chi_b"] ** 2)
    chidot = S["u"] * varrho_expr() / chi
    A = ca.sin(s) * ca.sin(w) ** (n - 1) * ca.cos(w) * gamma
    B = ca.cos(s) ** (n - 1) * ca.sin(w) ** (n - 1) * ca.cos(w) * gamma
    Cc = ca.cos(s) ** (n - 1) * ca.sin(s) * ca.cos(w) * gamma
    D = ca.cos(s) ** (n - 1) * ca.sin(s) * ca.sin(w) ** (n - 1) * gamma
    cos_nm2 = ca.cos(s) ** (n - 2) if n >= 2 else 0
    sin_nm2 = ca.sin(w) ** (n - 2) if n >= 2 else 0
    bracket = (
        A * (PI**2 / 2) * n * (n - 1) * cos_nm2 * ca.sin(w) ** (n - 1) * gamma
        + B * (PI**2 / 2) * n * ca.cos(s) * ca.sin(w) ** (n - 1) * gamma
        + Cc * PI * (n - 1) * sin_nm2 * gamma
        - D * PI * ca.sin(w) * gamma
    )
    hd = hdot_printed(n) if hdot is None else hdot
    return in_band(chi, -(PI**2 / 2) * n**2 * bracket * chidot) - hd / chi**2


def delta_s_dot_corrected(n):
    """Corrected Δṡ = (d²h/dχ² − Δ_s) χ̇/χ, χ̇ = uϱ/χ, with the corrected d²h/dχ²."""
    chi = chi_expr()
    chidot = S["u"] * varrho_expr() / chi
    return (d2h_corrected(n, chi) - delta_s_printed(n)) * chidot / chi


def xs1_ys1_printed(n, sign=-1, dsdot=None):
    """(29) x_s1, y_s1 as printed (reading: 4ϱ/δᵢ); ``sign=+1`` flips Δ_s and Δṡ (the correction)."""
    h = h_sym(n, chi_expr())
    ds = delta_s_printed(n)
    dsd = delta_s_dot_printed(n) if dsdot is None else dsdot
    rho = varrho_expr()
    d = S["delta"]
    k = S["beta"] * ca.exp(-sigma_expr())
    lead = (4 * rho / d) * (h / d - sign * ds) + sign * dsd / S["u"]
    tail = 2 * h / d - sign * ds
    c, s = ca.cos(S["psi"]), ca.sin(S["psi"])
    return [c + k * (lead * (S["x"] - S["x_i"]) - tail * c), s + k * (lead * (S["y"] - S["y_i"]) - tail * s)]


def thm2_scenarios():
    """Systematic starts for Theorem 2 (Table 1, obstacle at (4, 4), and Fig. 12's two obstacles)."""
    base = load_scenario("fig10-avoidance")
    out = [base]
    ox, oy = OBSTACLE
    for k in range(8):  # a ring of radius 10 about the target, off the obstacle's diagonal
        a = 2 * math.pi * k / 8 + math.pi / 8
        x0, y0 = 10 * math.cos(a), 10 * math.sin(a)
        out.append(with_start(base, f"thm2-ring{k}", (x0, y0, math.atan2(y0, x0)), t_final=300.0, dt=0.02))
    # symmetric: start, obstacle and target on one line, heading along it
    out.append(with_start(base, "thm2-symmetric", (10.0, 10.0, math.pi / 4), t_final=300.0, dt=0.02))
    out.append(with_start(base, "thm2-symmetric-far", (7.0, 7.0, math.pi / 4), t_final=300.0, dt=0.02))
    # starts inside the band, moving towards the obstacle (u <= 0: the robot drives backwards)
    for k in range(6):
        a = 2 * math.pi * k / 6
        x0, y0 = ox + 1.2 * math.cos(a), oy + 1.2 * math.sin(a)
        out.append(with_start(base, f"thm2-band{k}", (x0, y0, a), t_final=300.0, dt=0.02))
    two = load_scenario("fig12-two-obstacles")
    out.append(two)
    for k, st in enumerate([(11.0, 11.0, 5 * math.pi / 4), (5.5, 5.5, math.pi / 4), (9.0, 4.0, 0.0)]):
        out.append(with_start(two, f"thm2-two{k}", st, t_final=300.0, dt=0.02))
    return out


def _thm2_runs(ctx):
    return [ctx.sim(s) for s in thm2_scenarios()]


def _grad(n=TABLE1_N):
    g = avoidance_outputs(n)[3]
    return [g[0], g[1]]


def _eq23_correct(ctx):
    return ident2(xs_ys_printed(TABLE1_N, +1), _grad(), obstacle_domain(), "eq23c")


def _true_hdot(n=TABLE1_N):
    return ddt(h_sym(n, chi_expr()))


def _eq26_hdot_correct(ctx):
    return ident2(hdot_printed(TABLE1_N, +1), _true_hdot(), obstacle_domain(), "eq26_hdot_c")


def _vdot(n=TABLE1_N, u=None, omega=None):
    return ddt(blf_V(n), u, omega)


def _hence(xs, ys):
    return S["u"] * xs * ca.cos(S["psi"]) + S["u"] * ys * ca.sin(S["psi"])


def _eq26_hence_correct(ctx):
    xs, ys = xs_ys_printed(TABLE1_N, +1)
    return ident2(_hence(xs, ys), _vdot(), obstacle_domain(), "eq26_hence_c")


def _xs1_derived():
    xs, ys = _grad()
    return [ddt(xs) / S["u"], ddt(ys) / S["u"]]


def _xs1_with_printed_hdot(n=TABLE1_N):
    """d/dt of the print's (23) / u, by AD, where h and Δ_s change at the print's rates ḣ (26) and Δṡ (29).

    The chain rule on the graph: (23) is written with h and Δ_s as independent symbols, differentiated
    along the unicycle, and their rates are the printed ones; then h, Δ_s are put back.
    """
    H, DS = ca.SX.sym("H"), ca.SX.sym("DS")
    k = S["beta"] * ca.exp(-sigma_expr()) * (-2 * H / S["delta"] - DS)
    xs = ca.vertcat(S["x"] + k * (S["x"] - S["x_i"]), S["y"] + k * (S["y"] - S["y_i"]))
    rate = ddt(xs) + ca.jacobian(xs, H) * hdot_printed(n) + ca.jacobian(xs, DS) * delta_s_dot_printed(n)
    rate = ca.substitute(rate, ca.vertcat(H, DS), ca.vertcat(h_sym(n, chi_expr()), delta_s_printed(n)))
    return [rate[0] / S["u"], rate[1] / S["u"]]


def _xs1_ys1_correct(ctx):
    c = xs1_ys1_printed(TABLE1_N, +1, dsdot=delta_s_dot_corrected(TABLE1_N))
    return ident2(c, _xs1_derived(), obstacle_domain(), "xs1c")


def _delta_s_derived(n):
    chi = chi_expr()
    return ddt(dh_sym(n, chi) / chi)


def _dsdot_correct(ctx):
    dom = obstacle_domain("band")
    return checkers.combine(
        {f"n={n}": ident2(delta_s_dot_corrected(n), _delta_s_derived(n), dom, f"dsdotc_n{n}") for n in (1, 2, 3)}
    )


def _law_uw():
    out = avoidance_outputs(TABLE1_N)
    return out[0], out[1]


def vdot_law(n: int = TABLE1_N):
    """V̇ along the closed loop of the law (22) (switch order ``n``, default 1; Table 1)."""
    out = avoidance_outputs(n)
    return _vdot(n, out[0], out[1])


def _vdot_final_printed():
    out = avoidance_outputs(TABLE1_N)
    g, e = out[3], out[5]
    ds = ca.sqrt(g[0] ** 2 + g[1] ** 2)
    return -ca.tanh(S["K1"] * ds * p_printed(e)) * ds * S["u_max"] * ca.cos(e)


def _eq_vdot_final_correct(ctx):
    dom = obstacle_domain(e=(-math.pi / 2, math.pi / 2))
    return ineq(vdot_law(), dom, "vdot_final_half")


@claim(
    id="eq23",
    equation="(23)",
    kind="identity",
    statement="x_s = x + Σ βᵢ e^{−σᵢ}(−2h/δᵢ − Δ_s)(x − xᵢ), y_s likewise, is ∇V of (21)",
    printed=lambda: (F("printed x_s", xs_ys_printed(TABLE1_N)[0], BAND_REF),),
    derived=lambda: (F("derived dV/dx", _grad()[0], BAND_REF),),
    correction=r"x_s = x + \sum_i \beta_i e^{-\sigma_i}\left(-\frac{2h}{\delta_i} + \Delta_s\right)(x - x_i),\ y_s"
    r" \text{ likewise}",
    correct=_eq23_correct,
    corrected=lambda: (F("corrected x_s", xs_ys_printed(TABLE1_N, +1)[0], BAND_REF),),
    erratum="(23): wrong sign of Δ_s: ∇V of (21) is x_s = x + Σ βᵢe^{−σᵢ}(−2h/δᵢ + Δ_s)(x − xᵢ), y_s likewise.",
)
def _eq23(ctx):
    return ident2(xs_ys_printed(TABLE1_N), _grad(), obstacle_domain(), "eq23")


@claim(
    id="eq26_hdot",
    equation="(26)",
    kind="identity",
    statement="ḣ = (dh/dχᵢ) χ̇ᵢ = −Δ_s [(x − xᵢ) u cos ψ + (y − yᵢ) u sin ψ]",
    printed=lambda: (F("printed hdot", hdot_printed(TABLE1_N), BAND_REF),),
    derived=lambda: (F("derived hdot", _true_hdot(), BAND_REF),),
    correction=r"\dot h = +\Delta_s\left[(x - x_i) u\cos\psi + (y - y_i) u \sin\psi\right]",
    correct=_eq26_hdot_correct,
    erratum="(26): ḣ = +Δ_s[(x − xᵢ)u cos ψ + (y − yᵢ)u sin ψ]; the print has −Δ_s.",
)
def _eq26_hdot(ctx):
    return ident2(hdot_printed(TABLE1_N), _true_hdot(), obstacle_domain(), "eq26_hdot")


@claim(
    id="eq26",
    equation="(26)",
    kind="identity",
    statement="V̇ = x u cos ψ + y u sin ψ + Σ βᵢ e^{−σᵢ}{−(2h/δᵢ)[(x − xᵢ)u cos ψ + (y − yᵢ)u sin ψ] + ḣ} (ḣ the"
    " true derivative)",
    erratum="(26): the first line of V̇ does not match the derivative of (21).",
)
def _eq26(ctx):
    return ident2(vdot_printed(TABLE1_N, _true_hdot()), _vdot(), obstacle_domain(), "eq26")


@claim(
    id="eq26_hence",
    equation="(26)",
    kind="identity",
    statement="hence V̇ = u x_s cos ψ + u y_s sin ψ, with x_s, y_s of (23) as printed",
    correction=r"\dot V = u x_s\cos\psi + u y_s\sin\psi \text{ with } x_s, y_s = \nabla V"
    r" \text{ (corrected (23))}",
    correct=_eq26_hence_correct,
    required=False,
    erratum="(26), 'hence': V̇ = u x_s cos ψ + u y_s sin ψ holds for x_s, y_s = ∇V (corrected (23)), not for the printed"
    " (23).",
)
def _eq26_hence(ctx):
    xs, ys = xs_ys_printed(TABLE1_N)
    return ident2(_hence(xs, ys), _vdot(), obstacle_domain(), "eq26_hence")


@claim(
    id="eq27",
    equation="(27)",
    kind="identity",
    statement="V̇ = u √(x_s² + y_s²) cos(e_ψs), e_ψs = ψ_s − ψ (28)",
    erratum="(27): V̇ = u d_s cos e_ψs does not hold.",
)
def _eq27(ctx):
    out = avoidance_outputs(TABLE1_N)
    g, e = out[3], out[5]
    ds = ca.sqrt(g[0] ** 2 + g[1] ** 2)
    return ident2(S["u"] * ds * ca.cos(e), _vdot(), obstacle_domain(), "eq27")


@claim(
    id="eq29",
    equation="(29)",
    kind="identity",
    statement="ė_ψs = (ẏ_s x_s − y_s ẋ_s)/(x_s² + y_s²) − ω = u (y_s1 cos ψ_s − x_s1 sin ψ_s)/d_s − ω, ẋ_s = u x_s1",
    erratum="(29): ė_ψs as printed does not match the derivative of e_ψs.",
)
def _eq29(ctx):
    out = avoidance_outputs(TABLE1_N)
    g, psi_s, e = out[3], out[4], out[5]
    xs, ys = g[0], g[1]
    xsd, ysd = ddt(xs), ddt(ys)
    derived = ddt(e)
    form1 = (ysd * xs - ys * xsd) / (xs**2 + ys**2) - S["omega"]
    xs1, ys1 = xsd / S["u"], ysd / S["u"]
    ds = ca.sqrt(xs**2 + ys**2)
    form2 = S["u"] * (ys1 * ca.cos(psi_s) - xs1 * ca.sin(psi_s)) / ds - S["omega"]
    dom = obstacle_domain()
    # the abstract identity is proved for ψ, u, ω in the abstract box: the conclusion's ranges must lie in it
    decompose.require_within(dom, _abstract_domain(), ("psi", "u", "omega"))
    labels = ("first form", "second form (x_s1 := x_s'/u)")
    if ctx.deep:  # the direct comparison on the graph (1000 points, branch cover; no proof: too large for sympy)
        direct = {
            labels[0]: ident2(form1, derived, dom, "eq29_a", n_points=1000),
            labels[1]: ident2(form2, derived, dom, "eq29_b", n_points=1000),
        }
    else:
        direct = dict.fromkeys(labels)
    nodes = {"Gx": xs, "Gy": ys, "Gdx": xsd, "Gdy": ysd}
    shared = _gradient_lemmas(e, xs, ys, xsd, ysd, dom)
    res = {}
    for (label, form), tag in zip(zip(labels, (form1, form2), strict=True), "ab", strict=True):
        fc, link = decompose.cut_lemma(
            f"(29) {tag} in ∇V",
            fn(f"eq29_{tag}", form),
            nodes,
            "the printed form is a function of ∇V = (x_s, y_s),"
            " its rate (ẋ_s, ẏ_s) and ψ, u, ω (its tape with those nodes as inputs)",
        )
        res[label] = _abstract_identity(fc, link, shared, f"(29) {tag}", direct[label])
        shared = {**shared, "ranges": [_same_as(lem, labels[0]) for lem in shared["ranges"]]}
    r = checkers.combine(res)
    if not ctx.deep:
        r.evidence["left_to_deep"] = DEEP_EQ29
    return r


def _same_as(lem, where):
    """``lem`` again, recorded by reference (its proof, and its certificates, are in ``where``'s chain)."""
    ev = {"same_as": f"the lemma {lem.name!r} of the {where}'s chain (one proof, recorded once)"}
    return decompose.Lemma(lem.name, lem.statement, checkers.Result(lem.result.verdict, ev), lem.uses)


DEEP_EQ29 = (
    "the direct comparison of both forms with the graph's ė_ψs (1000 points at 50 digits, branch cover; the proof"
    " is the lemma chain) runs with `verify --deep`"
)
#: ∇V and its rate as the variables of the abstract identities (29), (30): |∇V| ∈ [GRAD_MIN, GRAD_MAX] (polar),
#: |ẋ_s|, |ẏ_s| ≤ RATE_MAX; the range lemmas prove the upper bounds on the domain; |∇V| ≥ GRAD_MIN is assumed
GRAD_MIN, GRAD_MAX, RATE_MAX = 1e-6, 1e4, 1e4
_MINUS_PI = ExactConstant("-pi", -sympy.pi)
_ABSTRACT = ("Gx", "Gy", "Gdx", "Gdy", "psi", "u", "omega")


def _abstract_domain():
    box = (
        ("r", GRAD_MIN, GRAD_MAX),
        ("phi", _MINUS_PI, PI_EXACT),
        ("Gdx", -RATE_MAX, RATE_MAX),
        ("Gdy", -RATE_MAX, RATE_MAX),
        ("psi", *ANY_ANGLE),
        ("u", -0.2, -0.01),
        ("omega", -1.0, 1.0),
    )

    def inputs(v):
        out = dict(v)
        out["Gx"], out["Gy"] = v["r"] * ca.cos(v["phi"]), v["r"] * ca.sin(v["phi"])
        return out

    text = (
        f"∇V = r (cos φ, sin φ), r ∈ [{GRAD_MIN:g}, {GRAD_MAX:g}], φ ∈ [−π, π];"
        f" ẋ_s, ẏ_s ∈ [−{RATE_MAX:g}, {RATE_MAX:g}]; ψ ∈ [−π, π], u ∈ [−0.2, −0.01], ω ∈ [−1, 1]"
        " (the obstacle domain's ψ, u, ω)"
    )
    return checkers.Domain("abstract-gradient", box, inputs, text)


def _abstract_fn(name, fc, expr=None):
    """``fc``'s output (or ``expr``) as a Function of the abstract variables (``ValueError`` if it needs others)."""
    syms = {n: ca.SX.sym(n) for n in _ABSTRACT}
    vals = {**syms, **{fc.name_in(i): syms.get(fc.name_in(i), ca.SX.sym(fc.name_in(i))) for i in range(fc.n_in())}}
    out = fc.call([vals[fc.name_in(i)] for i in range(fc.n_in())])[0] if expr is None else expr(vals)
    extra = sorted({s.name() for s in ca.symvar(out)} - set(_ABSTRACT))
    if extra:
        raise ValueError(f"{name}: depends on {extra} besides ∇V, its rate, ψ, u, ω")
    label = re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_")
    return ca.Function(f"f_{label}", list(syms.values()), [out], list(_ABSTRACT), ["out"])


def _e_cut(e, xs, ys):
    """e_ψs = E(ψ, ∇V): the graph's e_ψs cut at ∇V, and the lemma that it relinks."""
    return decompose.cut_lemma(
        "e_psis = E(psi, grad V)",
        fn("e_psi_s", e),
        {"Gx": xs, "Gy": ys},
        "the graph's e_ψs is a function E of ψ and ∇V = (x_s, y_s) only (its tape with ∇V as an input)",
    )


def _through_chi2(key, text, g_, dom):
    """The range lemma g_ ≤ 0 on ``dom`` with χ² as a variable on pieces ending at χ_b², χ_a² (the clamp of h)."""
    # the clamp of h at χ² = χ_b², χ_a² leaves every enclosure undefined on boxes across it; with χ² as a variable
    # on pieces that end there, each piece decides the clamp
    chi2 = (S["x"] - S["x_i"]) ** 2 + (S["y"] - S["y_i"]) ** 2
    ca_, cb_ = TABLE1["chi_a"] ** 2, TABLE1["chi_b"] ** 2
    pieces = [(0.0, cb_), (cb_, ca_), (ca_, 17.0)]
    opts = {"inequality_options": {"n_samples": 300, "n_starts": 1}}
    r = decompose.bound_through_node(g_fn(g_, "range"), "chi2", chi2, pieces, dom, conclusion=text, **opts)
    return decompose.Lemma(key, text, r)


def _gradient_lemmas(e, xs, ys, xsd, ysd, dom):
    """e_ψs = E(ψ, ∇V) (a cut), its rate by the chain rule, and the ranges of ∇V and its rate on ``dom``."""
    ec, link = _e_cut(e, xs, ys)

    def edot(v):
        return decompose.rate(ec, {"psi": v["omega"], "Gx": v["Gdx"], "Gy": v["Gdy"]}, v)

    chain_rule = decompose.fact(
        "chain rule",
        "the graph's ė_ψs = ∂E/∂ψ ω + ∂E/∂∇V · (ẋ_s, ẏ_s), (ẋ_s, ẏ_s) = d∇V/dt along (1)",
        "the chain rule for e_ψs = E(ψ, ∇V(x, y)) (lemma e_psis = E(psi, grad V)): d/dt along (1), ψ̇ = ω",
        ("e_psis = E(psi, grad V)",),
    )
    ranges = [
        _grad_range(xs, ys, dom),
        _through_chi2(
            f"|x_s dot| <= {RATE_MAX:g}", f"|ẋ_s| ≤ {RATE_MAX:g} on the domain", ca.fabs(xsd) - RATE_MAX, dom
        ),
        _through_chi2(
            f"|y_s dot| <= {RATE_MAX:g}", f"|ẏ_s| ≤ {RATE_MAX:g} on the domain", ca.fabs(ysd) - RATE_MAX, dom
        ),
    ]
    return {"link": link, "chain_rule": chain_rule, "ranges": ranges, "edot": _abstract_fn("edot", ec, edot)}


def _grad_range(xs, ys, dom):
    return _through_chi2(
        f"|grad V| <= {GRAD_MAX:g}", f"|∇V| ≤ {GRAD_MAX:g} on the domain", xs**2 + ys**2 - GRAD_MAX**2, dom
    )


def _abstract_identity(fc, link_form, shared, label, direct):
    """The printed form (cut at ∇V and its rate) ≡ the chain-rule ė_ψs, in the abstract variables; the lemma chain."""
    ident_abs = decompose.timed(
        checkers.check_identity, _abstract_fn(f"{label} abstract", fc), shared["edot"], _abstract_domain()
    )
    lemmas = [
        shared["link"],
        shared["chain_rule"],
        link_form,
        decompose.Lemma(
            f"{label} = E rate",
            "in the variables ∇V = r(cos φ, sin φ), its rate (ẋ_s, ẏ_s) and ψ, u, ω: the printed"
            " form equals ∂E/∂ψ ω + ∂E/∂∇V · (ẋ_s, ẏ_s)",
            ident_abs,
        ),
        *shared["ranges"],
    ]
    return decompose.chain(
        f"{label} = ė_ψs at every point of the domain where |∇V| ≥ {GRAD_MIN:g} (assumed: ψ_s = atan2(y_s, x_s) and"
        " the printed quotients are undefined where ∇V = 0, at the critical points of V)",
        lemmas,
        direct,
        rule="the graph's ė_ψs and the printed form are the same function of (∇V, its rate, ψ, u, ω), evaluated at"
        " the graph's values, which lie in the abstract box (range lemmas; |∇V| ≥ 1e-06 assumed)",
    )


@claim(
    id="xs1_ys1",
    equation="(29)",
    kind="identity",
    statement="x_s1 = cos ψ + Σ βᵢ e^{−σᵢ}[{(4ϱ/δᵢ)(h/δᵢ + Δ_s) − Δṡ/u}(x − xᵢ) − (2h/δᵢ + Δ_s) cos ψ], y_s1 likewise",
    printed=lambda: (F("printed x_s1", xs1_ys1_printed(TABLE1_N)[0], BAND_REF),),
    correction=r"x_{s1} = \cos\psi + \sum_i \beta_i"
    r" e^{-\sigma_i}\left[\left\{\frac{4\varrho}{\delta_i}\left(\frac{h}{\delta_i}"
    r" - \Delta_s\right) + \frac{\dot\Delta_s}{u}\right\}(x - x_i) - \left(\frac{2h}{\delta_i} -"
    r" \Delta_s\right)\cos\psi"
    r"\right]\text{ with the corrected }\dot\Delta_s",
    correct=_xs1_ys1_correct,
    erratum="(29): x_s1, y_s1 are d/dt of the printed (23) taken with the printed ḣ of (26), so they carry its sign "
    "error (and the printed Δṡ): Δ_s and Δṡ must enter with the opposite signs.",
)
def _xs1_ys1(ctx):
    dom = obstacle_domain()
    pxs, pys = xs_ys_printed(TABLE1_N)
    own = [ddt(pxs) / S["u"], ddt(pys) / S["u"]]
    return checkers.combine(
        {
            "vs derived (the graph's x_s'/u)": ident2(xs1_ys1_printed(TABLE1_N), _xs1_derived(), dom, "xs1"),
            "vs the print's own (23) differentiated": ident2(xs1_ys1_printed(TABLE1_N), own, dom, "xs1_own"),
            "vs the print's own (23) differentiated with the print's ḣ (26)": ident2(
                xs1_ys1_printed(TABLE1_N), _xs1_with_printed_hdot(), dom, "xs1_own_hdot"
            ),
        }
    )


@claim(
    id="dsdot",
    equation="(29)",
    kind="identity",
    statement="Δṡ = −(π²/2) n² [A (π²/2) n(n−1) cosⁿ⁻²ς sinⁿ⁻¹ϖ γ + B (π²/2) n cos ς sinⁿ⁻¹ϖ γ + C π(n−1) sinⁿ⁻²ϖ"
    " γ − D π sin ϖ γ] χ̇ − ḣ/χ²",
    correction=r"\dot\Delta_s = \left(\frac{d^2h}{d\chi^2} - \Delta_s\right)\frac{\dot\chi}{\chi},\ \dot\chi ="
    r" \frac{u\varrho}{\chi}",
    correct=_dsdot_correct,
    erratum="(29): the printed Δṡ is not d/dt[(dh/dχ)/χ]; correct: Δṡ = (d²h/dχ² − Δ_s)·χ̇/χ with χ̇ = uϱ/χ.",
)
def _dsdot(ctx):
    dom = obstacle_domain("band")
    return checkers.combine(
        {f"n={n}": ident2(delta_s_dot_printed(n), _delta_s_derived(n), dom, f"dsdot_n{n}") for n in (1, 2, 3)}
    )


@claim(
    id="eq30",
    equation="(30)",
    kind="identity",
    statement="with (22): ė_ψs = −K_s tanh(e_ψs)",
    erratum="(30): ė_ψs = −K_s tanh(e_ψs) does not hold under (22).",
)
def _eq30(ctx):
    dom = obstacle_domain()
    direct = None
    if ctx.deep:  # the direct comparison on the graph (1000 points, branch cover; no proof: too large for sympy)
        u, w = _law_uw()
        e = avoidance_outputs(TABLE1_N)[5]
        direct = ident2(-S["Ks"] * ca.tanh(e), ddt(e, u, w), dom, "eq30")
    r = _eq30_chain(dom, direct)
    if not ctx.deep:
        r.evidence["left_to_deep"] = DEEP_EQ30
    return r


DEEP_EQ30 = (
    "the direct comparison of −K_s tanh e_ψs with the graph's ė_ψs under (22) (1000 points at 50 digits, branch"
    " cover; the proof is the lemma chain) runs with `verify --deep`"
)
#: the entries of ∇²V as variables of the abstract identity (30); the range lemmas prove |∂²V/∂xᵢ∂xⱼ| ≤ HESS_MAX
HESS_MAX = 1e4
#: |∇V| ≥ LAW_GRAD_MIN assumed in (30): the law divides by max(x_s² + y_s², EPS), which is x_s² + y_s² only where
#: |∇V|² ≥ EPS = 1e-12 (where it is below, (30) fails by the ratio); 2e-6 keeps the box end above it in floats
LAW_GRAD_MIN = 2e-6
_LAW_ABSTRACT = ("Gx", "Gy", "H00", "H01", "H11", "psi")
_LAW_GAINS = ("K1", "Ks", "u_max")


def _law_with_hessian():
    """The outputs of :func:`laws.avoidance_with_hessian` on the pool symbols (those of ``avoidance_outputs``)."""
    law = laws.avoidance_with_hessian(TABLE1_N, 1, pi_input=True)
    pot = (S["beta"], S["delta"], S["chi_a"], S["chi_b"], PI, S["K1"], S["Ks"], S["u_max"])
    return law, law(q_state(), ca.DM([0, 0]), obstacle_pos(), *pot)


def _law_link_lemmas(o):
    """The law's (u, ω, ψ_s, e_ψs) are :func:`laws.law_from_derivatives` at the graph's ψ, ∇V, ∇²V, and that is
    :func:`laws.gradient_law_on_derivatives` at their values.

    ``o``: the outputs of the law with its ∇²V node as an extra output (on the pool symbols).
    """
    rec = laws.law_from_derivatives(S["psi"], o[3], o[6], S["K1"], S["Ks"], S["u_max"], PI)
    plain = dict(zip(laws.avoidance(TABLE1_N, 1).name_out(), avoidance_outputs(TABLE1_N), strict=True))
    names = laws.gradient_law_on_derivatives().name_out()
    return [
        decompose.same_tape_lemma(
            "law = law(psi, grad V, hess V)",
            "the law's u, ω, ψ_s, e_ψs are law_from_derivatives (the construction every gradient law uses) at ψ, the"
            " graph's ∇V and the ∇²V node of the law (exposed by avoidance_with_hessian, a separate Function)",
            [_tape_pair(plain[k], r) for k, r in zip(names, rec, strict=True)],
            "the tapes of u, ω, ψ_s, e_ψs compared instruction by instruction",
        ),
        decompose.fact(
            "one construction",
            "law_from_derivatives at the graph's ∇V, ∇²V has the values of gradient_law_on_derivatives at theirs",
            "gradient_law_on_derivatives is law_from_derivatives on symbols; built on expressions, CasADi rewrites"
            " some operations as it builds them (x + (−y) as x − y, if_else_zero(c, v)·w as if_else_zero(c, v·w)),"
            " exact for the finite values of the domain (range lemmas)",
            ("law = law(psi, grad V, hess V)",),
        ),
    ]


def _tape_pair(a, b):
    """Functions of a and b (expressions of the pool symbols) on the same inputs (the symbols either uses)."""
    both = fn("both", [a, b])
    ins = both.sx_in()
    a_b = both.call(ins)[0]
    return ca.Function("a", ins, [a_b[0]]), ca.Function("b", ins, [a_b[1]])


def _tape_equal_lemma(name, statement, a, b):
    """a ≡ b (expressions of the pool symbols) because their Functions have the same tape."""
    return decompose.same_tape_lemma(name, statement, [_tape_pair(a, b)], "the same tape instruction by instruction")


def _law_abstract_domain():
    box = (
        ("r", LAW_GRAD_MIN, GRAD_MAX),
        ("phi", _MINUS_PI, PI_EXACT),
        *((h, -HESS_MAX, HESS_MAX) for h in ("H00", "H01", "H10", "H11")),
        ("psi", *ANY_ANGLE),
    )

    def inputs(v):
        out = {**{k: TABLE1[k] for k in _LAW_GAINS}, **v}
        out["Gx"], out["Gy"] = v["r"] * ca.cos(v["phi"]), v["r"] * ca.sin(v["phi"])
        return out

    text = (
        f"∇V = r (cos φ, sin φ), r ∈ [{LAW_GRAD_MIN:g}, {GRAD_MAX:g}], φ ∈ [−π, π]; the four entries of ∇²V in"
        f" [−{HESS_MAX:g}, {HESS_MAX:g}]; ψ ∈ [−π, π]; Table 1's K1, K_s, u_max"
    )
    return checkers.Domain("abstract-law", with_exact_pi(box), inputs, text)


def _law_abstract_fns(rate_entries=("H00", "H01", "H10", "H11")):
    """The graph's ė_ψs under (22) by the chain rule, and −K_s tanh e_ψs, as Functions of ∇V, ∇²V, ψ and the gains.

    ``rate_entries``: the entries of ∇²V the rate of ∇V is computed with (row by row; tests give wrong ones).
    """
    names = ("Gx", "Gy", "H00", "H01", "H10", "H11", "psi", *_LAW_GAINS, "pi")
    syms = {n: ca.SX.sym(n) for n in names}
    od = laws.gradient_law_on_derivatives()
    grad = ca.vertcat(syms["Gx"], syms["Gy"])
    hess = ca.blockcat([[syms["H00"], syms["H01"]], [syms["H10"], syms["H11"]]])
    vals = {**syms, "grad_V": grad, "hess_V": hess}
    u, omega, _, e = od.call([vals[n] for n in od.name_in()])
    a, b = u * ca.cos(syms["psi"]), u * ca.sin(syms["psi"])
    # the rate of ∇V along (1) is its Jacobian times (ẋ, ẏ); the Hessian lemmas say that is the law's ∇²V
    h00, h01, h10, h11 = (syms[k] for k in rate_entries)
    g_dot = ca.vertcat(h00 * a + h01 * b, h10 * a + h11 * b)
    edot = ca.jtimes(e, ca.vertcat(syms["psi"], grad), ca.vertcat(omega, g_dot))
    return [
        ca.Function(f"f_{label}", list(syms.values()), [expr], list(names), ["out"])
        for label, expr in (("edot_law", edot), ("minus_Ks_tanh_e", -syms["Ks"] * ca.tanh(e)))
    ]


def _eq30_chain(dom, direct):
    """(30) from lemmas: the law cut at ∇V and ∇²V, the graph's ∇²V is the Jacobian of ∇V, an abstract identity."""
    _, o = _law_with_hessian()
    g, hess = o[3], o[6]
    xs, ys = g[0], g[1]
    jac = ca.jacobian(g, q_state()[:2])
    hess_lemmas = [
        _tape_equal_lemma(
            "H10 = H01", "the law's ∇²V is symmetric: its (1, 0) entry is its (0, 1) entry", hess[1, 0], hess[0, 1]
        ),
        _tape_equal_lemma("H00 = d(x_s)/dx", "the law's ∂²V/∂x² is AD's ∂x_s/∂x", hess[0, 0], jac[0, 0]),
        _tape_equal_lemma("H01 = d(x_s)/dy", "the law's ∂²V/∂x∂y is AD's ∂x_s/∂y", hess[0, 1], jac[0, 1]),
        _tape_equal_lemma("H11 = d(y_s)/dy", "the law's ∂²V/∂y² is AD's ∂y_s/∂y", hess[1, 1], jac[1, 1]),
        decompose.Lemma(
            "d(x_s)/dy = d(y_s)/dx",
            "AD's ∂x_s/∂y ≡ ∂y_s/∂x on the domain (so the law's (1, 0) entry is the rate of y_s in x)",
            decompose.timed(ident2, jac[0, 1], jac[1, 0], dom, "eq30_schwarz"),
        ),
    ]
    chain_rule = decompose.fact(
        "chain rule",
        "the graph's ė_ψs under (22) = ∂E/∂ψ ω + ∂E/∂∇V · J(u cos ψ, u sin ψ), J the Jacobian of the graph's ∇V",
        "the chain rule for e_ψs = E(ψ, ∇V(x, y)) along (1) with (u, ω) of (22): ψ̇ = ω, (ẋ, ẏ) = u(cos ψ, sin ψ)",
        ("law = law(psi, grad V, hess V)", "one construction"),
    )
    entries = {"H00": hess[0, 0], "H01": hess[0, 1], "H10": hess[1, 0], "H11": hess[1, 1]}
    ranges = [_grad_range(xs, ys, dom)] + [
        _through_chi2(f"|{k}| <= {HESS_MAX:g}", f"|{k}| ≤ {HESS_MAX:g} on the domain", ca.fabs(v) - HESS_MAX, dom)
        for k, v in entries.items()
        if k != "H10"  # the same tape as H01 (lemma H10 = H01)
    ]
    lhs, rhs = _law_abstract_fns()
    decompose.require_within(dom, _law_abstract_domain(), ("psi",))  # the abstract identity's ψ covers the domain's
    ident_abs = decompose.timed(checkers.check_identity, lhs, rhs, _law_abstract_domain())
    lemmas = [
        *_law_link_lemmas(o),
        *hess_lemmas,
        chain_rule,
        decompose.Lemma(
            "(30) abstract",
            "in the variables ∇V = r(cos φ, sin φ), ∇²V and ψ: ∂E/∂ψ Ω + ∂E/∂∇V · ∇²V (U cos ψ, U sin ψ) ≡"
            " −K_s tanh E, (U, Ω, E) the law on ∇V, ∇²V (gradient_law_on_derivatives)",
            ident_abs,
        ),
        *ranges,
    ]
    return decompose.chain(
        f"with (22): ė_ψs = −K_s tanh e_ψs at every point of the domain where |∇V| ≥ {LAW_GRAD_MIN:g} (assumed:"
        f" ψ_s = atan2(y_s, x_s) is undefined where ∇V = 0, at the critical points of V; the law's"
        f" max(x_s² + y_s², {EPS:g}) is x_s² + y_s² there)",
        lemmas,
        direct,
        rule="the law's ∇²V times (u cos ψ, u sin ψ) is the rate of ∇V (the Hessian lemmas), so the graph's ė_ψs and"
        " −K_s tanh e_ψs are the two abstract functions at the graph's ∇V, ∇²V, ψ, which lie in the abstract box"
        f" (range lemmas; |∇V| ≥ {LAW_GRAD_MIN:g} assumed)",
    )


@claim(
    id="eq_vdot_final",
    equation="after (30)",
    kind="inequality",
    statement="V̇ = −tanh[K₁ d_s p(e_ψs)] d_s u_max cos(e_ψs) ≤ 0",
    correction=r"\dot V = -\tanh[K_1 d_s p(e_{\psi s})]\,d_s u_{max}\cos e_{\psi s} \le 0 \text{ only where }"
    r" |e_{\psi s}| \le \pi/2",
    correct=_eq_vdot_final_correct,
    erratum="after (30): V̇ = −tanh[K₁ d_s p(e_ψs)] d_s u_max cos e_ψs ≤ 0 only while |e_ψs| ≤ π/2; "
    "for larger heading errors V increases until (30) has turned the robot.",
)
def _eq_vdot_final(ctx):
    dom = obstacle_domain()
    return checkers.combine(
        {
            "Vdot = -tanh[K1 d_s p] d_s u_max cos e": ident2(_vdot_final_printed(), vdot_law(), dom, "vdot_final_id"),
            "Vdot <= 0": ineq(vdot_law(), dom, "vdot_final_sign"),
        }
    )


@claim(
    id="eq25_omega_bound",
    equation="(25)",
    kind="inequality",
    statement="(25) K₁ u_max ≤ ω_max, K_s > 0 keeps |ω| ≤ ω_max (anti-saturation)",
    assumptions=f"Table 1, ω_max = {OMEGA_MAX:g} rad/s",
    erratum="(25): K₁u_max ≤ ω_max, K_s > 0 do not keep |ω| of (22) below ω_max near an obstacle.",
)
def _eq25_omega(ctx):
    _, w = _law_uw()
    dom = checkers.Domain(
        "obstacle-field",
        with_exact_pi((("chi", 1.0, 6.0), ("theta", *ANY_ANGLE), ("psi", *ANY_ANGLE))),
        obstacle_inputs,
        "robot at χ ∈ [χ_b, 6] from the obstacle at (4, 4), any angle and heading; Table 1, n = 1, "
        f"ω_max = {OMEGA_MAX:g} rad/s (the bundled scenarios' choice; (25) asks K1 u_max = 0.02 ≤ ω_max).",
    )
    r = ineq(ca.fabs(w) - OMEGA_MAX, dom, "eq25_omega")
    sims = {}
    for name in ("fig10-avoidance", "fig11-avoidance", "fig12-two-obstacles", "fig13-avoidance"):
        sims[name] = checkers.num(ctx.sim(load_scenario(name)).metrics["max_abs_omega"])
    r.evidence["max_abs_omega_along_bundled_runs"] = sims
    return r


@claim(
    id="thm2_convergence",
    equation="Theorem 2",
    kind="stability",
    statement="with (19), (21), (22) under (25) the robot is globally asymptotically stable (reaches the target)",
    assumptions="Table 1 with systematic starts (ring, symmetric line, inside the band, two obstacles); and a "
    "sampled family searched in the batch engine: n ∈ {1, 2, 3}, 1-3 obstacles 1-200 m from the target, β, δ, "
    "χa, χb and gains within (25) (wheelbot_cas.verify.search, family and size in the evidence)",
    erratum="Theorem 2: not global — a start on the line through the target and the obstacle ends at a saddle "
    "equilibrium of V behind the obstacle (the robot stops there).",
)
def _thm2_convergence(ctx):
    runs = _thm2_runs(ctx)
    r = checkers.check_runs([run_outcome(x) for x in runs])
    return checkers.combine(
        {"hand-picked runs": r, "search": search.part_against(ctx.search("theorem2"), search.STALL_KINDS)}
    )


@claim(
    id="thm2_collision_free",
    equation="Theorem 2",
    kind="stability",
    statement="… without obstacle collision (never within χ_b of an obstacle)",
    assumptions="the runs and the searched family of thm2_convergence",
    erratum="Theorem 2: a run comes within χ_b of an obstacle.",
)
def _thm2_collision(ctx):
    runs = _thm2_runs(ctx)
    r = checkers.check_runs([run_outcome(x) for x in runs], clearance=TABLE1["chi_b"], need_reach=False)
    return checkers.combine(
        {"hand-picked runs": r, "search": search.part_against(ctx.search("theorem2"), search.COLLISION_KINDS)}
    )
