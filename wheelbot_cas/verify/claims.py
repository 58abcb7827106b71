"""The paper's printed formulas and claims, one record each, on the graph's symbols.

Every printed formula is transcribed here **as printed** in ``shared/paper/EQUATIONS.md``
(errors included; where the extraction is ambiguous the reading of EQUATIONS.md is
used) as a CasADi expression on the same SX symbols as the graph of :mod:`model`,
:mod:`fields` and :mod:`laws`. Its derived counterpart comes from the graph by
automatic differentiation or substitution; the two are compared by a checker of
:mod:`checkers`. A correction, where the print is wrong, is also a CasADi expression
and is checked by the same checker.

Claim ids follow issue 3 (``eq5``, ``eq10``, …); extra ids are marked "extra".
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.config.scenario import Sim, load_scenario
from wheelbot_cas.graph import fields, laws, model
from wheelbot_cas.sim.result import max_rate, time_to_fraction_of_u_max, total_variation
from wheelbot_cas.verify import checkers

PI = ca.pi
KINDS = ("identity", "inequality", "smoothness", "stability", "figure")

# ---------------------------------------------------------------------------
# symbols shared by every claim (the paper's names)
_NAMES = ("x y psi x_p y_p u omega z d e_psi K1 Kp Ki u_max x_i y_i beta delta chi chi_a chi_b delta0 Ks mu").split()
S = {n: ca.SX.sym(n) for n in _NAMES}

#: Table 1 of the paper (Figs. 9-13), obstacle of Fig. 10 at (4, 4), target at the origin.
TABLE1 = {"beta": 100.0, "delta": 1.0, "chi_a": 2.0, "chi_b": 1.0, "K1": 0.1, "u_max": 0.2, "Ks": 1.0}
TABLE1_N = 1
OBSTACLE = (4.0, 4.0)
#: ω_max of the bundled Table-1 scenarios (the paper gives none; (25) needs K1 u_max ≤ ω_max)
OMEGA_MAX = 1.0
#: Fig. 6 gains
FIG6 = {"K1": 4.0, "Kp": 0.75, "Ki": 0.00007, "u_max": 0.05}


def fn(name: str, exprs, order=None) -> ca.Function:
    """A Function of the pool symbols that ``exprs`` depends on (scalar inputs, one output)."""
    e = ca.vertcat(*exprs) if isinstance(exprs, list | tuple) else exprs
    used = {s.name() for s in ca.symvar(e)}
    names = [n for n in (order or _NAMES) if n in used]
    unknown = used - set(_NAMES)
    if unknown:
        raise ValueError(f"{name}: symbols outside the pool: {sorted(unknown)}")
    return ca.Function(name, [S[n] for n in names], [e], names, ["out"])


# ---------------------------------------------------------------------------
# the graph, on the pool symbols
def _q():
    return ca.vertcat(S["x"], S["y"], S["psi"])


def _qdot(u=None, omega=None):
    return model.unicycle()(_q(), ca.vertcat(S["u"] if u is None else u, S["omega"] if omega is None else omega))


def _ddt(expr, u=None, omega=None):
    """Time derivative of ``expr(q)`` along the unicycle (1): ∂expr/∂q · q̇ (AD)."""
    return ca.jtimes(expr, _q(), _qdot(u, omega))


def _polar():
    return model.polar_coordinates()(_q(), ca.vertcat(S["x_p"], S["y_p"]))


def _positioning_law():
    g = {k: S[k] for k in ("K1", "Kp", "Ki", "u_max")}
    return laws.positioning()(_q(), S["z"], ca.vertcat(S["x_p"], S["y_p"]), g["K1"], g["Kp"], g["Ki"], g["u_max"])


def _obstacle():
    return ca.vertcat(S["x_i"], S["y_i"])


def _chi():
    """χᵢ, the distance to the obstacle (its definition)."""
    return ca.sqrt((S["x"] - S["x_i"]) ** 2 + (S["y"] - S["y_i"]) ** 2)


@cache
def avoidance_outputs(n: int):
    """Outputs (u, ω, V, ∇V, ψ_s, e_ψs) of the law (22)-(24) on the BLF (21), target at the origin."""
    law = laws.avoidance(n, 1)
    return law(
        _q(),
        ca.DM([0, 0]),
        _obstacle(),
        S["beta"],
        S["delta"],
        S["chi_a"],
        S["chi_b"],
        S["K1"],
        S["Ks"],
        S["u_max"],
    )


def _V(n):
    return fields.blf(n, 1)(_q()[:2], ca.DM([0, 0]), _obstacle(), S["beta"], S["delta"], S["chi_a"], S["chi_b"])


def h_sym(n, chi=None):
    return fields.switch_h(n)(S["chi"] if chi is None else chi, S["chi_a"], S["chi_b"])


def dh_sym(n, chi=None):
    """dh/dχ by AD of the graph's h (19); at ``chi`` (default the symbol χ)."""
    c = S["chi"]
    d = ca.jacobian(h_sym(n, c), c)
    return d if chi is None else ca.substitute(d, c, chi)


def d2h_sym(n, chi=None):
    c = S["chi"]
    d = ca.jacobian(ca.jacobian(h_sym(n, c), c), c)
    return d if chi is None else ca.substitute(d, c, chi)


# ---------------------------------------------------------------------------
# printed formulas, as printed
def p_printed(x):
    """(10) p(x) = (π² − x²)/π² (the graph's p is this transcription)."""
    return laws.p_function()(x)


def _band(chi, expr):
    """The print's "for χ_b ≤ |χ| ≤ χ_a (0 otherwise)"."""
    a = ca.fabs(chi)
    return ca.if_else(ca.logic_and(a >= S["chi_b"], a <= S["chi_a"]), expr, 0)


def _varpi_sigma(chi, n):
    varpi = PI / 2 * (chi**2 - S["chi_b"] ** 2) / (S["chi_a"] ** 2 - S["chi_b"] ** 2)
    vs = PI / 2 * ca.sin(varpi) ** n
    return varpi, vs


def lambda_printed(n, chi=None):
    """Printed dh/dχ = λ (below (20))."""
    chi = S["chi"] if chi is None else chi
    w, s = _varpi_sigma(chi, n)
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
    return _band(chi, lam)


def d2h_printed(n, chi=None):
    """Printed d²h/dχ² = −(Θ₁ + Θ₂ + Θ₃) (reading: no overall factor)."""
    chi = S["chi"] if chi is None else chi
    w, s = _varpi_sigma(chi, n)
    rho = PI * chi**2 / (S["chi_b"] ** 2 - S["chi_a"] ** 2)
    t1 = (n - 1) * rho * ca.cos(w) ** 2 * (ca.cos(s) * ca.sin(s) - ca.sin(s) ** 2 * ca.sin(w) ** n)
    t2 = ca.sin(w) * ca.cos(s) * ca.sin(s) * (ca.cos(w) - (n - 1) * ca.sin(w) * rho)
    t3 = n * PI / 2 * ca.cos(s) ** 2 * ca.sin(w) ** n * ca.cos(w) ** 2 * rho
    return _band(chi, -(t1 + t2 + t3))


def d2h_corrected(n, chi=None):
    """Corrected d²h/dχ² in the band (chain rule, written out; checked against AD).

    h = cosⁿς, ς = (π/2) sinⁿϖ, ϖ' = πγχ, γ = 1/(χ_a² − χ_b²):
    ς' = (π/2) n sinⁿ⁻¹ϖ cos ϖ ϖ',  ς'' = (π/2) n [((n−1) sinⁿ⁻²ϖ cos²ϖ − sinⁿϖ) ϖ'² + sinⁿ⁻¹ϖ cos ϖ πγ],
    h'' = n [(n−1) cosⁿ⁻²ς sin²ς − cosⁿς] ς'² − n cosⁿ⁻¹ς sin ς ς''.
    """
    chi = S["chi"] if chi is None else chi
    w, s = _varpi_sigma(chi, n)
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
    return _band(chi, h2)


def _sigma():
    return ((S["x"] - S["x_i"]) ** 2 + (S["y"] - S["y_i"]) ** 2) / S["delta"]


def _varrho():
    return (S["x"] - S["x_i"]) * ca.cos(S["psi"]) + (S["y"] - S["y_i"]) * ca.sin(S["psi"])


def delta_s_printed(n):
    """Δ_s = (dh/dχᵢ)(1/χᵢ), with the printed λ."""
    chi = _chi()
    return lambda_printed(n, chi) / chi


def xs_ys_printed(n, sign=-1):
    """(23) x_s = x + Σ β e^{−σ}(−2h/δ − Δ_s)(x − xᵢ) (``sign=+1``: the corrected +Δ_s)."""
    k = S["beta"] * ca.exp(-_sigma()) * (-2 * h_sym(n, _chi()) / S["delta"] + sign * delta_s_printed(n))
    return [S["x"] + k * (S["x"] - S["x_i"]), S["y"] + k * (S["y"] - S["y_i"])]


def hdot_printed(n, sign=-1):
    """(26) ḣ = −Δ_s [(x − xᵢ) u cos ψ + (y − yᵢ) u sin ψ] (``sign=+1``: corrected)."""
    c, s = ca.cos(S["psi"]), ca.sin(S["psi"])
    return sign * delta_s_printed(n) * ((S["x"] - S["x_i"]) * S["u"] * c + (S["y"] - S["y_i"]) * S["u"] * s)


def vdot_printed(n, hdot):
    """(26), first line, with a given ḣ."""
    c, s = ca.cos(S["psi"]), ca.sin(S["psi"])
    u = S["u"]
    inner = -(2 * h_sym(n, _chi()) / S["delta"]) * ((S["x"] - S["x_i"]) * u * c + (S["y"] - S["y_i"]) * u * s) + hdot
    return S["x"] * u * c + S["y"] * u * s + S["beta"] * ca.exp(-_sigma()) * inner


def delta_s_dot_printed(n, hdot=None):
    """Printed Δṡ of (29) (A, B, C, D, γ as printed; ḣ the print's (26) unless given)."""
    chi = _chi()
    w, s = _varpi_sigma(chi, n)
    gamma = 1 / (S["chi_a"] ** 2 - S["chi_b"] ** 2)
    chidot = S["u"] * _varrho() / chi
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
    return _band(chi, -(PI**2 / 2) * n**2 * bracket * chidot) - hd / chi**2


def delta_s_dot_corrected(n):
    """Corrected Δṡ = (d²h/dχ² − Δ_s) χ̇/χ, χ̇ = uϱ/χ, with the corrected d²h/dχ²."""
    chi = _chi()
    chidot = S["u"] * _varrho() / chi
    return (d2h_corrected(n, chi) - delta_s_printed(n)) * chidot / chi


def xs1_ys1_printed(n, sign=-1, dsdot=None):
    """(29) x_s1, y_s1 as printed (reading: 4ϱ/δᵢ); ``sign=+1`` flips Δ_s and Δṡ (the correction)."""
    h = h_sym(n, _chi())
    ds = delta_s_printed(n)
    dsd = delta_s_dot_printed(n) if dsdot is None else dsdot
    rho = _varrho()
    d = S["delta"]
    k = S["beta"] * ca.exp(-_sigma())
    lead = (4 * rho / d) * (h / d - sign * ds) + sign * dsd / S["u"]
    tail = 2 * h / d - sign * ds
    c, s = ca.cos(S["psi"]), ca.sin(S["psi"])
    return [c + k * (lead * (S["x"] - S["x_i"]) - tail * c), s + k * (lead * (S["y"] - S["y_i"]) - tail * s)]


# ---------------------------------------------------------------------------
# domains
def _positioning_inputs(v):
    """Robot at distance d and bearing θ from the target, heading error e_ψ."""
    xp, yp = v.get("x_p", 0.3), v.get("y_p", -0.2)
    x = xp + v["d"] * ca.cos(v["theta"])
    y = yp + v["d"] * ca.sin(v["theta"])
    alpha = v["theta"] + PI
    out = dict(v)
    out.update(x=x, y=y, psi=alpha - v["e_psi"], x_p=xp, y_p=yp)
    if "t" in v:  # Kp = K1 u_max (1 + t): the constraint (11) 0 < u_max K1 < Kp
        out["Kp"] = v["K1"] * v["u_max"] * (1 + v["t"])
    return out


def positioning_domain(name="polar", e=(-math.pi, math.pi), d=(0.05, 3.0), gains="box", description=""):
    box = [
        ("d", *d),
        ("theta", -math.pi, math.pi),
        ("e_psi", *e),
        ("x_p", -1.0, 1.0),
        ("y_p", -1.0, 1.0),
        ("u", -1.0, 1.0),
        ("omega", -2.0, 2.0),
        ("z", -50.0, 50.0),
    ]
    if gains == "box":
        box += [("K1", 0.1, 10.0), ("Kp", 0.1, 5.0), ("Ki", 1e-5, 1.0), ("u_max", 0.01, 1.0)]
        gtext = "gains in the box K1 ∈ [0.1, 10], Kp ∈ [0.1, 5], Ki ∈ [1e-5, 1], u_max ∈ [0.01, 1]"
    elif gains == "eq11":
        box += [("K1", 0.1, 10.0), ("t", 0.01, 2.0), ("Ki", 1e-5, 1.0), ("u_max", 0.01, 1.0)]
        gtext = (
            "gains satisfying (11): Kp = K1 u_max (1 + t), t ∈ [0.01, 2], K1 ∈ [0.1, 10], Ki ∈ [1e-5, 1], u_max ∈"
            " [0.01, 1]"
        )
    else:
        box += [(k, v, v) for k, v in FIG6.items()]
        gtext = "Fig. 6 gains K1 = 4, Kp = 0.75, Ki = 7e-5, u_max = 0.05"
    text = (
        f"robot at distance d ∈ [{d[0]:g}, {d[1]:g}] and any bearing θ from the target (x_p, y_p) ∈ [−1, 1]², "
        f"heading error e_ψ ∈ [{e[0]:.4g}, {e[1]:.4g}], u ∈ [−1, 1], ω ∈ [−2, 2], z ∈ [−50, 50]; {gtext}. "
        f"Excluded: d < {d[0]:g} (d = 0 is singular: u/d and α)."
    )
    return checkers.Domain(name, tuple(box), _positioning_inputs, (description + " " + text).strip())


def _obstacle_inputs(v):
    """Robot at distance χ and angle θ from the obstacle; Table-1 parameters unless in the box."""
    xi, yi = OBSTACLE
    out = {**TABLE1, "x_i": xi, "y_i": yi, **v}
    out["x"] = xi + v["chi"] * ca.cos(v["theta"])
    out["y"] = yi + v["chi"] * ca.sin(v["theta"])
    if "e_psi" in v:  # heading from the error of (28): ψ = ψ_s − e_ψs
        psi_s = avoidance_outputs(TABLE1_N)[4]
        f = fn("psi_s_tmp", psi_s)
        args = [out[f.name_in(i)] for i in range(f.n_in())]
        out["psi"] = f(*args) - v["e_psi"]
    return out


REGIONS = {
    "inner": (0.05, 1.0 - 1e-9, "inside χ_b (h = 1)"),
    "band": (1.0 + 1e-9, 2.0 - 1e-9, "the switching band χ_b < χ < χ_a"),
    "outer": (2.0 + 1e-9, 4.0, "outside χ_a (h = 0)"),
    "all": (0.05, 4.0, "inside, across and outside the band"),
}


def obstacle_domain(region="all", extra=(), e=None, u=(-0.2, -0.01)):
    lo, hi, words = REGIONS[region]
    box = [("chi", lo, hi), ("theta", -math.pi, math.pi)]
    if e is None:
        box.append(("psi", -math.pi, math.pi))
    else:
        box.append(("e_psi", *e))
    box += [("u", *u), ("omega", -1.0, 1.0), *extra]
    text = (
        f"robot at distance χ ∈ [{lo:.10g}, {hi:.10g}] ({words}) and any angle from the obstacle at (4, 4), "
        + ("any heading ψ" if e is None else f"heading with e_ψs ∈ [{e[0]:.4g}, {e[1]:.4g}]")
        + f", u ∈ [{u[0]:g}, {u[1]:g}] (the law's sign, u ≠ 0 for Δṡ/u), ω ∈ [−1, 1]; Table 1 "
        "(β = 100, δ = 1, χ_a = 2, χ_b = 1, K1 = 0.1, u_max = 0.2, K_s = 1), n = 1, target at the origin. "
        "Excluded: χ < 0.05 (χ = 0 is singular for Δ_s = (dh/dχ)/χ); the breakpoints are inset by 1e-9 in "
        "the region boxes."
    )
    return checkers.Domain(f"obstacle-{region}", tuple(box), _obstacle_inputs, text)


def _switch_inputs(v):
    out = dict(v)
    out["chi_a"] = v["chi_b"] + v["w"]
    out["chi"] = v["chi_b"] + v["s"] * v["w"]
    return out


def switch_domain(s=(-0.5, 1.5), name="switch"):
    box = (("chi_b", 0.5, 1.5), ("w", 0.25, 2.0), ("s", *s))
    text = f"χ = χ_b + s(χ_a − χ_b), s ∈ [{s[0]:.10g}, {s[1]:.10g}], χ_b ∈ [0.5, 1.5], χ_a − χ_b ∈ [0.25, 2]" + (
        " (inside, across and outside the band)" if s[0] < 0 else " (the band's interior; h'' jumps at the breakpoints)"
    )
    return checkers.Domain(name, box, _switch_inputs, text)


# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Formula:
    """A formula to print in the derivation sheet: a Function and a point that picks its branch."""

    label: str
    function: ca.Function
    reference: dict | None = None


@dataclass(frozen=True)
class Claim:
    """One printed formula or claim of the paper.

    ``run(ctx)`` calls the checkers and returns a :class:`checkers.Result`;
    ``correct(ctx)`` (refuted formulas) checks the corrected form with the same checker.
    """

    id: str
    equation: str
    kind: str
    statement: str
    run: Callable
    printed: tuple = ()
    derived: tuple = ()
    correction: str | None = None
    correct: Callable | None = None
    corrected: tuple = ()
    assumptions: str = ""
    extra: bool = False

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"{self.id}: kind must be one of {KINDS}, got {self.kind!r}")


BAND_REF = {"chi": 1.5, "chi_a": 2.0, "chi_b": 1.0, "x": 4.0 + 1.5 * 0.6, "y": 4.0 + 1.5 * 0.8, "x_i": 4.0, "y_i": 4.0}


def _ident(lhs, rhs, domain, name, **kw):
    return checkers.check_identity(fn(f"{name}_lhs", lhs), fn(f"{name}_rhs", rhs), domain, **kw)


def _ident2(lhs, rhs, domain, name, **kw):
    """Identity of two expressions that may use different symbols (both get all inputs)."""
    e_l = ca.vertcat(*lhs) if isinstance(lhs, list) else lhs
    e_r = ca.vertcat(*rhs) if isinstance(rhs, list) else rhs
    used = {s.name() for s in ca.symvar(ca.vertcat(e_l, e_r))}
    names = [n for n in _NAMES if n in used]
    fl = ca.Function(f"{name}_lhs", [S[n] for n in names], [e_l], names, ["out"])
    fr = ca.Function(f"{name}_rhs", [S[n] for n in names], [e_r], names, ["out"])
    return checkers.check_identity(fl, fr, domain, **kw)


def _ineq(g, domain, name, **kw):
    used = {s.name() for s in ca.symvar(g)}
    names = [n for n in _NAMES if n in used]
    f = ca.Function(name, [S[n] for n in names], [g], names, ["g"])
    return checkers.check_inequality(f, domain, **kw)


# ---------------------------------------------------------------------------
# the positioning part (Sec. 3.1)
def _eq5(ctx):
    d, _, e = _polar()
    derived = [_ddt(d), _ddt(e)]
    printed = [-S["u"] * ca.cos(e), S["u"] / d * ca.sin(e) - S["omega"]]
    return _ident2(printed, derived, positioning_domain(gains="fig6"), "eq5")


def _angles_domain(description):
    """The robot in [−1, 1]², unwrapped heading ψ ∈ [−2π, 2π], target at the origin (for (4))."""
    box = (("x", -1.0, 1.0), ("y", -1.0, 1.0), ("psi", -2 * math.pi, 2 * math.pi), ("x_p", 0.0, 0.0), ("y_p", 0.0, 0.0))
    return checkers.Domain("angles", box, lambda v: v, description)


def _eq4(ctx):
    _, alpha, _ = _polar()
    e_printed = alpha - S["psi"]
    dom = _angles_domain(
        "robot anywhere in [−1, 1]² (d > 0 almost surely), heading ψ ∈ [−2π, 2π] (headings are not wrapped),"
        " target at the origin"
    )
    return checkers.combine(
        {
            "e_psi <= pi": _ineq(e_printed - PI, dom, "eq4_upper"),
            "e_psi >= -pi": _ineq(-PI - e_printed, dom, "eq4_lower"),
        }
    )


def _eq4_correct(ctx):
    _, alpha, _ = _polar()
    e = model.wrap(alpha - S["psi"])
    dom = _angles_domain("as for the print")
    return checkers.combine({"upper": _ineq(e - PI, dom, "eq4c_upper"), "lower": _ineq(-PI - e, dom, "eq4c_lower")})


def _eq10(ctx):
    p = p_printed(S["e_psi"])
    dom = checkers.Domain("e", (("e_psi", -math.pi, math.pi),), lambda v: v, "e ∈ [−π, π]")
    return checkers.combine({"p >= 0": _ineq(-p, dom, "eq10_lower"), "p <= 1": _ineq(p - 1, dom, "eq10_upper")})


def _eq13_15(ctx):
    d, _, e = _polar()
    u, omega, zdot = _positioning_law()
    derived = [_ddt(d, u, omega), _ddt(e, u, omega), zdot]
    um, K1, Kp, Ki, z = S["u_max"], S["K1"], S["Kp"], S["Ki"], S["z"]
    t = ca.tanh(K1 * d * p_printed(e))
    printed = [-um * t * ca.cos(e), (um * t / d) * ca.sin(e) - Kp * ca.sin(e) - Ki * z, e]
    return _ident2(printed, derived, positioning_domain(), "eq13_15")


def _L1dot_parts():
    d, _, e = _polar()
    u, omega, zdot = _positioning_law()
    L1 = e**2 / 2 + S["Ki"] * S["z"] ** 2 / 2
    state = ca.vertcat(_q(), S["z"])
    rate = ca.vertcat(_qdot(u, omega), zdot)
    derived = ca.jtimes(L1, state, rate)
    um, K1, Kp = S["u_max"], S["K1"], S["Kp"]
    printed = e * (um * ca.tanh(K1 * d * p_printed(e)) / d - Kp) * ca.sin(e)
    bound = e * (um * K1 * p_printed(e) - Kp) * ca.sin(e)
    return derived, printed, bound


def _eq_L1dot(ctx):
    derived, printed, _ = _L1dot_parts()
    return _ident2(printed, derived, positioning_domain(), "eq_L1dot")


def _eq16(ctx):
    derived, _, bound = _L1dot_parts()
    dom = positioning_domain(gains="eq11", d=(0.01, 5.0))
    return checkers.combine(
        {
            "L1dot <= -W": _ineq(derived - bound, dom, "eq16_bound"),
            "W >= 0 under (11)": _ineq(bound, dom, "eq16_W"),
        }
    )


def _L2_parts():
    d, _, e = _polar()
    u, omega, _ = _positioning_law()
    derived = _ddt(d**2 / 2, u, omega)
    um, K1 = S["u_max"], S["K1"]
    t = ca.tanh(K1 * d * p_printed(e))
    printed = -d * um * t * ca.cos(e)
    bound = -(ca.sqrt(2) / 2) * d * um * t
    return derived, printed, bound


def _eq17(ctx):
    derived, printed, bound = _L2_parts()
    return checkers.combine(
        {
            "L2dot as printed": _ident2(printed, derived, positioning_domain(), "eq17_identity"),
            "L2dot <= -(sqrt2/2) d u_max tanh": _ineq(derived - bound, positioning_domain(), "eq17_bound"),
        }
    )


def _eq17_correct(ctx):
    derived, _, bound = _L2_parts()
    dom = positioning_domain("polar-quarter", e=(-math.pi / 4, math.pi / 4))
    return _ineq(derived - bound, dom, "eq17_corrected")


# ---------------------------------------------------------------------------
# simulations
def _with(scenario, name, start, t_final=None, dt=None, tol=None, **changes):
    sim = scenario.sim
    sim = Sim(t_final or sim.t_final, dt or sim.dt, tol or sim.tol)
    return dataclasses.replace(scenario, name=name, start=tuple(float(s) for s in start), sim=sim, **changes)


def thm1_scenarios():
    """Fig. 6's five starts plus a grid in (d, e_ψ(0)): the law is invariant under rotations about the target."""
    base = load_scenario("fig06-start1")
    out = [load_scenario(f"fig06-start{k}") for k in range(1, 6)]
    for d0 in (0.05, 0.4, 1.5, 5.0):
        for e0 in (0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, 0.99 * math.pi, math.pi):
            # robot at (-d0, 0): the target is at bearing α = 0, so ψ = α − e_ψ = −e_ψ
            t_final = round(2 * d0 / base.robot.u_max + 300.0)
            out.append(_with(base, f"thm1-d{d0:g}-e{e0 / math.pi:.3g}pi", (-d0, 0.0, -e0), t_final=t_final, dt=0.02))
    return out


def thm2_scenarios():
    """Systematic starts for Theorem 2 (Table 1, obstacle at (4, 4), and Fig. 12's two obstacles)."""
    base = load_scenario("fig10-avoidance")
    out = [base]
    ox, oy = OBSTACLE
    for k in range(8):  # a ring of radius 10 about the target, off the obstacle's diagonal
        a = 2 * math.pi * k / 8 + math.pi / 8
        x0, y0 = 10 * math.cos(a), 10 * math.sin(a)
        out.append(_with(base, f"thm2-ring{k}", (x0, y0, math.atan2(y0, x0)), t_final=300.0, dt=0.02))
    # symmetric: start, obstacle and target on one line, heading along it
    out.append(_with(base, "thm2-symmetric", (10.0, 10.0, math.pi / 4), t_final=300.0, dt=0.02))
    out.append(_with(base, "thm2-symmetric-far", (7.0, 7.0, math.pi / 4), t_final=300.0, dt=0.02))
    # starts inside the band, moving towards the obstacle (u <= 0: the robot drives backwards)
    for k in range(6):
        a = 2 * math.pi * k / 6
        x0, y0 = ox + 1.2 * math.cos(a), oy + 1.2 * math.sin(a)
        out.append(_with(base, f"thm2-band{k}", (x0, y0, a), t_final=300.0, dt=0.02))
    two = load_scenario("fig12-two-obstacles")
    out.append(two)
    for k, st in enumerate([(11.0, 11.0, 5 * math.pi / 4), (5.5, 5.5, math.pi / 4), (9.0, 4.0, 0.0)]):
        out.append(_with(two, f"thm2-two{k}", st, t_final=300.0, dt=0.02))
    return out


def _outcome(res):
    from wheelbot_cas.sim.integrator import closed_loop
    from wheelbot_cas.sim.problem import build_problem

    tr, m = res.trajectory, res.metrics
    problem = build_problem(res.scenario)
    x_last = np.concatenate([[tr.x[-1], tr.y[-1], tr.psi[-1]], tr.z[:, -1]])
    speed = float(np.linalg.norm(np.array(closed_loop(problem.law)(x_last, problem.param_vector())).ravel()))
    stalled = speed < 1e-6 and not m["reached"]
    details = {
        "start": [checkers.num(s, 8) for s in res.scenario.start],
        "final": [checkers.num(tr.x[-1], 6), checkers.num(tr.y[-1], 6)],
        "t_final": checkers.num(tr.t[-1]),
        "final_speed": checkers.num(speed, 3),
    }
    return checkers.RunOutcome(
        res.scenario.name, m["reached"], stalled, m["min_clearance"], m["final_distance"], details
    )


def _thm1(ctx):
    runs = [ctx.sim(s) for s in thm1_scenarios()]
    r = checkers.check_runs([_outcome(x) for x in runs])
    r.evidence["t_reach_max"] = checkers.num(max(x.metrics["t_reach"] or 0 for x in runs))
    return r


def _eq11_omega(ctx):
    runs = [ctx.sim(s) for s in thm1_scenarios()]
    samples = {r.scenario.name: r.trajectory.omega for r in runs}
    bounds = {r.scenario.name: r.scenario.gains["Kp"] + math.sqrt(r.scenario.gains["Ki"]) * math.pi for r in runs}
    return checkers.check_bound_along(samples, bounds)


def _thm2_runs(ctx):
    return [ctx.sim(s) for s in thm2_scenarios()]


def _thm2_convergence(ctx):
    runs = _thm2_runs(ctx)
    r = checkers.check_runs([_outcome(x) for x in runs])
    return r


def _thm2_collision(ctx):
    runs = _thm2_runs(ctx)
    return checkers.check_runs([_outcome(x) for x in runs], clearance=TABLE1["chi_b"], need_reach=False)


# ---------------------------------------------------------------------------
# the switch h (19) and its derivatives
def _dh_lambda(ctx):
    res = {}
    for n in (1, 2, 3):
        res[f"n={n}"] = _ident(lambda_printed(n), dh_sym(n), switch_domain(), f"dh_lambda_n{n}")
    return checkers.combine(res)


BAND_INTERIOR = (1e-6, 1 - 1e-6)


def _d2h_claim(ctx):
    return checkers.combine(
        {
            f"n={n}": _ident(d2h_printed(n), d2h_sym(n), switch_domain(BAND_INTERIOR, "band"), f"d2h_n{n}")
            for n in (1, 2, 3)
        }
    )


def _d2h_correct(ctx):
    return checkers.combine(
        {
            f"n={n}": _ident(d2h_corrected(n), d2h_sym(n), switch_domain(BAND_INTERIOR, "band"), f"d2hc_n{n}")
            for n in (1, 2, 3)
        }
    )


def _h_smooth(ctx):
    params = {"chi_a": TABLE1["chi_a"], "chi_b": TABLE1["chi_b"]}
    per_n = {}
    for n in (1, 2, 3):
        per_n[n] = checkers.check_smoothness(fields.switch_h(n), "chi", [1.0, 2.0], params, 2)
    r = per_n[TABLE1_N]
    ev = {"verdict_for": f"n = {TABLE1_N} (Table 1)"}
    for n, x in per_n.items():
        ev[f"n={n}"] = {
            "verdict": x.verdict,
            "order_found": x.evidence["order_found"],
            "breakpoints": [
                {"chi": b["breakpoint"], "continuous_derivatives": b["continuous_derivatives"]}
                for b in x.evidence["breakpoints"]
            ],
        }
        if "counterexample" in x.evidence:
            ev[f"n={n}"]["first_jump"] = x.evidence["counterexample"]
    return checkers.Result(r.verdict, ev)


def _h_smooth_correct(ctx):
    params = {"chi_a": TABLE1["chi_a"], "chi_b": TABLE1["chi_b"]}
    return checkers.combine(
        {f"n={n}": checkers.check_smoothness(fields.switch_h(n), "chi", [1.0, 2.0], params, 2) for n in (2, 3)}
    )


def _fig5_order(ctx):
    params = {"chi_a": 2.0, "chi_b": 1.0}
    vals = {}
    d2 = {n: fn(f"d2h{n}", d2h_sym(n)) for n in (1, 2, 3)}
    for n in (1, 2, 3):
        f = fields.switch_h(n)
        at_b = checkers.one_sided_derivatives(f, "chi", 1.0, params, 2, +1)[2]
        at_a = checkers.one_sided_derivatives(f, "chi", 2.0, params, 2, -1)[2]
        vals[f"|h''(chi_b+)| n={n}"] = abs(float(at_b))
        vals[f"|h''(chi_a-)| n={n}"] = abs(float(at_a))
        vals[f"|h''(chi_b+0.05)| n={n}"] = abs(float(d2[n](1.05, 2.0, 1.0)))
        vals[f"|h''(chi_a-0.05)| n={n}"] = abs(float(d2[n](1.95, 2.0, 1.0)))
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


# ---------------------------------------------------------------------------
# the Khatib force (7)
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
        ("theta", -math.pi, math.pi),
        ("delta0", 1.0, 5.0),
        ("beta", 1.0, 100.0),
        ("x_i", -2.0, 2.0),
        ("y_i", -2.0, 2.0),
    )
    return checkers.Domain(
        "khatib",
        box,
        inputs,
        "robot at χ = s δ₀, s ∈ [0.05, 0.95] (inside the influence distance, where the force is nonzero), any "
        "angle; δ₀ ∈ [1, 5], β ∈ [1, 100], obstacle in [−2, 2]². Excluded: χ = 0 (singular).",
    )


def _khatib_force():
    U = fields.apf_potential(1)(_q()[:2], ca.vertcat(S["x_p"], S["y_p"]), S["mu"], _obstacle(), S["beta"], S["delta0"])
    return -ca.gradient(U, _q()[:2])


def _eq7_printed(sign=None):
    chi = _chi()
    dchi = ca.vertcat((S["x"] - S["x_i"]) / chi, (S["y"] - S["y_i"]) / chi)
    b, d0 = S["beta"], S["delta0"]
    if sign is None:
        coef = b * 1 / (2 * (chi - d0) * chi**2)
    else:
        coef = b * (1 / chi - 1 / d0) / chi**2
    return [coef * dchi[0], coef * dchi[1]]


def _eq7(ctx):
    return _ident2(_eq7_printed(), [_khatib_force()[0], _khatib_force()[1]], _khatib_domain(), "eq7")


def _eq7_correct(ctx):
    return _ident2(_eq7_printed(True), [_khatib_force()[0], _khatib_force()[1]], _khatib_domain(), "eq7c")


def _eq6(ctx):
    q2, qg = _q()[:2], ca.vertcat(S["x_p"], S["y_p"])
    phi = fields.attractive()(q2, qg, S["mu"])
    force = -ca.gradient(phi, q2)
    printed = -S["mu"] * ca.norm_2(q2 - qg)
    dom = checkers.Domain(
        "attractive",
        (("x", -3.0, 3.0), ("y", -3.0, 3.0), ("x_p", -1.0, 1.0), ("y_p", -1.0, 1.0), ("mu", 0.1, 10.0)),
        lambda v: v,
        "robot in [−3, 3]², goal in [−1, 1]², µ ∈ [0.1, 10]",
    )
    # the print gives a signed magnitude; compare it with minus the length of the derived force vector
    return _ident2(printed, -ca.norm_2(force), dom, "eq6")


def _remark3(ctx):
    dom = obstacle_domain(region="all")
    V = _V(TABLE1_N)
    return _ineq(V - (S["x"] ** 2 + S["y"] ** 2) / 2 - S["beta"], dom, "remark3")


# ---------------------------------------------------------------------------
# the avoidance part (Sec. 3.2), n = 1 (Table 1)
def _grad(n=TABLE1_N):
    g = avoidance_outputs(n)[3]
    return [g[0], g[1]]


def _eq23(ctx):
    return _ident2(xs_ys_printed(TABLE1_N), _grad(), obstacle_domain(), "eq23")


def _eq23_correct(ctx):
    return _ident2(xs_ys_printed(TABLE1_N, +1), _grad(), obstacle_domain(), "eq23c")


def _true_hdot(n=TABLE1_N):
    return _ddt(h_sym(n, _chi()))


def _eq26_hdot(ctx):
    return _ident2(hdot_printed(TABLE1_N), _true_hdot(), obstacle_domain(), "eq26_hdot")


def _eq26_hdot_correct(ctx):
    return _ident2(hdot_printed(TABLE1_N, +1), _true_hdot(), obstacle_domain(), "eq26_hdot_c")


def _vdot(n=TABLE1_N, u=None, omega=None):
    return _ddt(_V(n), u, omega)


def _eq26(ctx):
    return _ident2(vdot_printed(TABLE1_N, _true_hdot()), _vdot(), obstacle_domain(), "eq26")


def _hence(xs, ys):
    return S["u"] * xs * ca.cos(S["psi"]) + S["u"] * ys * ca.sin(S["psi"])


def _eq26_hence(ctx):
    xs, ys = xs_ys_printed(TABLE1_N)
    return _ident2(_hence(xs, ys), _vdot(), obstacle_domain(), "eq26_hence")


def _eq26_hence_correct(ctx):
    xs, ys = xs_ys_printed(TABLE1_N, +1)
    return _ident2(_hence(xs, ys), _vdot(), obstacle_domain(), "eq26_hence_c")


def _eq27(ctx):
    out = avoidance_outputs(TABLE1_N)
    g, e = out[3], out[5]
    ds = ca.sqrt(g[0] ** 2 + g[1] ** 2)
    return _ident2(S["u"] * ds * ca.cos(e), _vdot(), obstacle_domain(), "eq27")


def _eq29(ctx):
    out = avoidance_outputs(TABLE1_N)
    g, psi_s, e = out[3], out[4], out[5]
    xs, ys = g[0], g[1]
    xsd, ysd = _ddt(xs), _ddt(ys)
    derived = _ddt(e)
    form1 = (ysd * xs - ys * xsd) / (xs**2 + ys**2) - S["omega"]
    xs1, ys1 = xsd / S["u"], ysd / S["u"]
    ds = ca.sqrt(xs**2 + ys**2)
    form2 = S["u"] * (ys1 * ca.cos(psi_s) - xs1 * ca.sin(psi_s)) / ds - S["omega"]
    dom = obstacle_domain()
    return checkers.combine(
        {
            "first form": _ident2(form1, derived, dom, "eq29_a", n_points=1000),
            "second form (x_s1 := x_s'/u)": _ident2(form2, derived, dom, "eq29_b", n_points=1000),
        }
    )


def _xs1_derived():
    xs, ys = _grad()
    return [_ddt(xs) / S["u"], _ddt(ys) / S["u"]]


def _xs1_with_printed_hdot(n=TABLE1_N):
    """d/dt of the print's (23) / u, by AD, where h and Δ_s change at the print's rates ḣ (26) and Δṡ (29).

    The chain rule on the graph: (23) is written with h and Δ_s as independent symbols, differentiated
    along the unicycle, and their rates are the printed ones; then h, Δ_s are put back.
    """
    H, DS = ca.SX.sym("H"), ca.SX.sym("DS")
    k = S["beta"] * ca.exp(-_sigma()) * (-2 * H / S["delta"] - DS)
    xs = ca.vertcat(S["x"] + k * (S["x"] - S["x_i"]), S["y"] + k * (S["y"] - S["y_i"]))
    rate = _ddt(xs) + ca.jacobian(xs, H) * hdot_printed(n) + ca.jacobian(xs, DS) * delta_s_dot_printed(n)
    rate = ca.substitute(rate, ca.vertcat(H, DS), ca.vertcat(h_sym(n, _chi()), delta_s_printed(n)))
    return [rate[0] / S["u"], rate[1] / S["u"]]


def _xs1_ys1(ctx):
    dom = obstacle_domain()
    pxs, pys = xs_ys_printed(TABLE1_N)
    own = [_ddt(pxs) / S["u"], _ddt(pys) / S["u"]]
    return checkers.combine(
        {
            "vs derived (the graph's x_s'/u)": _ident2(xs1_ys1_printed(TABLE1_N), _xs1_derived(), dom, "xs1"),
            "vs the print's own (23) differentiated": _ident2(xs1_ys1_printed(TABLE1_N), own, dom, "xs1_own"),
            "vs the print's own (23) differentiated with the print's ḣ (26)": _ident2(
                xs1_ys1_printed(TABLE1_N), _xs1_with_printed_hdot(), dom, "xs1_own_hdot"
            ),
        }
    )


def _xs1_ys1_correct(ctx):
    c = xs1_ys1_printed(TABLE1_N, +1, dsdot=delta_s_dot_corrected(TABLE1_N))
    return _ident2(c, _xs1_derived(), obstacle_domain(), "xs1c")


def _delta_s_derived(n):
    chi = _chi()
    return _ddt(dh_sym(n, chi) / chi)


def _dsdot(ctx):
    dom = obstacle_domain("band")
    return checkers.combine(
        {f"n={n}": _ident2(delta_s_dot_printed(n), _delta_s_derived(n), dom, f"dsdot_n{n}") for n in (1, 2, 3)}
    )


def _dsdot_correct(ctx):
    dom = obstacle_domain("band")
    return checkers.combine(
        {f"n={n}": _ident2(delta_s_dot_corrected(n), _delta_s_derived(n), dom, f"dsdotc_n{n}") for n in (1, 2, 3)}
    )


def _law_uw():
    out = avoidance_outputs(TABLE1_N)
    return out[0], out[1]


def _eq30(ctx):
    u, w = _law_uw()
    e = avoidance_outputs(TABLE1_N)[5]
    derived = _ddt(e, u, w)
    return _ident2(-S["Ks"] * ca.tanh(e), derived, obstacle_domain(), "eq30")


def vdot_law():
    u, w = _law_uw()
    return _vdot(TABLE1_N, u, w)


def _vdot_final_printed():
    out = avoidance_outputs(TABLE1_N)
    g, e = out[3], out[5]
    ds = ca.sqrt(g[0] ** 2 + g[1] ** 2)
    return -ca.tanh(S["K1"] * ds * p_printed(e)) * ds * S["u_max"] * ca.cos(e)


def _eq_vdot_final(ctx):
    dom = obstacle_domain()
    return checkers.combine(
        {
            "Vdot = -tanh[K1 d_s p] d_s u_max cos e": _ident2(_vdot_final_printed(), vdot_law(), dom, "vdot_final_id"),
            "Vdot <= 0": _ineq(vdot_law(), dom, "vdot_final_sign"),
        }
    )


def _eq_vdot_final_correct(ctx):
    dom = obstacle_domain(e=(-math.pi / 2, math.pi / 2))
    return _ineq(vdot_law(), dom, "vdot_final_half")


def _eq25_omega(ctx):
    _, w = _law_uw()
    dom = checkers.Domain(
        "obstacle-field",
        (("chi", 1.0, 6.0), ("theta", -math.pi, math.pi), ("psi", -math.pi, math.pi)),
        _obstacle_inputs,
        "robot at χ ∈ [χ_b, 6] from the obstacle at (4, 4), any angle and heading; Table 1, n = 1, "
        f"ω_max = {OMEGA_MAX:g} rad/s (the bundled scenarios' choice; (25) asks K1 u_max = 0.02 ≤ ω_max).",
    )
    r = _ineq(ca.fabs(w) - OMEGA_MAX, dom, "eq25_omega")
    sims = {}
    for name in ("fig10-avoidance", "fig11-avoidance", "fig12-two-obstacles", "fig13-avoidance"):
        sims[name] = checkers.num(ctx.sim(load_scenario(name)).metrics["max_abs_omega"])
    r.evidence["max_abs_omega_along_bundled_runs"] = sims
    return r


# ---------------------------------------------------------------------------
# figures
def _t_at_fraction(res, frac=0.95):
    """First time with |u| ≥ frac·u_max (∞ if never), :func:`report.time_to_fraction_of_u_max`."""
    t = time_to_fraction_of_u_max(res, frac)
    return math.inf if t is None else t


def _fig7(ctx):
    pos, ipc = ctx.sim(load_scenario("fig07-positioning")), ctx.sim(load_scenario("fig07-ipc"))
    v = {
        "t_reach (9)": pos.metrics["t_reach"],
        "t_reach [17]": ipc.metrics["t_reach"],
    }
    v["earlier by [s]"] = v["t_reach [17]"] - v["t_reach (9)"]
    return checkers.check_relations(
        v, [("(9) arrives 10 s ± 50 % earlier than [17]", lambda x: 5.0 <= x["earlier by [s]"] <= 15.0)]
    )


def _fig7_umax(ctx):
    pos, ipc = ctx.sim(load_scenario("fig07-positioning")), ctx.sim(load_scenario("fig07-ipc"))
    v = {"t(|u| >= 0.95 u_max) (9)": _t_at_fraction(pos), "t(|u| >= 0.95 u_max) [17]": _t_at_fraction(ipc)}
    return checkers.check_relations(
        v, [("(9) reaches 0.95 u_max sooner", lambda x: x["t(|u| >= 0.95 u_max) (9)"] < x["t(|u| >= 0.95 u_max) [17]"])]
    )


def _fig7_smooth(ctx):
    pos, ipc = ctx.sim(load_scenario("fig07-positioning")), ctx.sim(load_scenario("fig07-ipc"))
    v = {
        "max |du/dt| (9)": max_rate(pos, "u"),
        "max |du/dt| [17]": max_rate(ipc, "u"),
        "TV(u) (9)": total_variation(pos.trajectory.u),
        "TV(u) [17]": total_variation(ipc.trajectory.u),
    }
    return checkers.check_relations(
        v, [("max |du/dt| of (9) smaller", lambda x: x["max |du/dt| (9)"] < x["max |du/dt| [17]"])]
    )


def _path_smoothness(res):
    """max |dω/dt| and the total turning ∫|ω| dt of a run."""
    return max_rate(res, "omega"), float(np.sum(np.abs(res.trajectory.omega)) * res.scenario.sim.dt)


def _fig10(ctx):
    a, g = ctx.sim(load_scenario("fig10-avoidance")), ctx.sim(load_scenario("fig10-gaussian"))
    (ja, ta), (jg, tg) = _path_smoothness(a), _path_smoothness(g)
    v = {
        "path length (20)": a.metrics["path_length"],
        "path length (18)": g.metrics["path_length"],
        "max |dω/dt| (20)": ja,
        "max |dω/dt| (18)": jg,
        "total turning ∫|ω|dt (20)": ta,
        "total turning ∫|ω|dt (18)": tg,
        "reached (20)": a.metrics["reached"],
        "reached (18)": g.metrics["reached"],
    }
    return checkers.check_relations(
        v,
        [
            ("both reach the target", lambda x: x["reached (20)"] and x["reached (18)"]),
            ("(20) path shorter", lambda x: x["path length (20)"] < x["path length (18)"]),
            ("(20) smoother: smaller max |dω/dt|", lambda x: x["max |dω/dt| (20)"] < x["max |dω/dt| (18)"]),
        ],
    )


def _fig13(ctx):
    a, p = ctx.sim(load_scenario("fig13-avoidance")), ctx.sim(load_scenario("fig13-apf"))
    v = {
        "path length (22)": a.metrics["path_length"],
        "path length APF": p.metrics["path_length"],
        "min clearance (22)": a.metrics["min_clearance"],
        "min clearance APF": p.metrics["min_clearance"],
        "reached (22)": a.metrics["reached"],
        "reached APF": p.metrics["reached"],
    }
    return checkers.check_relations(
        v,
        [
            ("both reach the target", lambda x: x["reached (22)"] and x["reached APF"]),
            ("(22) path shorter", lambda x: x["path length (22)"] < x["path length APF"]),
        ],
    )


def _fig13_conservative(ctx):
    a, p = ctx.sim(load_scenario("fig13-avoidance")), ctx.sim(load_scenario("fig13-apf"))
    v = {"min clearance (22)": a.metrics["min_clearance"], "min clearance APF": p.metrics["min_clearance"]}
    return checkers.check_relations(
        v,
        [
            (
                "(22) less conservative: passes closer to the obstacle",
                lambda x: x["min clearance (22)"] < x["min clearance APF"],
            )
        ],
    )


def _fig6(ctx):
    runs = [ctx.sim(load_scenario(f"fig06-start{k}")) for k in range(1, 6)]
    return checkers.check_runs([_outcome(x) for x in runs])


def _fig11_12(ctx):
    runs = [ctx.sim(load_scenario(n)) for n in ("fig11-avoidance", "fig12-two-obstacles")]
    return checkers.check_runs([_outcome(x) for x in runs], clearance=TABLE1["chi_b"])


# ---------------------------------------------------------------------------
def _F(label, expr, ref=None):
    return Formula(label, fn("f_" + re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_"), expr), ref)


@cache
def registry() -> tuple[Claim, ...]:
    """Every claim, in paper order."""
    d, e, u, w = S["d"], S["e_psi"], S["u"], S["omega"]
    um, K1, Kp, Ki, z = S["u_max"], S["K1"], S["Kp"], S["Ki"], S["z"]
    pe = p_printed(e)
    t = ca.tanh(K1 * d * pe)
    n1 = TABLE1_N
    band = {"chi": 1.5, "chi_a": 2.0, "chi_b": 1.0}
    claims = [
        Claim(
            "eq4",
            "(4)",
            "inequality",
            "e_ψ = α − ψ, claimed e_ψ ∈ [−π, π]",
            _eq4,
            correction=(
                r"e_\psi = \operatorname{wrap}(\alpha - \psi) = \operatorname{atan2}(\sin(\alpha-\psi),"
                r" \cos(\alpha-\psi))"
            ),
            correct=_eq4_correct,
            extra=True,
        ),
        Claim(
            "eq5",
            "(5)",
            "identity",
            "ḋ = −u cos(e_ψ), ė_ψ = (u/d) sin(e_ψ) − ω",
            _eq5,
            printed=(_F("printed (5)", [-u * ca.cos(e), u / d * ca.sin(e) - w]),),
            derived=(_F("derived d-dot, e-dot along (1)", [_ddt(_polar()[0]), _ddt(_polar()[2])]),),
        ),
        Claim(
            "eq10",
            "(10)",
            "inequality",
            "p(x) = (π² − x²)/π², claimed 0 ≤ p ≤ 1 on [−π, π]",
            _eq10,
            printed=(_F("p", p_printed(e)),),
        ),
        Claim(
            "eq13_15",
            "(13)-(15)",
            "identity",
            (
                "(12) under (9): ḋ = −u_max tanh[K₁ d p(e_ψ)] cos e_ψ, ė_ψ = (u_max tanh[K₁dp]/d) sin e_ψ − K_p sin"
                " e_ψ − K_i z, ż = e_ψ"
            ),
            _eq13_15,
            printed=(
                _F("printed (13)-(15)", [-um * t * ca.cos(e), (um * t / d) * ca.sin(e) - Kp * ca.sin(e) - Ki * z, e]),
            ),
        ),
        Claim(
            "eq_L1dot",
            "(15)",
            "identity",
            "L₁ = e_ψ²/2 + K_i z²/2, L̇₁ = e_ψ {u_max tanh[K₁ d p(e_ψ)]/d − K_p} sin(e_ψ)",
            _eq_L1dot,
            printed=(_F("printed L1dot", e * (um * t / d - Kp) * ca.sin(e)),),
            derived=(_F("derived L1dot", _L1dot_parts()[0]),),
        ),
        Claim(
            "eq16",
            "(16)",
            "inequality",
            "L̇₁ ≤ e_ψ [u_max K₁ p(e_ψ) − K_p] sin(e_ψ) = −W(e_ψ), with W ≥ 0 under (11)",
            _eq16,
            printed=(_F("printed -W", e * (um * K1 * pe - Kp) * ca.sin(e)),),
            assumptions="(11): 0 < u_max K₁ < K_p",
        ),
        Claim(
            "eq17",
            "(17)",
            "inequality",
            "L̇₂ = −d u_max tanh[K₁ d p(e_ψ)] cos(e_ψ) ≤ −(√2/2) d u_max tanh[K₁ d p(e_ψ)]",
            _eq17,
            printed=(_F("printed L2dot", -d * um * t * ca.cos(e)), _F("printed bound", -(ca.sqrt(2) / 2) * d * um * t)),
            derived=(_F("derived L2dot", _L2_parts()[0]),),
            correction=(
                r"\dot L_2 = -d\,u_{max}\tanh[K_1 d\,p(e_\psi)]\cos e_\psi \le -\tfrac{\sqrt2}{2}\,d\,u_{max}"
                r"\tanh[K_1 d\,p(e_\psi)] \text{ only where } \cos e_\psi \ge \tfrac{\sqrt2}{2}\ (|e_\psi| \le \pi/4)"
            ),
            correct=_eq17_correct,
        ),
        Claim(
            "thm1",
            "Theorem 1",
            "stability",
            "with (9) under (11), system (12) is globally asymptotically stable: x → x_p, y → y_p",
            _thm1,
            assumptions="Fig. 6 gains (satisfy (11) with ω_max = 1 rad/s)",
        ),
        Claim(
            "eq11_omega_bound",
            "(11)",
            "inequality",
            "|ω| ≤ K_p + √K_i·π along closed-loop trajectories of (9)",
            _eq11_omega,
            assumptions="the runs of thm1",
        ),
        Claim(
            "eq6_force",
            "(6)",
            "identity",
            "φ_f = ½ µ ‖q − q_g‖², F_f = −φ̇_f = −µ ‖q − q_g‖ (read as the signed length of −∇φ_f)",
            _eq6,
            extra=True,
        ),
        Claim(
            "eq7_force",
            "(7)",
            "identity",
            "F_r = −φ̇_r = β · 1/(2(χ − δ₀)χ²) · ∂χ/∂q for χ ≤ δ₀",
            _eq7,
            printed=(_F("printed F_r (x)", _eq7_printed()[0]),),
            derived=(_F("derived -dU/dx", _khatib_force()[0], {"s": 0.5}),),
            correction=(
                r"F_r = \beta\left(\frac{1}{\chi} - \frac{1}{\delta_0}\right)\frac{1}{\chi^2}\frac{\partial"
                r" \chi}{\partial q}"
            ),
            correct=_eq7_correct,
            corrected=(_F("corrected F_r (x)", _eq7_printed(True)[0]),),
        ),
        Claim(
            "dh_lambda",
            "below (20)",
            "identity",
            "dh/dχ = λ = −(π²/2) n² cosⁿ⁻¹(ς) sin(ς) sinⁿ⁻¹(ϖ) cos(ϖ) χ/(χ_a² − χ_b²) in the band, 0 otherwise",
            _dh_lambda,
            printed=tuple(_F(f"printed lambda n={n}", lambda_printed(n), band) for n in (1, 2)),
            derived=tuple(_F(f"derived dh/dchi n={n}", dh_sym(n), band) for n in (1, 2)),
        ),
        Claim(
            "d2h_theta",
            "below (20)",
            "identity",
            "d²h/dχ² = −(Θ₁ + Θ₂ + Θ₃) in the band (reading: no overall factor)",
            _d2h_claim,
            printed=(_F("printed d2h n=1", d2h_printed(1), band),),
            derived=(_F("derived d2h/dchi2 n=1", d2h_sym(1), band),),
            correction=(
                r"h'' = n\left[(n-1)\cos^{n-2}\varsigma\,\sin^2\varsigma - \cos^n\varsigma\right]\varsigma'^2"
                r" - n\cos^{n-1}\varsigma\,\sin\varsigma\,\varsigma'',\quad \varsigma' = \tfrac{\pi}{2} n"
                r" \sin^{n-1}\varpi"
                r"\cos\varpi\,\varpi',\ \varsigma'' = \tfrac{\pi}{2} n\left[\left((n-1)\sin^{n-2}\varpi\cos^2\varpi - "
                r"\sin^n\varpi\right)\varpi'^2 + \sin^{n-1}\varpi\cos\varpi\,\pi\gamma\right],\ \varpi' ="
                r" \pi\gamma\chi,"
                r"\ \gamma = \frac{1}{\chi_a^2-\chi_b^2}"
            ),
            correct=_d2h_correct,
            corrected=(_F("corrected d2h n=1", d2h_corrected(1), band),),
        ),
        Claim(
            "h_smooth_c2",
            "(19)",
            "smoothness",
            "h is second-order continuously differentiable (C²)",
            _h_smooth,
            printed=(Formula("h n=1 (band)", fields.switch_h(1), band),),
            assumptions="χ_a = 2, χ_b = 1 (Table 1); verdict for n = 1, evidence for n = 1, 2, 3",
            correct=_h_smooth_correct,
            correction=(
                r"h \in C^1 \text{ for } n = 1 \text{ (} h'' \text{ jumps at } \chi_b \text{ and } \chi_a\text{)}; h"
                r" \in C^2 \text{ for } n \ge 2"
            ),
        ),
        Claim(
            "fig5_order",
            "Fig. 5",
            "figure",
            "a larger n gives a smaller rate of change of dh/dχ at the switching node",
            _fig5_order,
        ),
        Claim(
            "remark3_bounded",
            "Remark 3",
            "inequality",
            "V does not grow to infinity near the obstacle: V ≤ (x² + y²)/2 + β",
            _remark3,
            extra=True,
        ),
        Claim(
            "eq23",
            "(23)",
            "identity",
            "x_s = x + Σ βᵢ e^{−σᵢ}(−2h/δᵢ − Δ_s)(x − xᵢ), y_s likewise, is ∇V of (21)",
            _eq23,
            printed=(_F("printed x_s", xs_ys_printed(n1)[0], BAND_REF),),
            derived=(_F("derived dV/dx", _grad()[0], BAND_REF),),
            correction=(
                r"x_s = x + \sum_i \beta_i e^{-\sigma_i}\left(-\frac{2h}{\delta_i} + \Delta_s\right)(x - x_i),\ y_s"
                r" \text{ likewise}"
            ),
            correct=_eq23_correct,
            corrected=(_F("corrected x_s", xs_ys_printed(n1, +1)[0], BAND_REF),),
        ),
        Claim(
            "eq26_hdot",
            "(26)",
            "identity",
            "ḣ = (dh/dχᵢ) χ̇ᵢ = −Δ_s [(x − xᵢ) u cos ψ + (y − yᵢ) u sin ψ]",
            _eq26_hdot,
            printed=(_F("printed hdot", hdot_printed(n1), BAND_REF),),
            derived=(_F("derived hdot", _true_hdot(), BAND_REF),),
            correction=r"\dot h = +\Delta_s\left[(x - x_i) u\cos\psi + (y - y_i) u \sin\psi\right]",
            correct=_eq26_hdot_correct,
        ),
        Claim(
            "eq26",
            "(26)",
            "identity",
            (
                "V̇ = x u cos ψ + y u sin ψ + Σ βᵢ e^{−σᵢ}{−(2h/δᵢ)[(x − xᵢ)u cos ψ + (y − yᵢ)u sin ψ] + ḣ} (ḣ the"
                " true derivative)"
            ),
            _eq26,
        ),
        Claim(
            "eq26_hence",
            "(26)",
            "identity",
            "hence V̇ = u x_s cos ψ + u y_s sin ψ, with x_s, y_s of (23) as printed",
            _eq26_hence,
            correction=(
                r"\dot V = u x_s\cos\psi + u y_s\sin\psi \text{ with } x_s, y_s = \nabla V"
                r" \text{ (corrected (23))}"
            ),
            correct=_eq26_hence_correct,
            extra=True,
        ),
        Claim(
            "eq27",
            "(27)",
            "identity",
            "V̇ = u √(x_s² + y_s²) cos(e_ψs), e_ψs = ψ_s − ψ (28)",
            _eq27,
        ),
        Claim(
            "eq29",
            "(29)",
            "identity",
            "ė_ψs = (ẏ_s x_s − y_s ẋ_s)/(x_s² + y_s²) − ω = u (y_s1 cos ψ_s − x_s1 sin ψ_s)/d_s − ω, ẋ_s = u x_s1",
            _eq29,
        ),
        Claim(
            "xs1_ys1",
            "(29)",
            "identity",
            "x_s1 = cos ψ + Σ βᵢ e^{−σᵢ}[{(4ϱ/δᵢ)(h/δᵢ + Δ_s) − Δṡ/u}(x − xᵢ) − (2h/δᵢ + Δ_s) cos ψ], y_s1 likewise",
            _xs1_ys1,
            printed=(_F("printed x_s1", xs1_ys1_printed(n1)[0], BAND_REF),),
            correction=(
                r"x_{s1} = \cos\psi + \sum_i \beta_i"
                r" e^{-\sigma_i}\left[\left\{\frac{4\varrho}{\delta_i}\left(\frac{h}{\delta_i}"
                r" - \Delta_s\right) + \frac{\dot\Delta_s}{u}\right\}(x - x_i) - \left(\frac{2h}{\delta_i} -"
                r" \Delta_s\right)\cos\psi"
                r"\right]\text{ with the corrected }\dot\Delta_s"
            ),
            correct=_xs1_ys1_correct,
        ),
        Claim(
            "dsdot",
            "(29)",
            "identity",
            (
                "Δṡ = −(π²/2) n² [A (π²/2) n(n−1) cosⁿ⁻²ς sinⁿ⁻¹ϖ γ + B (π²/2) n cos ς sinⁿ⁻¹ϖ γ + C π(n−1) sinⁿ⁻²ϖ"
                " γ − D π sin ϖ γ] χ̇ − ḣ/χ²"
            ),
            _dsdot,
            correction=(
                r"\dot\Delta_s = \left(\frac{d^2h}{d\chi^2} - \Delta_s\right)\frac{\dot\chi}{\chi},\ \dot\chi ="
                r" \frac{u\varrho}{\chi}"
            ),
            correct=_dsdot_correct,
        ),
        Claim(
            "eq30",
            "(30)",
            "identity",
            "with (22): ė_ψs = −K_s tanh(e_ψs)",
            _eq30,
        ),
        Claim(
            "eq_vdot_final",
            "after (30)",
            "inequality",
            "V̇ = −tanh[K₁ d_s p(e_ψs)] d_s u_max cos(e_ψs) ≤ 0",
            _eq_vdot_final,
            correction=(
                r"\dot V = -\tanh[K_1 d_s p(e_{\psi s})]\,d_s u_{max}\cos e_{\psi s} \le 0 \text{ only where }"
                r" |e_{\psi s}| \le \pi/2"
            ),
            correct=_eq_vdot_final_correct,
        ),
        Claim(
            "eq25_omega_bound",
            "(25)",
            "inequality",
            "(25) K₁ u_max ≤ ω_max, K_s > 0 keeps |ω| ≤ ω_max (anti-saturation)",
            _eq25_omega,
            assumptions=f"Table 1, ω_max = {OMEGA_MAX:g} rad/s",
        ),
        Claim(
            "thm2_convergence",
            "Theorem 2",
            "stability",
            "with (19), (21), (22) under (25) the robot is globally asymptotically stable (reaches the target)",
            _thm2_convergence,
            assumptions="Table 1; systematic starts (ring, symmetric line, inside the band, two obstacles)",
        ),
        Claim(
            "thm2_collision_free",
            "Theorem 2",
            "stability",
            "… without obstacle collision (never within χ_b of an obstacle)",
            _thm2_collision,
            assumptions="the runs of thm2_convergence",
        ),
        Claim("fig6_all_reach", "Fig. 6", "figure", "every start of Fig. 6 reaches the target", _fig6, extra=True),
        Claim("fig7_10s_earlier", "Figs. 7-8", "figure", "(9) arrives about 10 s earlier than [17]", _fig7),
        Claim("fig7_umax_sooner", "Figs. 7-8", "figure", "(9) reaches u_max sooner than [17]", _fig7_umax, extra=True),
        Claim(
            "fig7_smoother_u",
            "Figs. 7-8",
            "figure",
            "the u of (9) is smoother than that of [17]",
            _fig7_smooth,
            extra=True,
        ),
        Claim(
            "fig10_shorter_smoother",
            "Fig. 10",
            "figure",
            "field (20) with h gives a shorter, smoother path than (18)",
            _fig10,
        ),
        Claim(
            "fig11_12_avoid",
            "Figs. 11-12",
            "figure",
            "the robot avoids the obstacle at (8, 8), and both obstacles (3, 3), (8, 8) in turn",
            _fig11_12,
            extra=True,
        ),
        Claim("fig13_shorter", "Fig. 13", "figure", "the law's path is shorter than the traditional APF's", _fig13),
        Claim(
            "fig13_less_conservative",
            "Fig. 13",
            "figure",
            "the law's path is less conservative than the traditional APF's (measured: smaller minimum clearance)",
            _fig13_conservative,
            extra=True,
        ),
    ]
    return tuple(claims)


#: One line for a reader's errata list, written to errata.md only when the claim's verdict
#: (computed by its checker) is ``refuted``.
ERRATA = {
    "eq4": "(4): e_ψ = α − ψ is not in [−π, π] once the heading ψ is unwrapped; use e_ψ = wrap(α − ψ).",
    "eq17": (
        "(17): L̇₂ ≤ −(√2/2) d u_max tanh[K₁ d p(e_ψ)] needs cos e_ψ ≥ √2/2 (|e_ψ| ≤ π/4); it fails for larger |e_ψ|."
    ),
    "eq7_force": "(7): F_r = β/(2(χ − δ₀)χ²)·∂χ/∂q is not −∂φ_r/∂q; correct: F_r = β(1/χ − 1/δ₀)(1/χ²)·∂χ/∂q.",
    "d2h_theta": (
        "below (20): d²h/dχ² = −(Θ₁ + Θ₂ + Θ₃) is not the second derivative of (19); corrected form in the sheet."
    ),
    "h_smooth_c2": "(19): with n = 1 (Table 1) h is only C¹ — d²h/dχ² jumps at χ_b and at χ_a; n ≥ 2 is needed for C².",
    "fig5_order": (
        "Fig. 5: the rate of change of dh/dχ at the nodes does not decrease with n as claimed (values in the sheet)."
    ),
    "eq23": "(23): wrong sign of Δ_s: ∇V of (21) is x_s = x + Σ βᵢe^{−σᵢ}(−2h/δᵢ + Δ_s)(x − xᵢ), y_s likewise.",
    "eq26_hdot": "(26): ḣ = +Δ_s[(x − xᵢ)u cos ψ + (y − yᵢ)u sin ψ]; the print has −Δ_s.",
    "eq26_hence": (
        "(26), 'hence': V̇ = u x_s cos ψ + u y_s sin ψ holds for x_s, y_s = ∇V (corrected (23)), not for the printed"
        " (23)."
    ),
    "eq26": "(26): the first line of V̇ does not match the derivative of (21).",
    "eq27": "(27): V̇ = u d_s cos e_ψs does not hold.",
    "eq29": "(29): ė_ψs as printed does not match the derivative of e_ψs.",
    "xs1_ys1": (
        "(29): x_s1, y_s1 are d/dt of the printed (23) taken with the printed ḣ of (26), so they carry its sign "
        "error (and the printed Δṡ): Δ_s and Δṡ must enter with the opposite signs."
    ),
    "dsdot": "(29): the printed Δṡ is not d/dt[(dh/dχ)/χ]; correct: Δṡ = (d²h/dχ² − Δ_s)·χ̇/χ with χ̇ = uϱ/χ.",
    "eq30": "(30): ė_ψs = −K_s tanh(e_ψs) does not hold under (22).",
    "eq_vdot_final": (
        "after (30): V̇ = −tanh[K₁ d_s p(e_ψs)] d_s u_max cos e_ψs ≤ 0 only while |e_ψs| ≤ π/2; "
        "for larger heading errors V increases until (30) has turned the robot."
    ),
    "eq25_omega_bound": "(25): K₁u_max ≤ ω_max, K_s > 0 do not keep |ω| of (22) below ω_max near an obstacle.",
    "thm2_convergence": (
        "Theorem 2: not global — a start on the line through the target and the obstacle ends at a saddle "
        "equilibrium of V behind the obstacle (the robot stops there)."
    ),
    "thm2_collision_free": "Theorem 2: a run comes within χ_b of an obstacle.",
    "thm1": "Theorem 1: a run does not converge to the target.",
    "eq11_omega_bound": "(11): |ω| exceeds K_p + √K_i π along a closed-loop run.",
    "eq10": "(10): p leaves [0, 1] on [−π, π].",
    "eq16": "(16): the bound L̇₁ ≤ −W fails.",
    "eq6_force": "(6): |F_f| is not µ‖q − q_g‖.",
    "remark3_bounded": "Remark 3: V exceeds (x² + y²)/2 + β near the obstacle.",
    "fig7_10s_earlier": (
        "Figs. 7–8: law (9) does not arrive about 10 s earlier than [17] (our reconstruction of [17]; times in the"
        " sheet)."
    ),
    "fig7_umax_sooner": (
        "Figs. 7–8: law (9) does not reach u_max sooner than [17] in the bundled case (times in the sheet)."
    ),
    "fig13_less_conservative": (
        "Fig. 13: the law's path is not less conservative than the APF's by minimum clearance (values in the sheet)."
    ),
    "fig13_shorter": "Fig. 13: the law's path is not shorter than the APF's.",
    "fig10_shorter_smoother": "Fig. 10: the path with h is not both shorter and smoother than with (18).",
}

#: The claim ids issue 3 asks for (each must have a verdict).
REQUIRED_IDS = (
    "eq5 eq10 eq13_15 eq_L1dot eq16 eq17 thm1 eq11_omega_bound eq7_force dh_lambda d2h_theta h_smooth_c2 "
    "fig5_order eq23 eq26_hdot eq26 eq27 eq29 xs1_ys1 dsdot eq30 eq_vdot_final eq25_omega_bound "
    "thm2_convergence thm2_collision_free fig7_10s_earlier fig10_shorter_smoother fig13_shorter"
).split()


@dataclass
class Context:
    """Shared state of one audit: a cache of simulations (thm1 and eq11 share runs)."""

    sims: dict = field(default_factory=dict)

    def sim(self, scenario):
        from wheelbot_cas.simulation import simulate

        key = scenario.name
        if key not in self.sims:
            self.sims[key] = simulate(scenario)
        return self.sims[key]
