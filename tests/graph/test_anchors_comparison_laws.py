"""Anchors of the comparison laws: the graph's ipc, villela, siegwart, apf and gaussian Functions at
hand-computed points of their definitions as EQUATIONS.md writes them ("The comparison laws", and
Figs. 10 / 13 for the field laws).

These laws are not printed by the paper, but the figures compare against them, so a wrong one is a wrong
figure. Each expected value is worked out in the comment or with mpmath from the written definition — a
test value, not a second implementation. Parameters are chosen off 0, 1 and 2 and distinct from each
other, so that a swapped gain, a dropped factor or a wrong power shows.
"""

from __future__ import annotations

import casadi as ca
import pytest

from tests.graph.test_anchors import MP, PI, _out, assert_gradient_law_is_printed, close, wrap
from wheelbot_cas.graph import laws

# robot at the origin, target (3, 4): d = 5 exactly, bearing α = atan2(4, 3) (sin α = 4/5, cos α = 3/5)
ALPHA = MP.atan2(4, 3)
ROBOT_AT_0 = [0.0, 0.0]
TARGET = ca.DM([3.0, 4.0])


# ---------------------------------------------------------------------------- [17] IPC
# e = wrap(α − ψ), p = (π − |e|)/π; u = u_max if p > 0.9 and d > K_r, else min(K₁ d p, u_max);
# u = 0 if d < K_r; ω = K_p sin e + K_i z (z the per-sample sum Σe, ż = e/T)
IPC = dict(K1=0.013, Kp=0.75, Ki=0.031, K_r=0.025, T=0.05, u_max=0.05)


def _ipc(psi, z, K_r=IPC["K_r"], K1=IPC["K1"]):
    g = IPC
    return _out(laws.ipc(), ca.DM([*ROBOT_AT_0, psi]), z, TARGET, K1, g["Kp"], g["Ki"], K_r, g["T"], g["u_max"])


def test_ipc_slow_branch_is_k1_d_p_below_u_max():
    # ψ = 0: e = α = 0.9273, p = (π − α)/π = 0.7048 ≤ 0.9: u = min(0.013·5·0.7048, 0.05) = 0.0458
    u, omega, z_dot = _ipc(0.0, 0.4)
    p = (PI - ALPHA) / PI
    assert 0.013 * 5 * p < 0.05  # the unclamped branch
    assert close(u, 0.013 * 5 * p, rel=1e-13)
    assert close(omega, MP.mpf(0.75) * MP.mpf(4) / 5 + MP.mpf(0.031) * MP.mpf(0.4), rel=1e-13)
    assert close(z_dot, ALPHA / MP.mpf(0.05), rel=1e-13)


def test_ipc_slow_branch_clamps_at_u_max():
    # K₁ = 0.5: K₁ d p = 1.76 > u_max: u = u_max = 0.05
    assert _ipc(0.0, 0.0, K1=0.5)[0] == 0.05


def test_ipc_fast_branch_when_p_above_0_9_and_d_above_k_r():
    # ψ = α − 0.2: e = 0.2, p = (π − 0.2)/π = 0.936 > 0.9 and d = 5 > K_r: u = u_max (not K₁ d p = 0.061)
    psi = float(ALPHA - MP.mpf("0.2"))
    u, omega, z_dot = _ipc(psi, -0.3)
    e = ALPHA - MP.mpf(psi)
    assert u == 0.05
    assert close(omega, MP.mpf(0.75) * MP.sin(e) + MP.mpf(0.031) * MP.mpf(-0.3), rel=1e-13)
    assert close(z_dot, e / MP.mpf(0.05), rel=1e-12)
    # the same heading with d = K_r exactly (K_r = 5): neither d < K_r nor d > K_r, so the slow branch
    # min(K₁ d p, u_max), with K₁ = 0.009 below the clamp: 0.009·5·0.936 = 0.0421
    u_edge = _ipc(psi, 0.0, K_r=5.0, K1=0.009)[0]
    assert close(u_edge, MP.mpf(0.009) * 5 * (PI - e) / PI, rel=1e-12)
    # d < K_r (K_r = 5.5): stopped, whatever the heading
    assert _ipc(psi, 0.0, K_r=5.5)[0] == 0.0 and _ipc(0.0, 0.0, K_r=5.5)[0] == 0.0


def test_ipc_heading_error_is_wrapped():
    # ψ = −3: α − ψ = 3.927 > π, wrapped to 3.927 − 2π = −2.356; p = (π − 2.356)/π = 0.25
    u, omega, z_dot = _ipc(-3.0, 0.0)
    e = wrap(ALPHA + 3)
    assert e < 0 and close(z_dot, e / MP.mpf(0.05), rel=1e-12)
    assert close(u, 0.013 * 5 * (PI - abs(e)) / PI, rel=1e-12)
    assert close(omega, MP.mpf(0.75) * MP.sin(e), rel=1e-12)


# ---------------------------------------------------------------------------- [16] Villela
# ω = ω_max sin(e_ψ); u = u_max if d > K_r else u_max d/K_r
@pytest.mark.parametrize(("K_r", "u_factor"), [(2.5, 1), (8.0, MP.mpf(5) / 8), (5.0, 1)])
def test_villela(K_r, u_factor):
    u_max, omega_max, psi = 0.3, 1.7, 0.4
    u, omega = _out(laws.villela(), ca.DM([*ROBOT_AT_0, psi]), TARGET, K_r, u_max, omega_max)
    # d = 5: above K_r = 2.5 → u_max; below K_r = 8 → u_max·5/8; at K_r = 5 both forms give u_max
    assert close(u, MP.mpf(u_max) * u_factor, rel=1e-13)
    assert close(omega, MP.mpf(omega_max) * MP.sin(ALPHA - MP.mpf(psi)), rel=1e-13)


# ---------------------------------------------------------------------------- [8] Siegwart
# ρ = d, α = wrap(atan2(Δy, Δx) − ψ), β = wrap(ψ_goal − ψ − α); v = k_ρ ρ, ω = k_α α + k_β β;
# for |α| > π/2 backwards: v = −k_ρ ρ and α' = wrap(α − π) in ω (β unchanged)
SIEGWART = dict(k_rho=0.3, k_alpha=0.8, k_beta=-0.15, psi_goal=0.5)


@pytest.mark.parametrize("psi", [0.0, 1.2, -0.5])
def test_siegwart_forwards(psi):
    g = SIEGWART
    u, omega = _out(laws.siegwart(), ca.DM([*ROBOT_AT_0, psi]), TARGET, *g.values())
    alpha = wrap(ALPHA - MP.mpf(psi))
    beta = wrap(MP.mpf(g["psi_goal"]) - MP.mpf(psi) - alpha)
    assert abs(alpha) < PI / 2
    assert close(u, MP.mpf(g["k_rho"]) * 5, rel=1e-13)
    assert close(omega, MP.mpf(g["k_alpha"]) * alpha + MP.mpf(g["k_beta"]) * beta, rel=1e-12)


@pytest.mark.parametrize("psi", [3.0, -2.0])
def test_siegwart_backwards(psi):
    # ψ = 3: α = wrap(0.927 − 3) = −2.073, |α| > π/2: v = −k_ρ·5, α' = wrap(−2.073 − π) = 1.069
    g = SIEGWART
    u, omega = _out(laws.siegwart(), ca.DM([*ROBOT_AT_0, psi]), TARGET, *g.values())
    alpha = wrap(ALPHA - MP.mpf(psi))
    beta = wrap(MP.mpf(g["psi_goal"]) - MP.mpf(psi) - alpha)
    assert abs(alpha) > PI / 2
    assert close(u, -MP.mpf(g["k_rho"]) * 5, rel=1e-13)
    assert close(omega, MP.mpf(g["k_alpha"]) * wrap(alpha - PI) + MP.mpf(g["k_beta"]) * beta, rel=1e-12)


# ------------------------------------------------------------- the field laws of Figs. 10 and 13
GAINS = dict(K1=0.37, Ks=1.7, u_max=0.45)


@pytest.mark.parametrize(("q", "psi"), [((4.6, 3.5), 0.3), ((2.0, 5.0), -2.4)])
def test_apf_law_is_22_on_the_fields_6_and_7(q, psi):
    # U = ½ µ ‖q − q_g‖² (6) + ½ β (1/χ − 1/δ₀)² for χ ≤ δ₀ (7), obstacle (4, 4): χ = 0.781 and 2.236 < δ₀
    target, mu, obstacle, beta, delta0 = (0.5, -1.0), 0.6, (4.0, 4.0), 3.0, 2.4

    def U(x, y):
        chi = MP.sqrt((x - obstacle[0]) ** 2 + (y - obstacle[1]) ** 2)
        rep = MP.mpf(beta) / 2 * (1 / chi - 1 / MP.mpf(delta0)) ** 2 if chi <= delta0 else 0
        return MP.mpf(mu) / 2 * ((x - target[0]) ** 2 + (y - target[1]) ** 2) + rep

    f = laws.apf(1)
    res = f(ca.DM([*q, psi]), ca.DM(target), mu, ca.DM(obstacle), beta, delta0, *GAINS.values())
    assert close(float(res[2]), U(MP.mpf(q[0]), MP.mpf(q[1])), rel=1e-12)
    assert_gradient_law_is_printed(res, U, q, MP.mpf(psi), *GAINS.values())


@pytest.mark.parametrize(("q", "psi"), [((4.6, 3.5), 0.3), ((5.2, 5.9), 2.9)])
def test_gaussian_law_is_22_on_the_field_18(q, psi):
    # V = ½‖q − q_p‖² + β e^{−χ²/δ} for χ ≤ δ₀ (18), obstacle (4, 4): χ² = 0.61 and 5.05 < δ₀² = 5.76
    target, obstacle, beta, delta, delta0 = (0.5, -1.0), (4.0, 4.0), 37.0, 0.8, 2.4

    def V(x, y):
        chi2 = (x - obstacle[0]) ** 2 + (y - obstacle[1]) ** 2
        rep = MP.mpf(beta) * MP.exp(-chi2 / MP.mpf(delta)) if chi2 <= MP.mpf(delta0) ** 2 else 0
        return ((x - target[0]) ** 2 + (y - target[1]) ** 2) / 2 + rep

    f = laws.gaussian(1)
    res = f(ca.DM([*q, psi]), ca.DM(target), ca.DM(obstacle), beta, delta, delta0, *GAINS.values())
    assert close(float(res[2]), V(MP.mpf(q[0]), MP.mpf(q[1])), rel=1e-12)
    assert_gradient_law_is_printed(res, V, q, MP.mpf(psi), *GAINS.values())
