"""Sec. 3.1, the positioning law: (4), (5), (10), (13)-(17), Theorem 1 and the bound (11) on ω."""

from __future__ import annotations

import math
from functools import cache

import casadi as ca
import sympy

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.graph import model
from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers, decompose
from wheelbot_cas.verify.claims.common import (
    MINUS_PI_EXACT,
    PI,
    PI_EXACT,
    SQRT2,
    F,
    S,
    abstraction,
    ddt,
    factor,
    g_fn,
    ident2,
    ineq,
    ineq_by_factors,
    omega_set_domain,
    p_printed,
    polar,
    positioning_domain,
    positioning_law,
    q_dot,
    q_state,
    run_outcome,
    with_exact_pi,
    with_start,
)
from wheelbot_cas.verify.claims.record import claim


@cache
def _pe():
    """p(e_ψ) of (10), one node shared by the formulas that use it."""
    return p_printed(S["e_psi"])


@cache
def _t():
    """tanh[K₁ d p(e_ψ)], one node shared by the formulas that use it."""
    return ca.tanh(S["K1"] * S["d"] * _pe())


#: ψ ∈ [−2π, 2π] with exact ends (±fl(2π) would leave out the headings within 2.4e-16 of ±2π)
_TWO_PI_RANGE = (ExactConstant("-2*pi", -2 * sympy.pi), ExactConstant("2*pi", 2 * sympy.pi))


def _angles_domain(description):
    """The robot in [−1, 1]², unwrapped heading ψ ∈ [−2π, 2π], target at the origin (for (4))."""
    box = (("x", -1.0, 1.0), ("y", -1.0, 1.0), ("psi", *_TWO_PI_RANGE), ("x_p", 0.0, 0.0), ("y_p", 0.0, 0.0))
    return checkers.Domain("angles", with_exact_pi(box), lambda v: v, description)


def _eq4_correct(ctx):
    _, alpha, _ = polar()
    e = model.wrap(alpha - S["psi"])
    dom = _angles_domain("as for the print")
    return checkers.combine({"upper": ineq(e - PI, dom, "eq4c_upper"), "lower": ineq(-PI - e, dom, "eq4c_lower")})


def _L1dot_parts(e=None):
    """(derived L̇₁, printed (15), printed bound (16)); the printed ones in the graph's e_ψ, or in ``e``."""
    d_graph, _, e_graph = polar()
    d, e = (d_graph, e_graph) if e is None else (S["d"], e)
    u, omega, zdot = positioning_law()
    L1 = e_graph**2 / 2 + S["Ki"] * S["z"] ** 2 / 2
    state = ca.vertcat(q_state(), S["z"])
    rate = ca.vertcat(q_dot(u, omega), zdot)
    derived = ca.jtimes(L1, state, rate)
    um, K1, Kp = S["u_max"], S["K1"], S["Kp"]
    printed = e * (um * ca.tanh(K1 * d * p_printed(e)) / d - Kp) * ca.sin(e)
    bound = e * (um * K1 * p_printed(e) - Kp) * ca.sin(e)
    return derived, printed, bound


def _L2_parts():
    d, _, e = polar()
    u, omega, _ = positioning_law()
    derived = ddt(d**2 / 2, u, omega)
    um, K1 = S["u_max"], S["K1"]
    t = ca.tanh(K1 * d * p_printed(e))
    printed = -d * um * t * ca.cos(e)
    bound = -(SQRT2 / 2) * d * um * t
    return derived, printed, bound


def _eq17_correct(ctx):
    derived, _, bound = _L2_parts()
    dom = positioning_domain("polar-quarter", e=(-math.pi / 4, math.pi / 4))
    return ineq(derived - bound, dom, "eq17_corrected")


def thm1_scenarios():
    """Fig. 6's five starts plus a grid in (d, e_ψ(0)): the law is invariant under rotations about the target."""
    base = load_scenario("fig06-start1")
    out = [load_scenario(f"fig06-start{k}") for k in range(1, 6)]
    for d0 in (0.05, 0.4, 1.5, 5.0):
        for e0 in (0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, 0.99 * math.pi, math.pi):
            # robot at (-d0, 0): the target is at bearing α = 0, so ψ = α − e_ψ = −e_ψ
            t_final = round(2 * d0 / base.robot.u_max + 300.0)
            out.append(
                with_start(base, f"thm1-d{d0:g}-e{e0 / math.pi:.3g}pi", (-d0, 0.0, -e0), t_final=t_final, dt=0.02)
            )
    return out


@claim(
    id="eq4",
    equation="(4)",
    kind="inequality",
    statement="e_ψ = α − ψ, claimed e_ψ ∈ [−π, π]",
    correction=r"e_\psi = \operatorname{wrap}(\alpha - \psi) = \operatorname{atan2}(\sin(\alpha-\psi),"
    r" \cos(\alpha-\psi))",
    correct=_eq4_correct,
    required=False,
    erratum="(4): e_ψ = α − ψ is not in [−π, π] once the heading ψ is unwrapped; use e_ψ = wrap(α − ψ).",
)
def _eq4(ctx):
    _, alpha, _ = polar()
    e_printed = alpha - S["psi"]
    dom = _angles_domain(
        "robot anywhere in [−1, 1]² (d > 0 almost surely), heading ψ ∈ [−2π, 2π] (headings are not wrapped),"
        " target at the origin"
    )
    return checkers.combine(
        {
            "e_psi <= pi": ineq(e_printed - PI, dom, "eq4_upper"),
            "e_psi >= -pi": ineq(-PI - e_printed, dom, "eq4_lower"),
        }
    )


@claim(
    id="eq5",
    equation="(5)",
    kind="identity",
    statement="ḋ = −u cos(e_ψ), ė_ψ = (u/d) sin(e_ψ) − ω",
    printed=lambda: (
        F("printed (5)", [-S["u"] * ca.cos(S["e_psi"]), S["u"] / S["d"] * ca.sin(S["e_psi"]) - S["omega"]]),
    ),
    derived=lambda: (F("derived d-dot, e-dot along (1)", [ddt(polar()[0]), ddt(polar()[2])]),),
)
def _eq5(ctx):
    d, _, e = polar()
    derived = [ddt(d), ddt(e)]
    printed = [-S["u"] * ca.cos(e), S["u"] / d * ca.sin(e) - S["omega"]]
    return ident2(printed, derived, positioning_domain(gains="fig6"), "eq5")


def _e_of_s(v):
    """e_ψ = π·s_e (the domain of (10): s_e ∈ [−1, 1] is e ∈ [−π, π] exactly)."""
    return {**v, "e_psi": v["s_e"] * v["pi"]}


@claim(
    id="eq10",
    equation="(10)",
    kind="inequality",
    statement="p(x) = (π² − x²)/π², claimed 0 ≤ p ≤ 1 on [−π, π]",
    printed=lambda: (F("p", p_printed(S["e_psi"])),),
    erratum="(10): p leaves [0, 1] on [−π, π].",
)
def _eq10(ctx):
    p = p_printed(S["e_psi"])
    e = S["e_psi"]
    # e = π·s with s ∈ [−1, 1] is the printed range with exact ends. A box from −fl(π) to fl(π) leaves out the 1.2e-16
    # next to ±π, where p ≥ 0 is tight (p(±π) = 0): the interval proof of p ≥ 0 then rests on that gap (session 11)
    dom = checkers.Domain(
        "e", with_exact_pi((("s_e", -1.0, 1.0),)), _e_of_s, "e = π·s_e, s_e ∈ [−1, 1]: e ∈ [−π, π] with exact ends"
    )
    # π² enclosed once in the numerator and once in the denominator never gives p − 1 ≤ 0 at e = 0: the
    # rewrite p − 1 = −e²/π² (a proved identity) cancels it before it is enclosed
    upper = ineq_by_factors(p - 1, [factor("-e^2/pi^2", -(e**2) / PI**2, -1)], dom, "eq10_upper", "p ≤ 1")
    # p ≥ 0 is tight at e = ±π, where no interval enclosure of π² − e² (π enclosed twice) is ≥ 0: the rewrite
    # −p = (s_e − 1)(s_e + 1) (a proved identity on the domain) has factors whose signs hold with exact ends
    s_e = S["s_e"]
    lower_factors = [factor("s_e - 1", s_e - 1, -1), factor("s_e + 1", s_e + 1, +1)]
    lower = ineq_by_factors(-p, lower_factors, dom, "eq10_lower", "p ≥ 0")
    return checkers.combine({"p >= 0": lower, "p <= 1": upper})


@claim(
    id="eq13_15",
    equation="(13)-(15)",
    kind="identity",
    statement="(12) under (9): ḋ = −u_max tanh[K₁ d p(e_ψ)] cos e_ψ, ė_ψ = (u_max tanh[K₁dp]/d) sin e_ψ − K_p sin"
    " e_ψ − K_i z, ż = e_ψ",
    printed=lambda: (
        F(
            "printed (13)-(15)",
            [
                -S["u_max"] * _t() * ca.cos(S["e_psi"]),
                (S["u_max"] * _t() / S["d"]) * ca.sin(S["e_psi"]) - S["Kp"] * ca.sin(S["e_psi"]) - S["Ki"] * S["z"],
                S["e_psi"],
            ],
        ),
    ),
)
def _eq13_15(ctx):
    d, _, e = polar()
    u, omega, zdot = positioning_law()
    derived = [ddt(d, u, omega), ddt(e, u, omega), zdot]
    um, K1, Kp, Ki, z = S["u_max"], S["K1"], S["Kp"], S["Ki"], S["z"]
    t = ca.tanh(K1 * d * p_printed(e))
    printed = [-um * t * ca.cos(e), (um * t / d) * ca.sin(e) - Kp * ca.sin(e) - Ki * z, e]
    return ident2(printed, derived, positioning_domain(), "eq13_15")


@claim(
    id="eq_L1dot",
    equation="(15)",
    kind="identity",
    statement="L₁ = e_ψ²/2 + K_i z²/2, L̇₁ = e_ψ {u_max tanh[K₁ d p(e_ψ)]/d − K_p} sin(e_ψ)",
    printed=lambda: (F("printed L1dot", S["e_psi"] * (S["u_max"] * _t() / S["d"] - S["Kp"]) * ca.sin(S["e_psi"])),),
    derived=lambda: (F("derived L1dot", _L1dot_parts()[0]),),
)
def _eq_L1dot(ctx):
    derived, printed, _ = _L1dot_parts()
    return ident2(printed, derived, positioning_domain(), "eq_L1dot")


#: the ranges of (16)'s domain: wide enough for the trajectories of eq11's proof (Fig. 6's gains have t = 2.75;
#: K_i z² ≤ π² gives |z| ≤ π/√K_i ≤ 994 for K_i ≥ 1e-5); the identities and factor signs do not get harder with them
EQ16_D, EQ16_T, EQ16_Z = (0.01, 50.0), (0.01, 10.0), (-1000.0, 1000.0)
#: x = K1 d p(e) ≤ K1 d ≤ 10 · 50 on (16)'s domain
EQ16_X_MAX = 600.0


def eq16_domain():
    """The domain of (16): polar about the target, gains satisfying (11) (K_p = K₁u_max(1 + t))."""
    exact = "Heading errors e_ψ ∈ [−π, π] with exact ends (the graph's e_ψ = atan2(…) can be π itself)."
    return positioning_domain(
        gains="eq11", d=EQ16_D, z=EQ16_Z, t=EQ16_T, e=(MINUS_PI_EXACT, PI_EXACT), description=exact
    )


@claim(
    id="eq16",
    equation="(16)",
    kind="inequality",
    statement="L̇₁ ≤ e_ψ [u_max K₁ p(e_ψ) − K_p] sin(e_ψ) = −W(e_ψ), with W ≥ 0 under (11)",
    printed=lambda: (F("printed -W", S["e_psi"] * (S["u_max"] * S["K1"] * _pe() - S["Kp"]) * ca.sin(S["e_psi"])),),
    assumptions="(11): 0 < u_max K₁ < K_p",
    erratum="(16): the bound L̇₁ ≤ −W fails.",
)
def _eq16(ctx):
    derived, printed, bound = _L1dot_parts()
    dom = eq16_domain()
    _, printed_e, bound_e = _L1dot_parts(S["e_psi"])
    # g = 0 on the whole plane e_ψ = 0: bisection alone never closes. The graph's L̇₁ is (15) as printed (an
    # identity), a function of the graph's e_ψ ∈ [−π, π]; on that interval, in pieces, g is a product of factors
    # of proved signs
    link = decompose.Lemma(
        "L1dot = (15) as printed",
        "the graph's L̇₁ equals the printed (15), in the graph's e_ψ and d",
        decompose.timed(ident2, printed, derived, dom, "eq16_link"),
    )
    d_link = decompose.Lemma(
        "d of (4) = d",
        "the graph's distance d of (4) is the domain's d (so it lies in its range)",
        decompose.timed(ident2, polar()[0], S["d"], dom, "eq16_d"),
    )
    lower = _by_pieces(
        derived - bound,
        dom,
        printed_e - bound_e,
        "L̇₁ ≤ −W",
        (link, d_link),
        "eq16_bound",
        lambda piece: [_esin(piece), factor("u_max/d", S["u_max"] / S["d"], 1), _tanh_factor(piece)],
    )
    w = _by_pieces(
        bound,
        dom,
        bound_e,
        "W ≥ 0 under (11)",
        None,
        "eq16_W",
        lambda piece: [
            _esin(piece),
            factor("K1 u_max", S["K1"] * S["u_max"], 1),
            factor("p(e) - 1 - t", _p_piece(piece) - 1 - S["t"], -1),
        ],
    )
    return checkers.combine({"L1dot <= -W": lower, "W >= 0 under (11)": w})


#: sampling before the interval proof of a lemma (its sign is proved; the samples only refute a wrong one fast)
LEMMA_SAMPLING = {"n_samples": 400, "n_starts": 2}
#: the pieces of e_ψ ∈ [−π, π]: the middle one in e_ψ itself, the outer ones in η = π ∓ e_ψ ∈ [0, π − 1]
PIECES = ("middle", "right", "left")
_PI_MINUS_1 = ExactConstant("pi - 1", sympy.pi - 1)


def _piece_domain(piece, box=None):
    """The low-dimensional domain of (16) on one piece of e_ψ ∈ [−π, π], gains satisfying (11)."""
    gains = [("d", *EQ16_D), ("K1", 0.1, 10.0), ("t", *EQ16_T), ("u_max", 0.01, 1.0)]
    if piece == "middle":
        first, words = ("e_psi", -1.0, 1.0), "e_ψ ∈ [−1, 1]"
    else:
        first = ("eta", 0.0, _PI_MINUS_1)
        words = "e_ψ = π − η" if piece == "right" else "e_ψ = η − π"
        words += ", η ∈ [0, π − 1]"

    def inputs(v):
        out = dict(v)
        if piece == "right":
            out["e_psi"] = v["pi"] - v["eta"]
        elif piece == "left":
            out["e_psi"] = v["eta"] - v["pi"]
        out["Kp"] = v["K1"] * v["u_max"] * (1 + v["t"])
        return out

    text = (
        f"{words}; d ∈ [{EQ16_D[0]:g}, {EQ16_D[1]:g}]; gains satisfying (11): Kp = K1 u_max (1 + t), t ∈"
        f" [{EQ16_T[0]:g}, {EQ16_T[1]:g}], K1 ∈ [0.1, 10], u_max ∈ [0.01, 1]"
    )
    return checkers.Domain(f"eq16-{piece}", with_exact_pi([first, *gains]), inputs, text)


def _p_piece(piece):
    """p(e_ψ) on a piece: p itself in the middle, η(2π − η)/π² = p(π ∓ η) outside (no π² − π² to enclose)."""
    if piece == "middle":
        return _pe()
    eta = S["eta"]
    return eta * (2 * PI - eta) / PI**2


def _esin(piece):
    """e_ψ sin e_ψ ≥ 0 on a piece: e sin e in the middle, (π − η) sin η outside."""
    if piece == "middle":
        return factor("e sin e", S["e_psi"] * ca.sin(S["e_psi"]), 1)
    return factor("(pi - eta) sin eta", (PI - S["eta"]) * ca.sin(S["eta"]), 1)


def _tanh_factor(piece):
    """tanh(x) − x ≤ 0 for x = K1 d p(e_ψ) ∈ [0, EQ16_X_MAX]."""
    x = abstraction(S["K1"] * S["d"] * _p_piece(piece), 0.0, EQ16_X_MAX, "x = K1 d p(e)")
    return factor("tanh(x) - x", ca.tanh(S["xi"]) - S["xi"], -1, x)


def _by_pieces(g, dom, g_low, conclusion, link, name, factors_of):
    """g ≤ 0 on ``dom`` from g_low(e_ψ) ≤ 0 on each piece of [−π, π] (the graph's e_ψ lies there)."""
    direct = decompose.timed(checkers.check_inequality, g_fn(g, name), dom, prover=None)
    lemmas = [] if link is None else list(link)
    lemmas.append(
        decompose.fact(
            "e_psi in [-pi, pi]",
            "the graph's e_ψ = wrap(α − ψ) = atan2(sin, cos) lies in [−π, π]",
            "definition: atan2 returns values in [−π, π] (C99 7.12.4.4; CasADi's atan2 is C's)",
        )
    )
    spans = {"middle": (-1, 1), "right": (1, sympy.pi), "left": (-sympy.pi, -1)}
    lemmas.append(decompose.cover_lemma("pieces cover [-pi, pi]", (-sympy.pi, sympy.pi), list(spans.values())))
    for piece in PIECES:
        r = decompose.factor_bound(
            g_fn(g_low, f"{name}_{piece}"),
            factors_of(piece),
            _piece_domain(piece),
            conclusion=f"{conclusion} on the piece {piece}",
            inequality_options=LEMMA_SAMPLING,
        )
        lemmas.append(
            decompose.Lemma(f"piece {piece}", f"{conclusion} for e_ψ on the piece {piece}", r, ("e_psi in [-pi, pi]",))
        )
    rule = (
        "the graph's g is the printed low-dimensional g at the graph's e_ψ ∈ [−π, π] (and d, gains in the"
        " domain); g ≤ 0 there on every piece, and the pieces cover [−π, π]"
    )
    return decompose.chain(conclusion, lemmas, direct, rule=rule)


@claim(
    id="eq17",
    equation="(17)",
    kind="inequality",
    statement="L̇₂ = −d u_max tanh[K₁ d p(e_ψ)] cos(e_ψ) ≤ −(√2/2) d u_max tanh[K₁ d p(e_ψ)]",
    printed=lambda: (
        F("printed L2dot", -S["d"] * S["u_max"] * _t() * ca.cos(S["e_psi"])),
        F("printed bound", -(SQRT2 / 2) * S["d"] * S["u_max"] * _t()),
    ),
    derived=lambda: (F("derived L2dot", _L2_parts()[0]),),
    correction=r"\dot L_2 = -d\,u_{max}\tanh[K_1 d\,p(e_\psi)]\cos e_\psi \le -\tfrac{\sqrt2}{2}\,d\,u_{max}"
    r"\tanh[K_1 d\,p(e_\psi)] \text{ only where } \cos e_\psi \ge \tfrac{\sqrt2}{2}\ (|e_\psi| \le \pi/4)",
    correct=_eq17_correct,
    erratum=(
        "(17): L̇₂ ≤ −(√2/2) d u_max tanh[K₁ d p(e_ψ)] needs cos e_ψ ≥ √2/2 (|e_ψ| ≤ π/4); it fails for larger |e_ψ|."
    ),
)
def _eq17(ctx):
    derived, printed, bound = _L2_parts()
    return checkers.combine(
        {
            "L2dot as printed": ident2(printed, derived, positioning_domain(), "eq17_identity"),
            "L2dot <= -(sqrt2/2) d u_max tanh": ineq(derived - bound, positioning_domain(), "eq17_bound"),
        }
    )


@claim(
    id="thm1",
    equation="Theorem 1",
    kind="stability",
    statement="with (9) under (11), system (12) is globally asymptotically stable: x → x_p, y → y_p",
    assumptions="Fig. 6 gains (satisfy (11) with ω_max = 1 rad/s) on systematic starts; and a sampled family "
    "searched in the batch engine: gains inside (11), starts 0.02-20 m at any bearing and heading, z0 "
    "(wheelbot_cas.verify.search, family and size in the evidence)",
    erratum="Theorem 1: a run does not converge to the target.",
)
def _thm1(ctx):
    runs = [ctx.sim(s) for s in thm1_scenarios()]
    r = checkers.check_runs([run_outcome(x) for x in runs])
    r.evidence["t_reach_max"] = checkers.num(max(x.metrics["t_reach"] or 0 for x in runs))
    return checkers.combine({"hand-picked runs": r, "search": ctx.search("theorem1")})


@claim(
    id="eq11_omega_bound",
    equation="(11)",
    kind="inequality",
    statement="|ω| ≤ K_p + √K_i·π along closed-loop trajectories of (9)",
    assumptions="z(0) = 0 (the integrator starts empty), gains satisfying (11) in the box of eq16, while d stays in"
    " eq16's range; the runs of thm1 as a direct check",
    erratum="(11): |ω| exceeds K_p + √K_i π along a closed-loop run.",
)
def _eq11_omega(ctx):
    runs = [ctx.sim(s) for s in thm1_scenarios()]
    samples = {r.scenario.name: r.trajectory.omega for r in runs}
    bounds = {r.scenario.name: r.scenario.gains["Kp"] + math.sqrt(r.scenario.gains["Ki"]) * math.pi for r in runs}
    direct = checkers.check_bound_along(samples, bounds)
    # L₁ non-increasing (eq16) keeps K_i z² ≤ π² from z(0) = 0; on that set |ω| ≤ K_p + √K_i π (two rewrites)
    omega = positioning_law()[1]
    B = S["Kp"] + ca.sqrt(S["Ki"]) * PI
    e, s = S["e_psi"], S["s"]
    dom = omega_set_domain(EQ16_D, EQ16_T)
    lemmas = [
        decompose.Lemma(
            "eq16",
            "L̇₁ ≤ −W ≤ 0 on (16)'s domain (both parts of eq16)",
            checkers.Result(ctx.result("eq16").verdict, {"by": "the claim eq16 (its evidence is in its own record)"}),
            ("eq16",),
        ),
        decompose.fact(
            "e_psi in [-pi, pi]",
            "the graph's e_ψ = atan2(sin, cos) lies in [−π, π]",
            "definition: atan2 returns values in [−π, π] (C99 7.12.4.4; CasADi's atan2 is C's)",
        ),
        decompose.fact(
            "L1 non-increasing",
            "along a trajectory of (12) that stays in (16)'s domain, L₁(t) ≤ L₁(0)",
            "L₁ = e_ψ²/2 + K_i z²/2 is continuous (e_ψ² is, across the wrap of e_ψ at ±π) and L̇₁ ≤ 0 where it is"
            " differentiable (mean value theorem)",
            ("eq16",),
        ),
        decompose.fact(
            "K_i z^2 <= pi^2",
            "from z(0) = 0: K_i z(t)² ≤ 2 L₁(t) ≤ 2 L₁(0) = e_ψ(0)² ≤ π²",
            "arithmetic on the two lemmas it uses",
            ("L1 non-increasing", "e_psi in [-pi, pi]"),
        ),
    ]
    for sign, tag in ((1, "omega"), (-1, "-omega")):
        rewrite = S["Kp"] * (sign * ca.sin(e) - 1) + ca.sqrt(S["Ki"]) * PI * (sign * s - 1)
        r = decompose.factor_bound(
            g_fn(sign * omega - B, f"eq11_{'pos' if sign > 0 else 'neg'}"),
            [
                factor(
                    f"Kp({'' if sign > 0 else '-'}sin e - 1) + sqrt(Ki) pi ({'' if sign > 0 else '-'}s - 1)",
                    rewrite,
                    -1,
                )
            ],
            dom,
            conclusion=f"{tag} ≤ K_p + √K_i π where K_i z² ≤ π²",
            inequality_options=LEMMA_SAMPLING,
        )
        lemmas.append(
            decompose.Lemma(
                f"{tag} <= Kp + sqrt(Ki) pi",
                f"{tag} ≤ K_p + √K_i π on the states with K_i z² ≤ π²",
                r,
                ("K_i z^2 <= pi^2",),
            )
        )
    return decompose.chain(
        f"|ω(t)| ≤ K_p + √K_i π along every trajectory of (12) under (11) (gains in eq16's box, target in"
        f" [−1, 1]²) from z(0) = 0, while d ∈ [{EQ16_D[0]:g}, {EQ16_D[1]:g}]",
        lemmas,
        direct,
        rule="the state stays where K_i z² ≤ π² (L₁ non-increasing, eq16), and there |ω| ≤ K_p + √K_i π",
    )
