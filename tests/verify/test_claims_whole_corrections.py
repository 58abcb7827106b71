"""Every correction claim's corrected form, at points worked out from the print (issue 17 item 5).

A claim's ``correct`` runs only when its print is refuted, so only the golden audit reached most of them (seed 4:
eq23's corrected (23) with 2·Δ_s survived every selected test). Here every claim of the registry that has a
``correct`` is run with the checkers replaced by recorders, and the corrected side it hands the checker is
evaluated at a point of its domain and compared with the value worked out in mpmath (40 digits) from the printed
formula of ``shared/paper/EQUATIONS.md`` with the correction the claim states (its ``correction`` text) applied —
never from the package's expressions. Where the correction is a derivative of a printed function, the same value
is also the numerical derivative (mpmath.diff) of that printed function: the correction is right at the point.

The point: obstacle at (4, 4), robot at χ = 1.5 in the band at (4 + 0.9, 4 + 1.2), ψ = 0.3, u = −0.1, ω = 0.2,
β = 3, δ = 1.5 (not Table 1's 100 and 1: a dropped factor β or /δ shows), χ_a = 2, χ_b = 1, n = 1.
"""

from __future__ import annotations

import math

import casadi as ca
import mpmath as mp
import pytest

from wheelbot_cas.verify import checkers, mutation
from wheelbot_cas.verify import claims as claims_pkg
from wheelbot_cas.verify.claims import fields

_CHECKERS = ("check_identity", "check_inequality", "check_smoothness")


@pytest.fixture(autouse=True)
def _forty_digits():
    with mp.workdps(40):
        yield


def _corrected_calls(claim_id):
    """(checker, args) of every checker call of the claim's ``correct`` (recorded, not run)."""
    calls = []
    saved = {n: getattr(checkers, n) for n in _CHECKERS}

    def recorder(name):
        def rec(*args, **kw):
            calls.append((name, args, kw))
            return checkers.Result("holds-numerically", {})

        return rec

    fields._h_smoothness.cache_clear()  # (19)'s smoothness result is cached: recorded afresh, not kept
    try:
        for n in _CHECKERS:
            setattr(checkers, n, recorder(n))
        claims_pkg.by_id(claim_id).correct(mutation._CaptureContext())
    finally:
        for n, f in saved.items():
            setattr(checkers, n, f)
        fields._h_smoothness.cache_clear()
    return calls


PT = {
    "x": mp.mpf("4.9"),
    "y": mp.mpf("5.2"),
    "x_i": mp.mpf(4),
    "y_i": mp.mpf(4),
    "beta": mp.mpf(3),
    "delta": mp.mpf("1.5"),
    "chi_a": mp.mpf(2),
    "chi_b": mp.mpf(1),
    "psi": mp.mpf("0.3"),
    "u": mp.mpf("-0.1"),
    "omega": mp.mpf("0.2"),
    "K1": mp.mpf("0.1"),
    "Ks": mp.mpf(1),
    "u_max": mp.mpf("0.2"),
}


def _at(f: ca.Function, point: dict) -> list[float]:
    """``f`` at ``point`` (its inputs by name; π and √2 as doubles): its outputs as floats."""
    vals = {**{k: float(v) for k, v in point.items()}, "pi": math.pi, "sqrt2": math.sqrt(2)}
    out = f(*[vals[f.name_in(i)] for i in range(f.n_in())])
    return [float(v) for v in ca.DM(out).full().ravel()]


def _same(a, b, rel):
    """Two lists of mpmath numbers agree to ``rel`` (both worked out at 40 digits)."""
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert abs(x - y) <= rel * max(1, abs(y)), (a, b)


def _close(got, want, rel=1e-11):
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert abs(g - float(w)) <= rel * max(1.0, abs(float(w))), (got, [float(x) for x in want])


# ---------------------------------------------------------------------------
# the print, in mpmath (EQUATIONS.md)
def h19(chi, n=1, ca_=2, cb=1):
    """(19) in the band: cosⁿ[(π/2) sinⁿ((π/2)(χ² − χ_b²)/(χ_a² − χ_b²))]."""
    varpi = mp.pi / 2 * (chi**2 - cb**2) / (ca_**2 - cb**2)
    return mp.cos(mp.pi / 2 * mp.sin(varpi) ** n) ** n


def _chi(x, y):
    return mp.sqrt((x - PT["x_i"]) ** 2 + (y - PT["y_i"]) ** 2)


def delta_s(x, y, n=1):
    """Δ_s = (dh/dχ)(1/χ) of (26), dh/dχ the derivative of the printed (19)."""
    c = _chi(x, y)
    return mp.diff(lambda s: h19(s, n), c) / c


def xs_corrected(x, y):
    """(23) with the correction's +Δ_s: x_s = x + β e^{−σ}(−2h/δ + Δ_s)(x − x_i), y_s likewise."""
    b, d = PT["beta"], PT["delta"]
    c = _chi(x, y)
    k = b * mp.exp(-(c**2) / d) * (-2 * h19(c) / d + delta_s(x, y))
    return [x + k * (x - PT["x_i"]), y + k * (y - PT["y_i"])]


def V21(x, y):
    """(21) with one obstacle: V = (x² + y²)/2 + β e^{−χ²/δ} h(χ)."""
    c = _chi(x, y)
    return (x**2 + y**2) / 2 + PT["beta"] * mp.exp(-(c**2) / PT["delta"]) * h19(c)


def along(f, u=None):
    """d/dt of f(x, y) along the unicycle (1) at the point (ẋ, ẏ = u cos ψ, u sin ψ)."""
    u = PT["u"] if u is None else u
    cx, sy = mp.cos(PT["psi"]), mp.sin(PT["psi"])
    return mp.diff(lambda t: f(PT["x"] + u * cx * t, PT["y"] + u * sy * t), 0)


def _rho():
    """ϱ = (x − x_i) cos ψ + (y − y_i) sin ψ of (29)."""
    return (PT["x"] - PT["x_i"]) * mp.cos(PT["psi"]) + (PT["y"] - PT["y_i"]) * mp.sin(PT["psi"])


def dsdot_corrected(n=1):
    """The correction of (29): Δṡ = (d²h/dχ² − Δ_s) χ̇/χ, χ̇ = uϱ/χ."""
    c = _chi(PT["x"], PT["y"])
    d2h = mp.diff(lambda s: h19(s, n), c, 2)
    return (d2h - delta_s(PT["x"], PT["y"], n)) * (PT["u"] * _rho() / c) / c


# ---------------------------------------------------------------------------
def _only_identity(calls):
    ((name, args, _),) = calls
    assert name == "check_identity"
    return args


def case_eq23():
    lhs, rhs, dom = _only_identity(_corrected_calls("eq23"))
    want = xs_corrected(PT["x"], PT["y"])
    _close(_at(lhs, PT), want)
    # the correction is right: it is ∇V of the printed (21) at the point
    grad = [mp.diff(lambda s: V21(s, PT["y"]), PT["x"]), mp.diff(lambda s: V21(PT["x"], s), PT["y"])]
    _same(want, grad, 1e-25)
    _close(_at(rhs, PT), grad)
    assert dom.name == "obstacle-all"


def case_eq26_hdot():
    lhs, rhs, _ = _only_identity(_corrected_calls("eq26_hdot"))
    u, c, s = PT["u"], mp.cos(PT["psi"]), mp.sin(PT["psi"])
    # corrected: ḣ = +Δ_s [(x − x_i) u cos ψ + (y − y_i) u sin ψ]
    want = delta_s(PT["x"], PT["y"]) * ((PT["x"] - PT["x_i"]) * u * c + (PT["y"] - PT["y_i"]) * u * s)
    _close(_at(lhs, PT), [want])
    _same([want], [along(lambda x, y: h19(_chi(x, y)))], 1e-25)
    _close(_at(rhs, PT), [want])


def case_eq26_hence():
    lhs, rhs, _ = _only_identity(_corrected_calls("eq26_hence"))
    xs, ys = xs_corrected(PT["x"], PT["y"])
    want = PT["u"] * xs * mp.cos(PT["psi"]) + PT["u"] * ys * mp.sin(PT["psi"])  # V̇ = u x_s cos ψ + u y_s sin ψ
    _close(_at(lhs, PT), [want])
    _same([want], [along(V21)], 1e-25)
    _close(_at(rhs, PT), [want])


def case_xs1_ys1():
    lhs, rhs, _ = _only_identity(_corrected_calls("xs1_ys1"))
    b, d, u, psi = PT["beta"], PT["delta"], PT["u"], PT["psi"]
    c = _chi(PT["x"], PT["y"])
    h, ds, dsd = h19(c), delta_s(PT["x"], PT["y"]), dsdot_corrected()
    k = b * mp.exp(-(c**2) / d)
    lead = (4 * _rho() / d) * (h / d - ds) + dsd / u  # the correction's signs: −Δ_s, +Δṡ/u
    tail = 2 * h / d - ds
    want = [
        mp.cos(psi) + k * (lead * (PT["x"] - PT["x_i"]) - tail * mp.cos(psi)),
        mp.sin(psi) + k * (lead * (PT["y"] - PT["y_i"]) - tail * mp.sin(psi)),
    ]
    _close(_at(lhs, PT), want)
    # right: x_s1 = ẋ_s/u with x_s the corrected (23) = ∇V
    rate = [along(lambda x, y, i=i: xs_corrected(x, y)[i]) / u for i in (0, 1)]
    _same(want, rate, 1e-20)
    _close(_at(rhs, PT), rate)


def case_dsdot():
    calls = _corrected_calls("dsdot")
    assert [a[0] for a in calls] == ["check_identity"] * 3
    for n, (_, (lhs, rhs, dom), _) in zip((1, 2, 3), calls, strict=True):
        want = dsdot_corrected(n)
        _close(_at(lhs, PT), [want])
        _same([want], [along(lambda x, y, n=n: delta_s(x, y, n))], 1e-20)
        _close(_at(rhs, PT), [want])
        assert dom.name == "obstacle-band"


def case_d2h_theta():
    calls = _corrected_calls("d2h_theta")
    assert len(calls) == 3
    pt = {"chi": mp.mpf("1.5"), "chi_a": mp.mpf("2.25"), "chi_b": mp.mpf("0.75")}
    for n, (_, (lhs, rhs, dom), _) in zip((1, 2, 3), calls, strict=True):
        want = mp.diff(lambda s, n=n: h19(s, n, pt["chi_a"], pt["chi_b"]), pt["chi"], 2)
        _close(_at(lhs, pt), [want])
        _close(_at(rhs, pt), [want])
        assert dom.name == "band"


def case_eq7_force():
    lhs, rhs, dom = _only_identity(_corrected_calls("eq7_force"))
    # F_r = β(1/χ − 1/δ₀)(1/χ²) ∂χ/∂q at q − q_i = (3, 4), χ = 5, δ₀ = 10, β = 2: 2·(1/10)(1/25)(3/5, 4/5),
    # = (6/1250, 8/1250)
    pt = {"x": 4, "y": 6, "x_i": 1, "y_i": 2, "beta": 2, "delta0": 10, "mu": 0, "x_p": 0, "y_p": 0}
    _close(_at(lhs, pt), [mp.mpf(6) / 1250, mp.mpf(8) / 1250])
    # right: −∇ of the printed (7) φ_r = ½β(1/χ − 1/δ₀)²
    phi = lambda x, y: mp.mpf(1) / 2 * 2 * (1 / mp.sqrt((x - 1) ** 2 + (y - 2) ** 2) - mp.mpf(1) / 10) ** 2  # noqa: E731
    grad = [-mp.diff(lambda s: phi(s, 6), 4), -mp.diff(lambda s: phi(4, s), 6)]
    _same([mp.mpf(6) / 1250, mp.mpf(8) / 1250], grad, 1e-25)
    _close(_at(rhs, pt), grad)
    assert dom.name == "khatib"


def case_eq4():
    calls = _corrected_calls("eq4")
    assert [c[0] for c in calls] == ["check_inequality"] * 2
    (g_up, dom_up), (g_lo, _) = ((c[1][0], c[1][1]) for c in calls)
    # robot at (−0.5, 0), target at the origin: α = atan2(0, 0.5) = 0; ψ = 5: e = wrap(−5) = 2π − 5
    pt = {"x": -0.5, "y": 0.0, "psi": 5.0, "x_p": 0.0, "y_p": 0.0}
    _close(_at(g_up, pt), [2 * mp.pi - 5 - mp.pi])  # e − π
    _close(_at(g_lo, pt), [-mp.pi - (2 * mp.pi - 5)])  # −π − e
    assert dom_up.name == "angles"


def case_eq17():
    ((name, (g, dom), _),) = _corrected_calls("eq17")
    assert name == "check_inequality"
    # robot at (−2, 0), target at the origin: d = 2, α = 0; ψ = −e, e = 0.5; g = L̇₂ − bound, printed (17):
    # −d u_max T cos e + (√2/2) d u_max T, T = tanh[K1 d p(e)], p(e) = (π² − e²)/π²
    d, e, um, K1 = mp.mpf(2), mp.mpf("0.5"), mp.mpf("0.2"), mp.mpf("0.7")
    pt = {"x": -2.0, "y": 0.0, "psi": -0.5, "x_p": 0.0, "y_p": 0.0, "z": 1.5}
    pt.update(u_max=0.2, K1=0.7, Kp=0.9, Ki=0.01)
    T = mp.tanh(K1 * d * (mp.pi**2 - e**2) / mp.pi**2)
    _close(_at(g, pt), [-d * um * T * mp.cos(e) + mp.sqrt(2) / 2 * d * um * T])
    e_box = {b[0]: (b[1], b[2]) for b in dom.box}["e_psi"]
    assert e_box == (-math.pi / 4, math.pi / 4)  # the correction's |e_ψ| ≤ π/4


def case_eq_vdot_final():
    ((name, (g, dom), _),) = _corrected_calls("eq_vdot_final")
    assert name == "check_inequality"
    G = dom.exact(g).compose(g)
    # at e_ψs = ±π/2 the print's V̇ = −tanh[K₁ d_s p(e)] d_s u_max cos e is 0; at e_ψs = 0 it is < 0
    names = G.name_in()
    for e, sign in ((math.pi / 2, 0), (-math.pi / 2, 0), (0.0, -1)):
        p = {"chi": 1.5, "theta": 0.7, "e_psi": e, "u": -0.1, "omega": 0.0, "pi": math.pi, "sqrt2": math.sqrt(2)}
        p.update({k: dict(zip(dom.names, dom.lo, strict=True))[k] for k in names if k not in p})
        v = float(G(*[p[k] for k in names]))
        assert (abs(v) < 1e-12) if sign == 0 else v < -1e-3, (e, v)
    e_box = {b[0]: (b[1], b[2]) for b in dom.box}["e_psi"]
    assert e_box == (-math.pi / 2, math.pi / 2)  # the correction's |e_ψs| ≤ π/2


def case_h_smooth_c2():
    calls = _corrected_calls("h_smooth_c2")
    assert [c[0] for c in calls] == ["check_smoothness"] * 2
    for n, (_, (f, var, bps, params, order), kw) in zip((2, 3), calls, strict=True):
        assert (var, bps, order) == ("chi", [1.0, 2.0], 2)  # C² claimed across χ_b = 1, χ_a = 2 (Table 1)
        assert kw == {"domain": (0.0, 4.0)}  # 0 ≤ χ ≤ 2χ_a
        vals = {"chi": 1.5, **{k: float(v) for k, v in params.items()}}
        _close(_at(f, vals), [h19(mp.mpf("1.5"), n)])  # the switch is (19) of order n


CASES = {name[len("case_") :]: fn for name, fn in globals().items() if name.startswith("case_")}


def test_every_correction_claim_has_a_case():
    with_correct = {c.id for c in claims_pkg.registry() if c.correct is not None}
    assert set(CASES) == with_correct


@pytest.mark.parametrize("cid", sorted(CASES))
def test_the_corrected_form_is_the_corrected_print(cid):
    CASES[cid]()
