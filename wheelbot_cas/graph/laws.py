"""Control laws of the paper and of its comparison literature, as CasADi Functions.

Every law maps the robot state ``q = (x, y, ψ)`` (plus a controller state ``z``
where the law integrates) to the inputs ``(u, ω)``. Obstacle laws derive everything
from their potential: the gradient (x_s, y_s) = ∇V by automatic differentiation and
ψ̇_s from the Hessian of V along the motion. The paper's printed derivative formulas
((23), (26), (29), x_s1/y_s1, …) never drive a law.

Singular-point conventions: ``atan2(0, 0) = 0``; angle errors are wrapped to [-π, π];
ψ̇_s = (ẏ_s x_s − y_s ẋ_s)/max(x_s² + y_s², EPS), whose numerator vanishes with
x_s = y_s = 0, so ψ̇_s = 0 there.

Which laws there are, their gains, field keys and constraints: the records of
:data:`wheelbot_cas.graph.registry.LAW_SPECS` (this module only builds the Functions).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache

import casadi as ca

from wheelbot_cas.graph import fields
from wheelbot_cas.graph.model import EPS, polar_coordinates, wrap

PI = ca.pi


def _p(x, pi=PI):
    return (pi**2 - x**2) / pi**2


@cache
def p_function(pi_input: bool = False) -> ca.Function:
    """Heading weight p(x) = (π² − x²)/π², eq. (10); ``pi_input``: π is a second input ``pi``."""
    x = ca.SX.sym("x")
    if not pi_input:
        return ca.Function("p", [x], [_p(x)], ["x"], ["p"])
    pi = ca.SX.sym("pi")
    return ca.Function("p_pi", [x, pi], [_p(x, pi)], ["x", "pi"], ["p"])


def _scalars(*names):
    return [ca.SX.sym(n) for n in names]


@cache
def positioning(pi_input: bool = False) -> ca.Function:
    """Anti-saturation positioning law, eqs. (9)–(10).

    u = tanh[K₁ d p(e_ψ)] u_max,  ω = K_p sin e_ψ + K_i z,  ż = e_ψ (eq. (12)),
    with e_ψ wrapped to [-π, π]. ``pi_input``: π is a last input ``pi`` (for exact checks).
    """
    q, z, target = ca.SX.sym("q", 3), ca.SX.sym("z"), ca.SX.sym("target", 2)
    K1, Kp, Ki, u_max = _scalars("K1", "Kp", "Ki", "u_max")
    pi = ca.SX.sym("pi") if pi_input else PI
    d, _, e = polar_coordinates()(q, target)
    u = ca.tanh(K1 * d * _p(e, pi)) * u_max
    omega = Kp * ca.sin(e) + Ki * z
    ins, names = [q, z, target, K1, Kp, Ki, u_max], ["q", "z", "target", "K1", "Kp", "Ki", "u_max"]
    if pi_input:
        ins, names = [*ins, pi], [*names, "pi"]
    return ca.Function("positioning" + ("_pi" if pi_input else ""), ins, [u, omega, e], names, ["u", "omega", "z_dot"])


@cache
def ipc() -> ca.Function:
    """Switching law of [17] (Fabregas et al., "IPC"), reconstruction in EQUATIONS.md.

    e = wrap(α − ψ), p = (π − |e|)/π; u = u_max if p > 0.9 and d > K_r, else
    min(K₁ d p, u_max); u = 0 if d < K_r. ω = K_p sin e + K_i Σe, where the per-sample
    sum Σe (sample time T) is the state z with ż = e/T, so z(t) ≈ Σe.
    """
    q, z, target = ca.SX.sym("q", 3), ca.SX.sym("z"), ca.SX.sym("target", 2)
    K1, Kp, Ki, K_r, T, u_max = _scalars("K1", "Kp", "Ki", "K_r", "sample_time", "u_max")
    d, _, e = polar_coordinates()(q, target)
    p = (PI - ca.fabs(e)) / PI
    u_slow = ca.fmin(K1 * d * p, u_max)
    u = ca.if_else(d < K_r, 0, ca.if_else(ca.logic_and(p > 0.9, d > K_r), u_max, u_slow))
    omega = Kp * ca.sin(e) + Ki * z
    return ca.Function(
        "ipc",
        [q, z, target, K1, Kp, Ki, K_r, T, u_max],
        [u, omega, e / T],
        ["q", "z", "target", "K1", "Kp", "Ki", "K_r", "sample_time", "u_max"],
        ["u", "omega", "z_dot"],
    )


@cache
def villela() -> ca.Function:
    """Law of [16] (Villela et al.): ω = ω_max sin e_ψ; u = u_max min(d/K_r, 1)."""
    q, target = ca.SX.sym("q", 3), ca.SX.sym("target", 2)
    K_r, u_max, omega_max = _scalars("K_r", "u_max", "omega_max")
    d, _, e = polar_coordinates()(q, target)
    u = u_max * ca.fmin(d / K_r, 1)
    omega = omega_max * ca.sin(e)
    return ca.Function(
        "villela",
        [q, target, K_r, u_max, omega_max],
        [u, omega],
        ["q", "target", "K_r", "u_max", "omega_max"],
        ["u", "omega"],
    )


@cache
def siegwart() -> ca.Function:
    """Polar-coordinate law of [8] (Siegwart): v = k_ρ ρ, ω = k_α α + k_β β.

    ρ = d, α = wrap(atan2(Δy, Δx) − ψ), β = wrap(ψ_goal − ψ − α). When |α| > π/2
    the robot drives backwards: v = −k_ρ ρ and α is measured from the rear,
    α' = wrap(α − π) (β is unchanged by the flip).
    """
    q, target = ca.SX.sym("q", 3), ca.SX.sym("target", 2)
    k_rho, k_alpha, k_beta, psi_goal = _scalars("k_rho", "k_alpha", "k_beta", "psi_goal")
    rho, _, alpha = polar_coordinates()(q, target)
    beta = wrap(psi_goal - q[2] - alpha)
    backwards = ca.fabs(alpha) > PI / 2
    alpha_eff = ca.if_else(backwards, wrap(alpha - PI), alpha)
    u = ca.if_else(backwards, -1, 1) * k_rho * rho
    omega = k_alpha * alpha_eff + k_beta * beta
    return ca.Function(
        "siegwart",
        [q, target, k_rho, k_alpha, k_beta, psi_goal],
        [u, omega],
        ["q", "target", "k_rho", "k_alpha", "k_beta", "psi_goal"],
        ["u", "omega"],
    )


_GRADIENT_OUTPUTS = ["u", "omega", "V", "grad_V", "psi_s", "e_psi_s"]


def law_from_derivatives(psi, grad, hess, K1, Ks, u_max, pi):
    """(u, ω, ψ_s, e_ψs) of the law (22)–(24) from the heading ψ, ∇V and ∇²V: every gradient law's construction.

    Parameters
    ----------
    psi : SX
        The heading ψ.
    grad, hess : SX
        ∇V = (x_s, y_s) (2×1) and ∇²V (2×2; ẏ_s is read through its (1, 0) entry).
    K1, Ks, u_max, pi : SX or float
        The gains of (22) and π (a symbol for exact checks).

    Returns
    -------
    tuple of SX
        u, ω, ψ_s = atan2(y_s, x_s) (24), e_ψs = wrap(ψ_s − ψ) (28).
    """
    xs, ys = grad[0], grad[1]
    ds2 = xs**2 + ys**2
    psi_s = ca.atan2(ys, xs)
    e = wrap(psi_s - psi)
    u = -ca.tanh(K1 * ca.sqrt(ds2) * _p(e, pi)) * u_max  # the potential's π, if an input
    grad_dot = ca.mtimes(hess, ca.vertcat(u * ca.cos(psi), u * ca.sin(psi)))
    psi_s_dot = (grad_dot[1] * xs - ys * grad_dot[0]) / ca.fmax(ds2, EPS)
    omega = psi_s_dot + Ks * ca.tanh(e)
    return u, omega, psi_s, e


@cache
def gradient_law_on_derivatives() -> ca.Function:
    """The law (22)–(24) with ∇V and ∇²V as inputs: (ψ, grad_V, hess_V, K1, Ks, u_max, pi) -> (u, ω, ψ_s, e_ψs).

    The same construction as every gradient law's outputs (:func:`_gradient_law`), for the checks of
    eq. (30) in the variables ∇V, ∇²V (``hess_V`` is a full 2×2 input: the law reads its (1, 0) entry
    for ẏ_s).
    """
    psi, grad, hess = ca.SX.sym("psi"), ca.SX.sym("grad_V", 2), ca.SX.sym("hess_V", 2, 2)
    K1, Ks, u_max, pi = _scalars("K1", "Ks", "u_max", "pi")
    return ca.Function(
        "gradient_law_on_derivatives",
        [psi, grad, hess, K1, Ks, u_max, pi],
        list(law_from_derivatives(psi, grad, hess, K1, Ks, u_max, pi)),
        ["psi", "grad_V", "hess_V", "K1", "Ks", "u_max", "pi"],
        ["u", "omega", "psi_s", "e_psi_s"],
    )


def _gradient_law(name, potential: ca.Function, fixed: dict[str, ca.SX], with_hessian: bool = False) -> ca.Function:
    """Law (22)–(24) on a potential V(q, …): the structure shared by the obstacle laws.

    (x_s, y_s) = ∇V (the derived counterpart of (23)), ψ_s = atan2(y_s, x_s) (24),
    e_ψs = wrap(ψ_s − ψ) (28),
    u = −tanh[K₁ √(x_s² + y_s²) p(e_ψs)] u_max,
    ω = ψ̇_s + K_s tanh(e_ψs), ψ̇_s = (ẏ_s x_s − y_s ẋ_s)/(x_s² + y_s²)   (22),
    with (ẋ_s, ẏ_s) = ∇²V · (u cos ψ, u sin ψ). ``with_hessian``: a last output ``hess_V``, the
    ∇²V node the law's ω is computed through (the other outputs are the same expressions).
    """
    q = ca.SX.sym("q", 3)
    K1, Ks, u_max = _scalars("K1", "Ks", "u_max")
    pot_inputs = {"q": q[:2], **fixed}
    V = potential.call(pot_inputs)[potential.name_out(0)]
    grad = ca.gradient(V, q[:2])
    hess, _ = ca.hessian(V, q[:2])
    u, omega, psi_s, e = law_from_derivatives(q[2], grad, hess, K1, Ks, u_max, fixed.get("pi", PI))
    names = ["q", *fixed.keys(), "K1", "Ks", "u_max"]
    outs, out_names = [u, omega, V, grad, psi_s, e], _GRADIENT_OUTPUTS
    if with_hessian:
        outs, out_names = [*outs, hess], [*out_names, "hess_V"]
    return ca.Function(name, [q, *fixed.values(), K1, Ks, u_max], outs, names, out_names)


def _potential_symbols(potential: ca.Function) -> dict[str, ca.SX]:
    """Fresh symbols for every input of ``potential`` except the position ``q``."""
    return {
        potential.name_in(i): ca.SX.sym(potential.name_in(i), potential.sparsity_in(i))
        for i in range(potential.n_in())
        if potential.name_in(i) != "q"
    }


@lru_cache(maxsize=None, typed=True)  # typed: True is not 1, 1.0 is not 1 (validated, not cached)
def avoidance(n: int, m: int, pi_input: bool = False) -> ca.Function:
    """Anti-saturation obstacle-avoidance law, eqs. (22)–(24), on the BLF (21).

    ``n`` is the switch order of (19), ``m`` the number of obstacles; ``pi_input``: π is an
    input ``pi`` (after ``chi_b``), for checks that need π exactly.
    """
    V = fields.blf(n, m, pi_input)
    return _gradient_law(f"avoidance_n{n}_m{m}" + ("_pi" if pi_input else ""), V, _potential_symbols(V))


@lru_cache(maxsize=None, typed=True)  # typed: True is not 1, 1.0 is not 1 (validated, not cached)
def avoidance_with_hessian(n: int, m: int, pi_input: bool = False) -> ca.Function:
    """:func:`avoidance` with a last output ``hess_V``: the Hessian ∇²V that its ω is computed through.

    A separate Function for the checks (eq. (30) cut at ∇V, ∇²V); the outputs it shares with
    :func:`avoidance` are the same expressions (the law itself is unchanged).
    """
    V = fields.blf(n, m, pi_input)
    name = f"avoidance_n{n}_m{m}" + ("_pi" if pi_input else "") + "_hess"
    return _gradient_law(name, V, _potential_symbols(V), with_hessian=True)


@lru_cache(maxsize=None, typed=True)  # typed: True is not 1, 1.0 is not 1 (validated, not cached)
def apf(m: int) -> ca.Function:
    """Traditional APF law of Fig. 13: the structure of (22) on the classic field (6)+(7)."""
    U = fields.apf_potential(m)
    return _gradient_law(f"apf_m{m}", U, _potential_symbols(U))


@lru_cache(maxsize=None, typed=True)  # typed: True is not 1, 1.0 is not 1 (validated, not cached)
def gaussian(m: int) -> ca.Function:
    """Law (22) on the hard-switched Gaussian field (18), the comparison of Fig. 10."""
    V = fields.gaussian_potential(m)
    return _gradient_law(f"gaussian_m{m}", V, _potential_symbols(V))


@dataclass(frozen=True)
class GainConstraint:
    """One gain constraint of a law: ``margin(gains, u_max, omega_max) > 0`` (or ≥ 0).

    ``margin`` is a Function whose inputs are the gain names plus ``u_max`` and
    ``omega_max``; ``key`` is the gain the scenario error names.
    """

    equation: str
    key: str
    text: str
    strict: bool
    margin: ca.Function


def _constraint(name, equation, key, text, strict, expr, syms):
    f = ca.Function(name, list(syms.values()), [expr], list(syms), ["margin"])
    return GainConstraint(equation, key, text, strict, f)


@cache
def positioning_constraints() -> tuple[GainConstraint, ...]:
    """The gain constraints (11) of the positioning law (9)–(10): 0 < u_max K₁ < K_p, K_p + √K_i π < ω_max."""
    syms = {n: ca.SX.sym(n) for n in ("K1", "Kp", "Ki", "u_max", "omega_max")}
    K1, Kp, Ki, u_max, omega_max = syms.values()
    return (
        _constraint("eq11_a", "(11)", "gains.K1", "u_max*K1 < Kp", True, Kp - u_max * K1, syms),
        _constraint(
            "eq11_b",
            "(11)",
            "gains.Kp",
            "Kp + sqrt(Ki)*pi < omega_max",
            True,
            omega_max - (Kp + ca.sqrt(Ki) * PI),
            syms,
        ),
    )


@cache
def field_law_constraints() -> tuple[GainConstraint, ...]:
    """The gain constraint (25) of the obstacle laws (22): K₁ u_max ≤ ω_max (K_s > 0 is a sign condition)."""
    syms = {n: ca.SX.sym(n) for n in ("K1", "u_max", "omega_max")}
    K1, u_max, omega_max = syms.values()
    return (_constraint("eq25", "(25)", "gains.K1", "K1*u_max <= omega_max", False, omega_max - K1 * u_max, syms),)


@cache
def siegwart_constraints() -> tuple[GainConstraint, ...]:
    """The local stability condition of [8], k_α − k_ρ > 0 (k_ρ > 0, k_β < 0 are sign conditions)."""
    syms = {n: ca.SX.sym(n) for n in ("k_rho", "k_alpha")}
    k_rho, k_alpha = syms.values()
    return (_constraint("siegwart", "[8]", "gains.k_alpha", "k_alpha - k_rho > 0", True, k_alpha - k_rho, syms),)
