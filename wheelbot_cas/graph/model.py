"""Unicycle kinematics and the paper's error systems, as CasADi Functions.

Every object here is built once, over SX symbols, with named inputs and outputs.
Singular-point conventions (documented in the README, "Singular points"):

* ``atan2(0, 0) = 0`` (CasADi and C99 convention), so the bearing α of eq. (3) is 0
  when the robot sits on the target.
* Angle errors are wrapped to [-π, π] by ``atan2(sin a, cos a)``; eq. (4) claims
  e_ψ ∈ [-π, π] but α − ψ is not wrapped as printed.
* ``u/d`` in eq. (5)/(12) uses ``max(d, EPS)`` so that d = 0 gives a finite value.
"""

from __future__ import annotations

from functools import cache

import casadi as ca

#: Regulariser used at singular points (d = 0, x_s = y_s = 0, χ = 0).
EPS = 1e-12


def wrap(angle):
    """Map an angle to [-π, π] (the range eq. (4) claims for e_ψ)."""
    return ca.atan2(ca.sin(angle), ca.cos(angle))


@cache
def unicycle() -> ca.Function:
    """Unicycle kinematics, eq. (1): ẋ = u cos ψ, ẏ = u sin ψ, ψ̇ = ω.

    Inputs ``q = (x, y, ψ)`` and ``v = (u, ω)``; output ``qdot``.
    """
    q = ca.SX.sym("q", 3)
    v = ca.SX.sym("v", 2)
    psi = q[2]
    qdot = ca.vertcat(v[0] * ca.cos(psi), v[0] * ca.sin(psi), v[1])
    return ca.Function("unicycle", [q, v], [qdot], ["q", "v"], ["qdot"])


@cache
def polar_coordinates() -> ca.Function:
    """Distance d (2), bearing α (3) and heading error e_ψ (4), wrapped to [-π, π].

    Inputs ``q = (x, y, ψ)`` and ``target = (x_p, y_p)``; outputs ``d``, ``alpha``,
    ``e_psi``.
    """
    q = ca.SX.sym("q", 3)
    target = ca.SX.sym("target", 2)
    dx = target[0] - q[0]
    dy = target[1] - q[1]
    d = ca.sqrt(dx**2 + dy**2)
    alpha = ca.atan2(dy, dx)
    e_psi = wrap(alpha - q[2])
    return ca.Function(
        "polar_coordinates",
        [q, target],
        [d, alpha, e_psi],
        ["q", "target"],
        ["d", "alpha", "e_psi"],
    )


def _polar_rates(d, e_psi, u, omega):
    """Right-hand side of eq. (5), with u/d regularised at d = 0."""
    d_dot = -u * ca.cos(e_psi)
    e_psi_dot = u / ca.fmax(d, EPS) * ca.sin(e_psi) - omega
    return d_dot, e_psi_dot


@cache
def polar_error() -> ca.Function:
    """Polar error system, eq. (5): ḋ = −u cos e_ψ, ė_ψ = (u/d) sin e_ψ − ω."""
    d, e_psi, u, omega = (ca.SX.sym(n) for n in ("d", "e_psi", "u", "omega"))
    d_dot, e_psi_dot = _polar_rates(d, e_psi, u, omega)
    return ca.Function(
        "polar_error",
        [d, e_psi, u, omega],
        [d_dot, e_psi_dot],
        ["d", "e_psi", "u", "omega"],
        ["d_dot", "e_psi_dot"],
    )


@cache
def extended_system() -> ca.Function:
    """Extended error system, eq. (12): state s = (d, e_ψ, z) with ż = e_ψ."""
    s = ca.SX.sym("s", 3)
    v = ca.SX.sym("v", 2)
    d_dot, e_psi_dot = _polar_rates(s[0], s[1], v[0], v[1])
    sdot = ca.vertcat(d_dot, e_psi_dot, s[1])
    return ca.Function("extended_system", [s, v], [sdot], ["s", "v"], ["sdot"])
