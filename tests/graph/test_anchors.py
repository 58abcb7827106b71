"""Anchors: the graph's Functions at hand-computed points of the paper's printed definitions.

Each expected value is worked out from the formula *as printed* (EQUATIONS.md of the paper),
by hand (the working in the comment) or with mpmath from the printed expression — a test
value, not a second implementation of the law. These are what catch a wrong graph: the
C-vs-VM and golden-file tests put the same graph on both sides.
"""

from __future__ import annotations

import casadi as ca
import mpmath
import pytest

from wheelbot_cas.graph import fields, laws, model

MP = mpmath.MPContext()  # a context of our own: the global mpmath precision is other tests' business
MP.dps = 40
PI = MP.pi


def _out(f: ca.Function, *args) -> list[float]:
    res = f(*args)
    res = res if isinstance(res, tuple | list) else [res]
    return [float(v) for r in res for v in ca.DM(r).full().ravel()]


def close(got: float, want, rel: float = 1e-14, abs_: float = 1e-15) -> bool:
    """Within a few ulp of the exact value (double evaluation of a short formula)."""
    return abs(got - float(want)) <= rel * abs(float(want)) + abs_


# ---------------------------------------------------------------------------- (1)
def test_eq1_unicycle():
    # ẋ = u cos ψ, ẏ = u sin ψ, ψ̇ = ω at ψ = π/3, u = 0.5, ω = 0.2: (0.25, 0.5·√3/2, 0.2)
    xd, yd, pd = _out(model.unicycle(), ca.DM([1.0, 2.0, float(PI / 3)]), ca.DM([0.5, 0.2]))
    assert close(xd, 0.25) and close(yd, MP.sqrt(3) / 4) and pd == 0.2


# ---------------------------------------------------------------------------- (2)-(4)
def test_eq2_to_4_distance_bearing_and_wrapped_heading_error():
    # robot (1, 1), target (4, 5): d = √(3² + 4²) = 5, α = atan2(4, 3), e_ψ = α − ψ with ψ = 0.25
    d, alpha, e = _out(model.polar_coordinates(), ca.DM([1.0, 1.0, 0.25]), ca.DM([4.0, 5.0]))
    assert d == 5.0 and close(alpha, MP.atan2(4, 3)) and close(e, MP.atan2(4, 3) - MP.mpf(0.25))
    # e_ψ wrapped to (−π, π]: α = atan2(−1e-3, −1) ≈ −π + 1e-3, ψ = 3: α − ψ ≈ −6.14 → +0.1426…
    _, alpha, e = _out(model.polar_coordinates(), ca.DM([0.0, 0.0, 3.0]), ca.DM([-1.0, -1e-3]))
    want = MP.atan2(-1e-3, -1) - 3 + 2 * PI
    assert close(alpha, MP.atan2(-1e-3, -1)) and close(e, want, rel=1e-13)


# ---------------------------------------------------------------------------- (5)
def test_eq5_polar_error_dynamics():
    # ḋ = −u cos e_ψ, ė_ψ = (u/d) sin e_ψ − ω at d = 2, e_ψ = π/6, u = 1, ω = 0.3: (−√3/2, 1/4 − 0.3)
    dd, ed = _out(model.polar_error(), 2.0, float(PI / 6), 1.0, 0.3)
    assert close(dd, -MP.sqrt(3) / 2) and close(ed, MP.mpf(0.25) - MP.mpf(0.3), rel=1e-13)


# ---------------------------------------------------------------------------- (6), (7)
def test_eq6_attractive_potential():
    # φ_f = ½ µ ‖q − q_g‖² with ‖(1, 2) − (4, 6)‖ = 5, µ = 2: ½·2·25 = 25
    assert _out(fields.attractive(), ca.DM([1.0, 2.0]), ca.DM([4.0, 6.0]), 2.0) == [25.0]


def test_eq7_khatib_repulsive_potential():
    f = fields.khatib_repulsive()
    # χ = 0.5 ≤ δ₀ = 1, β = 2: ½·2·(1/0.5 − 1/1)² = 1
    assert _out(f, 0.5, 2.0, 1.0) == [1.0]
    # χ = 0.25, β = 3, δ₀ = 2: ½·3·(4 − 0.5)² = 18.375
    assert _out(f, 0.25, 3.0, 2.0) == [18.375]
    # χ > δ₀: 0; χ = δ₀: (1/δ₀ − 1/δ₀)² = 0
    assert _out(f, 2.0, 2.0, 1.0) == [0.0] and _out(f, 1.0, 2.0, 1.0) == [0.0]


# ---------------------------------------------------------------------------- (9), (10)
def test_eq10_p():
    p = laws.p_function()
    # p(x) = (π² − x²)/π²: p(0) = 1, p(±π) = 0, p(π/2) = 3/4, p(1) = 1 − 1/π²
    assert _out(p, 0.0) == [1.0]
    assert abs(_out(p, float(PI))[0]) < 1e-15 and abs(_out(p, -float(PI))[0]) < 1e-15
    assert close(_out(p, float(PI / 2))[0], 0.75)
    assert close(_out(p, 1.0)[0], 1 - 1 / PI**2)
    # not the mutant (π² − x²)/(π² + x²): at x = 2 that is 0.423…, the print gives 1 − 4/π² = 0.594…
    assert close(_out(p, 2.0)[0], 1 - 4 / PI**2)


def test_eq9_positioning_law():
    # robot (0, 0), ψ = 0, target (3, 4): d = 5, e_ψ = α = atan2(4, 3), sin α = 4/5
    # u = tanh[K1 d p(e_ψ)] u_max;  ω = Kp sin e_ψ + Ki z (z = ∫ e_ψ);  ż = e_ψ
    K1, Kp, Ki, u_max, z = 0.2, 0.75, 0.01, 0.05, 0.5
    a = MP.atan2(4, 3)
    u, w, zd = _out(laws.positioning(), ca.DM([0.0, 0.0, 0.0]), z, ca.DM([3.0, 4.0]), K1, Kp, Ki, u_max)
    assert close(u, MP.tanh(K1 * 5 * (PI**2 - a**2) / PI**2) * u_max, rel=1e-13)
    assert close(w, Kp * MP.mpf(4) / 5 + Ki * z, rel=1e-13)
    assert close(zd, a)


# ---------------------------------------------------------------------------- (18)-(21)
def test_eq18_gaussian_repulsive_hard_switched():
    f = fields.gaussian_repulsive()
    # g_r = β e^{−χ²/δ} for χ ≤ δ₀: χ = 1, β = 100, δ = 1 (the Gaussian width), δ₀ = 2: 100/e
    assert close(_out(f, 1.0, 100.0, 1.0, 2.0)[0], 100 * MP.exp(-1))
    assert _out(f, 3.0, 100.0, 1.0, 2.0) == [0.0]


@pytest.mark.parametrize("n", [1, 2, 3])
def test_eq19_switch_h(n):
    h = fields.switch_h(n)
    chi_a, chi_b = 2.0, 1.0
    assert _out(h, 0.5, chi_a, chi_b) == [1.0] and _out(h, chi_b, chi_a, chi_b) == [1.0]
    assert _out(h, 2.5, chi_a, chi_b) == [0.0] and abs(_out(h, chi_a, chi_a, chi_b)[0]) < 1e-15
    # χ² = 2.5: ϖ = (π/2)(2.5 − 1)/(4 − 1) = π/4, h = cosⁿ[(π/2) sinⁿ(π/4)]; n = 2: cos²(π/4) = 1/2
    chi = MP.sqrt(MP.mpf(2.5))
    want = MP.cos(PI / 2 * MP.sin(PI / 4) ** n) ** n
    assert close(_out(h, float(chi), chi_a, chi_b)[0], want, rel=1e-13)
    if n == 2:
        assert close(_out(h, float(chi), chi_a, chi_b)[0], 0.5, rel=1e-13)
    # off Table 1's χ_a = 2 (where χ_a² = 2χ_a): χ_a = 3, χ_b = 1, χ² = 5: ϖ = (π/2)(5 − 1)/(9 − 1) = π/4 again
    assert close(_out(h, float(MP.sqrt(5)), 3.0, 1.0)[0], want, rel=1e-13)
    assert _out(h, 1.0, 3.0, 1.0) == [1.0] and _out(h, 3.5, 3.0, 1.0) == [0.0]


def _printed_field(q, obstacles, beta, delta, chi_a, chi_b, n, pi=PI):
    """(20) as printed: Σᵢ βᵢ e^{−χᵢ²/δᵢ} h(χᵢ), with (19) as printed (mpmath).

    ``delta``: one δ for every obstacle or one per obstacle; ``pi``: the number written for π.
    """
    deltas = list(delta) if isinstance(delta, list | tuple) else [delta] * len(obstacles)
    total = MP.mpf(0)
    for (ox, oy), b, dl in zip(obstacles, beta, deltas, strict=True):
        c2 = (MP.mpf(q[0]) - ox) ** 2 + (MP.mpf(q[1]) - oy) ** 2
        if c2 <= MP.mpf(chi_b) ** 2:
            h = 1
        elif c2 >= MP.mpf(chi_a) ** 2:
            h = 0
        else:
            varpi = pi / 2 * (c2 - MP.mpf(chi_b) ** 2) / (MP.mpf(chi_a) ** 2 - MP.mpf(chi_b) ** 2)
            h = MP.cos(pi / 2 * MP.sin(varpi) ** n) ** n
        total += b * MP.exp(-c2 / dl) * h
    return total


def test_eq20_field_and_eq21_blf():
    obstacles, beta, delta, chi_a, chi_b = [(4.0, 4.0), (0.0, 9.0)], [3.0, 100.0], 0.5, 2.0, 1.0
    q = (4.0 + float(MP.sqrt(2.5)), 4.0)  # χ₁² = 2.5 (in the band), χ₂ far away (h = 0)
    args = (ca.DM(q), ca.DM(obstacles).T, ca.DM(beta).T, ca.DM([delta, delta]).T, chi_a, chi_b)
    want = _printed_field(q, obstacles, beta, delta, chi_a, chi_b, 2)  # n = 2: 3 e^{−5}·½
    assert close(_out(fields.field(2, 2), *args)[0], want, rel=1e-12)
    assert close(float(want), 1.5 * MP.exp(-5), rel=1e-12)
    # (21): V = ‖q − target‖²/2 + (20), target (1, −2)
    blf = fields.blf(2, 2)
    V = _out(blf, ca.DM(q), ca.DM([1.0, -2.0]), *args[1:])[0]
    assert close(V, ((q[0] - 1) ** 2 + (q[1] + 2) ** 2) / 2 + want, rel=1e-12)


# ---------------------------------------------------------------------------- (22)-(24)
def wrap(a):
    """An angle wrapped to (−π, π], like every angle error of the paper ((4): e ∈ [−π, π])."""
    return a - 2 * PI * MP.floor((a + PI) / (2 * PI))


def printed_gradient_law(V, q, psi, K1, Ks, u_max):
    """(22)–(24) as printed on a potential V(x, y) written with mpmath: (x_s, y_s) = ∇V and the Hessian of V by
    mpmath differentiation; (u, ω, ψ_s)."""
    x, y = MP.mpf(q[0]), MP.mpf(q[1])
    xs, ys = MP.diff(V, (x, y), (1, 0)), MP.diff(V, (x, y), (0, 1))
    psi_s = MP.atan2(ys, xs)
    e = wrap(psi_s - psi)  # e_ψs = ψ_s − ψ (28)
    u = -MP.tanh(K1 * MP.sqrt(xs**2 + ys**2) * (PI**2 - e**2) / PI**2) * u_max
    # ẋ_s, ẏ_s: the time derivative of ∇V along q̇ = (u cos ψ, u sin ψ): the Hessian of V times q̇
    vx, vy = u * MP.cos(psi), u * MP.sin(psi)
    Hxx = MP.diff(V, (x, y), (2, 0))
    Hxy = MP.diff(V, (x, y), (1, 1))
    Hyy = MP.diff(V, (x, y), (0, 2))
    xsd, ysd = Hxx * vx + Hxy * vy, Hxy * vx + Hyy * vy
    omega = (ysd * xs - ys * xsd) / (xs**2 + ys**2) + Ks * MP.tanh(e)
    return u, omega, psi_s


def assert_gradient_law_is_printed(res, V, q, psi, K1, Ks, u_max):
    """A gradient law's u, ω, ψ_s (its outputs 0, 1, 4 in ``res``) are the printed (22)–(24) on V at (q, ψ)."""
    u, omega, psi_s = (float(res[i]) for i in (0, 1, 4))
    want_u, want_omega, want_psi_s = printed_gradient_law(V, q, psi, K1, Ks, u_max)
    assert close(psi_s, want_psi_s, rel=1e-11, abs_=1e-12)
    assert close(u, want_u, rel=1e-10, abs_=1e-14)
    assert close(omega, want_omega, rel=1e-9, abs_=1e-12)


def _check_avoidance(q, psi, target, obstacle, beta, delta, chi_a, chi_b, n, K1, Ks, u_max):
    """laws.avoidance at (q, ψ) against (22)–(24) as printed on the printed (21), one obstacle."""

    def V(x, y):
        return ((x - target[0]) ** 2 + (y - target[1]) ** 2) / 2 + _printed_field(
            (x, y), [obstacle], [beta], delta, chi_a, chi_b, n
        )

    f = laws.avoidance(n, 1)
    res = f(ca.DM([q[0], q[1], psi]), ca.DM(target), ca.DM(obstacle), beta, delta, chi_a, chi_b, K1, Ks, u_max)
    assert_gradient_law_is_printed(res, V, q, psi, K1, Ks, u_max)


@pytest.mark.parametrize(
    "q, psi",
    # away from the breakpoints χ_b, χ_a, where V's Hessian jumps for n = 1 (MP.diff would straddle them)
    [((-3.0, 5.0), 0.0), ((4.0 + 1.3, 4.0 + 0.6), 2.0), ((4.0 - 0.2, 4.0 + 1.5), -1.0), ((4.3, 3.6), 0.5)],
    ids=["outside-every-field", "in-the-band", "band-heading-error-wrapped", "inside-chi-b"],
)
def test_eq22_to_24_avoidance_law(q, psi):
    # Table 1: target (0, 0), obstacle (4, 4), β = 100, δ = 1, χ_a = 2, χ_b = 1, n = 1, K1 = 0.1, K_s = 1, u_max = 0.2
    _check_avoidance(q, psi, (0.0, 0.0), (4.0, 4.0), 100, 1, 2, 1, 1, 0.1, 1, 0.2)


# ------------------------------------------------- (19)-(24) off the parameter values 0, 1 and 2
# Table 1's χ_b = 1 hides every exponent of χ_b (χ_b² = χ_b³ = 1), and δ = 1, K1 = 1 hide
# a missing factor: the anchors below use parameters where no power or product coincides
# (a seed-3 survivor of fields._h_of_chi2 wrote χ_b³ for χ_b² and passed every test at χ_b = 1).
GENERIC = dict(chi_a=2.3, chi_b=0.7)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_eq19_switch_h_off_chi_b_one(n):
    chi_a, chi_b = GENERIC["chi_a"], GENERIC["chi_b"]
    h = fields.switch_h(n)
    # χ = 1.7: ϖ = (π/2)(2.89 − 0.49)/(5.29 − 0.49) = (π/2)(2.4/4.8) = π/4, h = cosⁿ[(π/2) sinⁿ(π/4)]
    want = MP.cos(PI / 2 * MP.sin(PI / 4) ** n) ** n
    assert close(_out(h, 1.7, chi_a, chi_b)[0], want, rel=1e-13)
    # χ = 1.2: ϖ = (π/2)(1.44 − 0.49)/4.8 = (π/2)(0.95/4.8)
    want = MP.cos(PI / 2 * MP.sin(PI / 2 * MP.mpf("0.95") / MP.mpf("4.8")) ** n) ** n
    assert close(_out(h, 1.2, chi_a, chi_b)[0], want, rel=1e-13)
    # the breakpoints are χ_b and χ_a themselves: 1 up to χ_b, 0 from χ_a
    assert _out(h, 0.69, chi_a, chi_b) == [1.0] and _out(h, chi_b, chi_a, chi_b) == [1.0]
    assert _out(h, 2.31, chi_a, chi_b) == [0.0] and _out(h, -2.31, chi_a, chi_b) == [0.0]
    assert 0.0 < _out(h, 0.71, chi_a, chi_b)[0] < 1.0 and 0.0 < _out(h, 2.29, chi_a, chi_b)[0] < 1.0


def test_eq20_field_and_eq21_blf_off_the_unit_parameters():
    # two obstacles both in the band, each with its own β and δ, n = 3, χ_a = 2.3, χ_b = 0.7
    obstacles, beta, delta, n = [(4.0, 4.0), (5.5, 3.0)], [3.0, 7.0], [0.8, 2.5], 3
    q = (4.0 + 1.2, 4.0 + 0.5)  # χ₁² = 1.69, χ₂² = 0.09 + 2.25 = 2.34: both in (0.49, 5.29)
    args = (ca.DM(q), ca.DM(obstacles).T, ca.DM(beta).T, ca.DM(delta).T, GENERIC["chi_a"], GENERIC["chi_b"])
    want = _printed_field(q, obstacles, beta, delta, GENERIC["chi_a"], GENERIC["chi_b"], n)
    assert close(_out(fields.field(n, 2), *args)[0], want, rel=1e-12)
    target = (1.5, -2.0)
    V_want = ((q[0] - target[0]) ** 2 + (q[1] - target[1]) ** 2) / 2 + want
    assert close(_out(fields.blf(n, 2), ca.DM(q), ca.DM(target), *args[1:])[0], V_want, rel=1e-12)
    # with π as an input, the π of (19) inside the field is that input: at p = 3 the print with 3 for π
    blf_pi = fields.blf(n, 2, pi_input=True)
    field3 = _printed_field(q, obstacles, beta, delta, GENERIC["chi_a"], GENERIC["chi_b"], n, pi=MP.mpf(3))
    V3 = ((q[0] - target[0]) ** 2 + (q[1] - target[1]) ** 2) / 2 + field3
    assert abs(float(field3 - want)) > 1e-3  # the π of the field is visible in V at this point
    assert close(_out(blf_pi, ca.DM(q), ca.DM(target), *args[1:], 3.0)[0], V3, rel=1e-12)


@pytest.mark.parametrize("q, psi", [((4.0 + 1.1, 4.0 + 0.9), 2.5), ((4.0 - 1.5, 4.0 - 0.4), -0.7)])
def test_eq22_to_24_avoidance_law_off_the_unit_parameters(q, psi):
    # χ² = 2.02 and 2.41, inside (0.64, 6.76); K1, Ks, u_max, β, δ all different from 1 and from each other
    _check_avoidance(q, psi, (0.5, -1.0), (4.0, 4.0), 37.0, 0.8, 2.6, 0.8, 2, 0.37, 1.7, 0.45)
