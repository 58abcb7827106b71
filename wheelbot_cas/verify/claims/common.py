"""What every claim shares: the paper's symbols, the graph on them, the domains, the checker calls.

Every printed formula is transcribed **as printed** in ``shared/paper/EQUATIONS.md``
(errors included; where the extraction is ambiguous the reading of EQUATIONS.md is
used) as a CasADi expression on the same SX symbols :data:`S` as the graph of
:mod:`wheelbot_cas.graph` (model, fields, laws). Its derived counterpart comes from the graph by
automatic differentiation or substitution; the two are compared by a checker of
:mod:`wheelbot_cas.verify.checkers`.
"""

from __future__ import annotations

import dataclasses
import re
from functools import cache

import casadi as ca
import numpy as np
import sympy

from wheelbot_cas.config.scenario import Sim
from wheelbot_cas.graph import fields, laws, model
from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers, decompose
from wheelbot_cas.verify.claims.record import Formula

#: π in every claim is a symbol, which each domain fixes to the exact π (``("pi", PI_EXACT, PI_EXACT)``): the
#: paper's formulas are about π, and the graph's Functions take it as an input (``pi_input=True``) for these
#: checks, so no check compares two roundings of π (the graph that runs uses its double, ``ca.pi``)
PI = None  # set below, once the pool exists
PI_EXACT = interpreter.PI
#: −π exactly, for a box that must reach the heading errors ±π themselves (the graph's e_ψ = atan2(…) can be π)
MINUS_PI_EXACT = interpreter.ExactConstant("-pi", -sympy.pi)
#: an angle's whole range [−π, π] with exact ends: a box from −fl(π) to fl(π) would leave out the angles within
#: 1.2e-16 of ±π (fl(π) < π), so a proof on it would not be about "any angle" or "e ∈ [−π, π]"
ANY_ANGLE = (MINUS_PI_EXACT, PI_EXACT)
#: √2 of the printed (17), likewise a symbol fixed to the exact √2
SQRT2 = None  # set below

# ---------------------------------------------------------------------------
# symbols shared by every claim (the paper's names)
NAMES = (
    "x y psi x_p y_p u omega z d e_psi K1 Kp Ki u_max x_i y_i beta delta chi chi_a chi_b delta0 Ks mu pi sqrt2"
    " t xi eta s s_e"
).split()
#: ``t`` is the gain variable of (11) in the domains (K_p = K₁u_max(1 + t)); ``xi`` a variable that stands for
#: a sub-expression in a decomposed proof (:class:`wheelbot_cas.verify.decompose.Abstraction`), ``eta`` a variable a
#: piece of a domain is parametrised by (e_ψ = π − η near π), ``s`` the integrator's state in units of π/√K_i,
#: ``s_e`` a heading error in units of π (e_ψ = π·s_e: s_e ∈ [−1, 1] is e_ψ ∈ [−π, π] with exact ends)
S = {n: ca.SX.sym(n) for n in NAMES}
PI = S["pi"]
SQRT2 = S["sqrt2"]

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
    names = [n for n in (order or NAMES) if n in used]
    unknown = used - set(NAMES)
    if unknown:
        raise ValueError(f"{name}: symbols outside the pool: {sorted(unknown)}")
    return ca.Function(name, [S[n] for n in names], [e], names, ["out"])


# ---------------------------------------------------------------------------
# the graph, on the pool symbols
def q_state():
    """The robot's pose q = (x, y, ψ) on the pool symbols."""
    return ca.vertcat(S["x"], S["y"], S["psi"])


def q_dot(u=None, omega=None):
    """q̇ of the unicycle (1) with inputs (u, ω) (default: the symbols u, ω)."""
    return model.unicycle()(q_state(), ca.vertcat(S["u"] if u is None else u, S["omega"] if omega is None else omega))


def ddt(expr, u=None, omega=None):
    """Time derivative of ``expr(q)`` along the unicycle (1): ∂expr/∂q · q̇ (AD)."""
    return ca.jtimes(expr, q_state(), q_dot(u, omega))


def polar():
    """(d, α, e_ψ) of the polar coordinates (4) about the target (x_p, y_p)."""
    return model.polar_coordinates()(q_state(), ca.vertcat(S["x_p"], S["y_p"]))


def positioning_law():
    """(u, ω, ż) of the positioning law (9) on the pool symbols."""
    g = {k: S[k] for k in ("K1", "Kp", "Ki", "u_max")}
    target = ca.vertcat(S["x_p"], S["y_p"])
    return laws.positioning(pi_input=True)(q_state(), S["z"], target, g["K1"], g["Kp"], g["Ki"], g["u_max"], PI)


def obstacle_pos():
    """The obstacle centre (x_i, y_i)."""
    return ca.vertcat(S["x_i"], S["y_i"])


def chi_expr():
    """χᵢ, the distance to the obstacle (its definition)."""
    return ca.sqrt((S["x"] - S["x_i"]) ** 2 + (S["y"] - S["y_i"]) ** 2)


@cache
def avoidance_outputs(n: int):
    """Outputs (u, ω, V, ∇V, ψ_s, e_ψs) of the law (22)-(24) on the BLF (21), target at the origin."""
    law = laws.avoidance(n, 1, pi_input=True)
    return law(
        q_state(),
        ca.DM([0, 0]),
        obstacle_pos(),
        S["beta"],
        S["delta"],
        S["chi_a"],
        S["chi_b"],
        PI,
        S["K1"],
        S["Ks"],
        S["u_max"],
    )


def blf_V(n):
    """The BLF V of (21) for one obstacle, target at the origin."""
    args = (q_state()[:2], ca.DM([0, 0]), obstacle_pos(), S["beta"], S["delta"], S["chi_a"], S["chi_b"], PI)
    return fields.blf(n, 1, pi_input=True)(*args)


def h_sym(n, chi=None):
    """The graph's switch h (19) at ``chi`` (default the symbol χ)."""
    return fields.switch_h(n, pi_input=True)(S["chi"] if chi is None else chi, S["chi_a"], S["chi_b"], PI)


def dh_sym(n, chi=None):
    """dh/dχ by AD of the graph's h (19); at ``chi`` (default the symbol χ)."""
    c = S["chi"]
    d = ca.jacobian(h_sym(n, c), c)
    return d if chi is None else ca.substitute(d, c, chi)


def d2h_sym(n, chi=None):
    """d²h/dχ² by AD of the graph's h (19); at ``chi`` (default the symbol χ)."""
    c = S["chi"]
    d = ca.jacobian(ca.jacobian(h_sym(n, c), c), c)
    return d if chi is None else ca.substitute(d, c, chi)


# ---------------------------------------------------------------------------
# printed formulas, as printed
def p_printed(x):
    """(10) p(x) = (π² − x²)/π² (the graph's p is this transcription)."""
    return laws.p_function(pi_input=True)(x, PI)


def in_band(chi, expr):
    """The print's "for χ_b ≤ |χ| ≤ χ_a (0 otherwise)"."""
    a = ca.fabs(chi)
    return ca.if_else(ca.logic_and(a >= S["chi_b"], a <= S["chi_a"]), expr, 0)


def varpi_sigma(chi, n):
    """ϖ and ς of (19) at ``chi``."""
    varpi = PI / 2 * (chi**2 - S["chi_b"] ** 2) / (S["chi_a"] ** 2 - S["chi_b"] ** 2)
    vs = PI / 2 * ca.sin(varpi) ** n
    return varpi, vs


# ---------------------------------------------------------------------------
# domains
def with_exact_pi(box) -> tuple:
    """``box`` plus the variables ``pi`` and ``sqrt2`` fixed to the exact π and √2 (every claim domain has them)."""
    return (*tuple(box), ("pi", PI_EXACT, PI_EXACT), ("sqrt2", interpreter.SQRT2, interpreter.SQRT2))


def _positioning_inputs(v):
    """Robot at distance d and bearing θ from the target, heading error e_ψ."""
    xp, yp = v.get("x_p", 0.3), v.get("y_p", -0.2)
    x = xp + v["d"] * ca.cos(v["theta"])
    y = yp + v["d"] * ca.sin(v["theta"])
    alpha = v["theta"] + v["pi"]
    out = dict(v)
    out.update(x=x, y=y, psi=alpha - v["e_psi"], x_p=xp, y_p=yp)
    if "t" in v:  # Kp = K1 u_max (1 + t): the constraint (11) 0 < u_max K1 < Kp
        out["Kp"] = v["K1"] * v["u_max"] * (1 + v["t"])
    return out


#: the gain sets of :func:`positioning_domain`
GAINS_CHOICES = ("box", "eq11", "fig6")


def positioning_domain(
    name="polar", e=ANY_ANGLE, d=(0.05, 3.0), gains="box", description="", z=(-50.0, 50.0), t=(0.01, 2.0)
):
    """The sampling domain of the positioning claims (polar about the target); ``z``, ``t``: their ranges.

    ``gains``: ``"box"`` (the default: K1, Kp, Ki, u_max each over a range), ``"eq11"`` (Kp tied to K1 and u_max by
    (11) through t) or ``"fig6"`` (the point of Fig. 6); anything else is refused (found by session 14's mutation
    sample: any other string silently meant the Fig. 6 point, so a misspelt default checked a box claim at one point).
    """
    if gains not in GAINS_CHOICES:
        raise ValueError(f"positioning_domain: gains = {gains!r} must be one of {', '.join(map(repr, GAINS_CHOICES))}")
    box = [
        ("d", *d),
        ("theta", *ANY_ANGLE),
        ("e_psi", *e),
        ("x_p", -1.0, 1.0),
        ("y_p", -1.0, 1.0),
        ("u", -1.0, 1.0),
        ("omega", -2.0, 2.0),
        ("z", *z),
    ]
    if gains == "box":
        box += [("K1", 0.1, 10.0), ("Kp", 0.1, 5.0), ("Ki", 1e-5, 1.0), ("u_max", 0.01, 1.0)]
        gtext = "gains in the box K1 ∈ [0.1, 10], Kp ∈ [0.1, 5], Ki ∈ [1e-5, 1], u_max ∈ [0.01, 1]"
    elif gains == "eq11":
        box += [("K1", 0.1, 10.0), ("t", *t), ("Ki", 1e-5, 1.0), ("u_max", 0.01, 1.0)]
        gtext = (
            f"gains satisfying (11): Kp = K1 u_max (1 + t), t ∈ [{t[0]:g}, {t[1]:g}], K1 ∈ [0.1, 10], Ki ∈ [1e-5, 1],"
            " u_max ∈ [0.01, 1]"
        )
    else:
        box += [(k, v, v) for k, v in FIG6.items()]
        gtext = "Fig. 6 gains K1 = 4, Kp = 0.75, Ki = 7e-5, u_max = 0.05"
    ztext = f"[{z[0]:g}, {z[1]:g}]".replace("-", "−")
    text = (
        f"robot at distance d ∈ [{d[0]:g}, {d[1]:g}] and any bearing θ from the target (x_p, y_p) ∈ [−1, 1]², "
        f"heading error e_ψ ∈ [{e[0]:.4g}, {e[1]:.4g}], u ∈ [−1, 1], ω ∈ [−2, 2], z ∈ {ztext}; {gtext}. "
        f"Excluded: d < {d[0]:g} (d = 0 is singular: u/d and α)."
    )
    return checkers.Domain(name, with_exact_pi(box), _positioning_inputs, (description + " " + text).strip())


def omega_set_domain(d, t):
    """The states with K_i z² ≤ π² (z = s π/√K_i, s ∈ [−1, 1]) of the positioning domain, gains satisfying (11),
    every heading error e_ψ ∈ [−π, π] (exact ends)."""
    base = positioning_domain(gains="eq11", d=d, t=t, e=(MINUS_PI_EXACT, PI_EXACT))
    box = tuple(b if b[0] != "z" else ("s", -1.0, 1.0) for b in base.box)

    def inputs(v):
        out = _positioning_inputs(v)
        out["z"] = v["s"] * v["pi"] / ca.sqrt(v["Ki"])
        return out

    text = base.description.replace("z ∈ [−50, 50]", "z = s π/√K_i, s ∈ [−1, 1] (K_i z² ≤ π²)")
    text = text.replace("e_ψ ∈ [-3.142, 3.142]", "e_ψ ∈ [−π, π] (exact ends)")
    return checkers.Domain("polar-Ki-z2-le-pi2", box, inputs, text)


def obstacle_inputs(v):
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
    """The sampling domain of the avoidance claims: around the obstacle at (4, 4), Table 1."""
    lo, hi, words = REGIONS[region]
    box = [("chi", lo, hi), ("theta", *ANY_ANGLE)]
    if e is None:
        box.append(("psi", *ANY_ANGLE))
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
    return checkers.Domain(f"obstacle-{region}", with_exact_pi(box), obstacle_inputs, text)


def _switch_inputs(v):
    out = dict(v)
    out["chi_a"] = v["chi_b"] + v["w"]
    out["chi"] = v["chi_b"] + v["s"] * v["w"]
    return out


def switch_domain(s=(-0.5, 1.5), name="switch"):
    """The sampling domain of the switch h (19): χ across or inside the band."""
    box = (("chi_b", 0.5, 1.5), ("w", 0.25, 2.0), ("s", *s))
    text = f"χ = χ_b + s(χ_a − χ_b), s ∈ [{s[0]:.10g}, {s[1]:.10g}], χ_b ∈ [0.5, 1.5], χ_a − χ_b ∈ [0.25, 2]" + (
        " (inside, across and outside the band)" if s[0] < 0 else " (the band's interior; h'' jumps at the breakpoints)"
    )
    return checkers.Domain(name, with_exact_pi(box), _switch_inputs, text)


#: a point in the switching band (χ = 1.5) that picks the band branch when a formula is printed
BAND = {"chi": 1.5, "chi_a": 2.0, "chi_b": 1.0}
BAND_REF = {"chi": 1.5, "chi_a": 2.0, "chi_b": 1.0, "x": 4.0 + 1.5 * 0.6, "y": 4.0 + 1.5 * 0.8, "x_i": 4.0, "y_i": 4.0}


def ident(lhs, rhs, domain, name, **kw):
    """check_identity of two expressions of the pool symbols."""
    return checkers.check_identity(fn(f"{name}_lhs", lhs), fn(f"{name}_rhs", rhs), domain, **kw)


def ident2(lhs, rhs, domain, name, **kw):
    """Identity of two expressions that may use different symbols (both get all inputs)."""
    e_l = ca.vertcat(*lhs) if isinstance(lhs, list) else lhs
    e_r = ca.vertcat(*rhs) if isinstance(rhs, list) else rhs
    used = {s.name() for s in ca.symvar(ca.vertcat(e_l, e_r))}
    names = [n for n in NAMES if n in used]
    fl = ca.Function(f"{name}_lhs", [S[n] for n in names], [e_l], names, ["out"])
    fr = ca.Function(f"{name}_rhs", [S[n] for n in names], [e_r], names, ["out"])
    return checkers.check_identity(fl, fr, domain, **kw)


def ineq(g, domain, name, **kw):
    """check_inequality of g ≤ 0 over ``domain``."""
    return checkers.check_inequality(g_fn(g, name), domain, **kw)


def g_fn(g, name) -> ca.Function:
    """The Function g(pool symbols it uses) -> "g" of an inequality g ≤ 0."""
    used = {s.name() for s in ca.symvar(g)}
    names = [n for n in NAMES if n in used]
    return ca.Function(name, [S[n] for n in names], [g], names, ["g"])


def factor(label, expr, sign, *abstractions) -> decompose.Factor:
    """A factor (an expression of the pool symbols) with its claimed sign (+1: ≥ 0, −1: ≤ 0)."""
    return decompose.Factor(
        label, fn("factor_" + re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_"), expr), sign, tuple(abstractions)
    )


def abstraction(expr, lo, hi, text, name="xi") -> decompose.Abstraction:
    """The pool symbol ``name`` standing for ``expr`` (of the pool symbols) on [lo, hi]."""
    return decompose.Abstraction(name, fn(f"def_{name}", expr), lo, hi, text)


def ineq_by_factors(g, factors, domain, name, conclusion, **kw):
    """g ≤ 0 on ``domain`` by :func:`decompose.factor_bound`, after a direct check (sampling + IPOPT, no
    interval proof: a counterexample refutes whatever the lemmas say)."""
    G = g_fn(g, name)
    direct = decompose.timed(checkers.check_inequality, G, domain, prover=None)
    return decompose.factor_bound(G, factors, domain, conclusion=conclusion, direct=direct, **kw)


# ---------------------------------------------------------------------------
# simulations
def with_start(scenario, name, start, t_final=None, dt=None, tol=None, **changes):
    """``scenario`` renamed, from another start (and optionally horizon, step, tolerance)."""
    sim = scenario.sim
    sim = Sim(t_final or sim.t_final, dt or sim.dt, tol or sim.tol)
    return dataclasses.replace(scenario, name=name, start=tuple(float(s) for s in start), sim=sim, **changes)


def run_outcome(res):
    """A simulated run as a :class:`checkers.RunOutcome` (reached, stalled, clearance, details)."""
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


# ---------------------------------------------------------------------------
def F(label, expr, ref=None):
    """A :class:`Formula` named ``label`` (for the sheet), branch picked at ``ref``."""
    return Formula(label, fn("f_" + re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_"), expr), ref)
