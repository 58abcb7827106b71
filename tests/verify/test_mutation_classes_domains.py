"""Claim domains against the ranges their words state, and printed formulas at hand-computed points (issue 17).

A claim's domain is printed in claims.json and the sheet as its box *and* its description; only the golden
claims.json compared the two, so a box end changed alone (seed 3: (7)'s Khatib domain with x_i ∈ [−2, 3] under the
words "obstacle in [−2, 2]²") survived every other test. Here every range a domain's words state is read from the
words (:func:`_stated`) and compared with the box, for each domain the claims build — the words are the claim's
statement of what it covers. Where the paper (EQUATIONS.md) fixes a range or a value the domain uses (Table 1's
χ_a, χ_b, β, δ, …; (4)'s e_ψ ∈ [−π, π]), that is checked as well.

The transcribed prints of (20)'s λ and Θ₁ + Θ₂ + Θ₃ and of (7)'s F_r are evaluated at a point worked out here, in
mpmath from the printed text (EQUATIONS.md), not from the code.
"""

from __future__ import annotations

import math
import re

import casadi as ca
import mpmath
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.claims import avoidance, common, fields, positioning


@pytest.fixture(autouse=True)
def _forty_digits():
    """The prints below are evaluated at 40 digits; mpmath's global precision is left as it was."""
    with mpmath.workdps(40):
        yield


_NUMBER = r"[−\-]?(?:[0-9.]+(?:e[−\-]?[0-9]+)?π?|π|χ_b|χ_a)"


def _value(token: str) -> float:
    """A stated end: a decimal, ±π, 2π or Table 1's χ_a, χ_b (the paper's names for the band's ends)."""
    t = token.replace("−", "-")
    if t.lstrip("-") in ("χ_a", "χ_b"):
        return common.TABLE1[t.lstrip("-").replace("χ", "chi")] * (-1 if t.startswith("-") else 1)
    if t.endswith("π"):
        k = t[:-1]
        return (float(k) if k not in ("", "-") else float(k + "1")) * math.pi
    return float(t)


def _decimals(token: str) -> int | None:
    """Decimal places a decimal token shows ("−3.142": 3); None for an integer, 1e-5, π or a named end (exact)."""
    t = token.replace("−", "-").lstrip("-")
    if "." not in t or "e" in t or "π" in t or "χ" in t:
        return None
    return len(t.split(".")[1])


def _stated(text: str, label: str) -> tuple[str, str]:
    """The two ends the words give ``label``: "label ∈ [a, b]" or "label in [a, b]²" (exactly one statement)."""
    pat = r"(?<!\w)(?<!− )" + re.escape(label) + r" (?:∈|in) \[(" + _NUMBER + r"), (" + _NUMBER + r")\]"
    found = re.findall(pat, text)
    assert len(found) == 1, f"{label!r}: {len(found)} statements of its range in {text!r}"
    return found[0]


def _agrees(token: str, v) -> bool:
    """The box end ``v`` is the stated end: exactly, or rounded to the decimals the words show (−3.142 for −π)."""
    k = _decimals(token)
    return (float(v) if k is None else round(float(v), k)) == _value(token)


def _check(domain: checkers.Domain, labels: dict) -> None:
    """Each stated range (words label -> box variables) is the box's, both ends."""
    box = {b[0]: (b[1], b[2]) for b in domain.box}
    for label, names in labels.items():
        lo_t, hi_t = _stated(domain.description, label)
        for n in (names,) if isinstance(names, str) else names:
            lo, hi = box[n]
            assert _agrees(lo_t, lo) and _agrees(hi_t, hi), (
                f"{domain.name}: {n} = [{lo}, {hi}] but {label} ∈ [{lo_t}, {hi_t}]"
            )


def _exact_ends(lo, hi, want_lo, want_hi) -> bool:
    """Both ends are ExactConstants of the real numbers wanted (a double of ±π would leave out the angles within
    1.2e-16 of ±π: fl(π) < π)."""
    return all(isinstance(v, interpreter.ExactConstant) and v.exact == w for v, w in ((lo, want_lo), (hi, want_hi)))


def _any_angle(domain: checkers.Domain, *names: str) -> None:
    """ "any angle/bearing/heading": the whole circle [−π, π], both ends the exact ±π."""
    box = {b[0]: (b[1], b[2]) for b in domain.box}
    for n in names:
        assert _exact_ends(*box[n], -sympy.pi, sympy.pi), (domain.name, n, box[n])


def _exact_pi_fixed(domain: checkers.Domain) -> None:
    box = {b[0]: (b[1], b[2]) for b in domain.box}
    assert box["pi"] == (interpreter.PI, interpreter.PI) and box["sqrt2"] == (interpreter.SQRT2, interpreter.SQRT2)


class _Stop(Exception):
    pass


def _domain_of(monkeypatch, module, checker_name: str, run):
    """The domain a claim's run hands its checker (the checker replaced by one that records it and stops)."""
    seen = []

    def record(*args, **kw):
        seen.append(next(a for a in args if isinstance(a, checkers.Domain)))
        raise _Stop

    monkeypatch.setattr(module, checker_name, record)
    with pytest.raises(_Stop):
        run(None)
    return seen[0]


# ---------------------------------------------------------------------------
def test_khatib_domain_of_7_is_the_range_its_words_state():
    d = fields._khatib_domain()
    assert d.name == "khatib"
    _check(d, {"s": "s", "δ₀": "delta0", "β": "beta", "obstacle": ("x_i", "y_i")})
    _any_angle(d, "theta")
    _exact_pi_fixed(d)
    # the map: the robot at χ = s δ₀ from the obstacle (the words' "robot at χ = s δ₀"), goal and µ at 0
    v = {n: ca.SX.sym(n) for n in d.names}
    out = d.inputs(v)
    f = ca.Function("m", list(v.values()), [out["chi"], out["x"], out["y"]], d.names, ["chi", "x", "y"])
    chi, x, y = (float(o) for o in f(0.5, 0.0, 2.0, 10.0, 1.0, -1.0, math.pi, math.sqrt(2)))
    assert chi == 1.0 and x == 2.0 and y == -1.0  # s δ₀ = 0.5·2; x_i + χ cos 0, y_i + χ sin 0


def test_attractive_domain_of_6_is_the_range_its_words_state(monkeypatch):
    d = _domain_of(monkeypatch, fields, "ident2", fields._eq6)
    _check(d, {"robot": ("x", "y"), "goal": ("x_p", "y_p"), "µ": "mu"})
    _exact_pi_fixed(d)


def test_omega_bound_domain_of_25_is_the_range_its_words_state(monkeypatch):
    d = _domain_of(monkeypatch, avoidance, "ineq", avoidance._eq25_omega)
    _check(d, {"χ": "chi"})  # χ ∈ [χ_b, 6] with Table 1's χ_b = 1
    _any_angle(d, "theta", "psi")


def test_unwrapped_heading_domain_of_4_is_the_range_its_words_state(monkeypatch):
    d = _domain_of(monkeypatch, positioning, "ineq", positioning._eq4)
    _check(d, {"robot anywhere": ("x", "y"), "heading ψ": "psi"})  # ψ ∈ [−2π, 2π]
    box = {b[0]: (b[1], b[2]) for b in d.box}
    assert _exact_ends(*box["psi"], -2 * sympy.pi, 2 * sympy.pi)
    assert box["x_p"] == box["y_p"] == (0.0, 0.0) and "target at the origin" in d.description


def test_p_domain_of_10_is_the_claimed_range(monkeypatch):
    """(10) claims 0 ≤ p ≤ 1 on [−π, π]; the domain is e = π·s_e with s_e ∈ [−1, 1] — the range with exact ends,
    where p ≥ 0 is tight (p(±π) = 0) — and its words say e ∈ [−π, π]."""
    d = _domain_of(monkeypatch, positioning, "ineq_by_factors", positioning._eq10)
    _check(d, {"s_e": "s_e"})
    _exact_pi_fixed(d)
    v = {n: ca.SX.sym(n) for n in d.names}
    e = ca.Function("e", list(v.values()), [d.inputs(v)["e_psi"]], d.names, ["e"])
    assert float(e(-1.0, math.pi, math.sqrt(2))) == -math.pi and float(e(0.5, 3.0, math.sqrt(2))) == 1.5
    from wheelbot_cas.verify import claims

    assert claims.by_id("eq10").statement.endswith("on [−π, π]") and "e ∈ [−π, π]" in d.description
    from wheelbot_cas.verify import claims

    statement = claims.by_id("eq10").statement
    assert re.search(r"on \[(.+?)\]$", statement).group(1) == ", ".join(_stated(d.description, "e"))


@pytest.mark.parametrize("region", sorted(common.REGIONS))
@pytest.mark.parametrize("e", [None, (-1.0, 1.0)])
def test_obstacle_domains_are_the_ranges_their_words_state(region, e):
    d = common.obstacle_domain(region, e=e)
    labels = {"χ": "chi", "u": "u", "ω": "omega"}
    if e is not None:
        labels["e_ψs"] = "e_psi"
    _check(d, labels)
    _any_angle(d, "theta", *(("psi",) if e is None else ()))
    _exact_pi_fixed(d)


def test_obstacle_regions_lie_where_table_1_puts_the_band():
    """(19) with Table 1 (χ_b = 1, χ_a = 2): inner below χ_b, band strictly inside (χ_b, χ_a), outer above χ_a,
    each end inset by 1e-9 as the words say; "all" spans them."""
    chi_b, chi_a = 1.0, 2.0  # Table 1 of the paper
    assert (common.TABLE1["chi_b"], common.TABLE1["chi_a"]) == (chi_b, chi_a)
    r = common.REGIONS
    assert r["inner"][:2] == (0.05, chi_b - 1e-9)
    assert r["band"][:2] == (chi_b + 1e-9, chi_a - 1e-9)
    assert r["outer"][0] == chi_a + 1e-9 and r["all"][:2] == (r["inner"][0], r["outer"][1])


def test_obstacle_domain_words_state_the_table_1_values_its_map_uses():
    """The words' "Table 1 (β = 100, δ = 1, …)" and the obstacle at (4, 4) are the values the map gives."""
    d = common.obstacle_domain("band")
    stated = dict(re.findall(r"(β|δ|χ_a|χ_b|K1|u_max|K_s) = ([0-9.]+)", d.description))
    names = {"β": "beta", "δ": "delta", "χ_a": "chi_a", "χ_b": "chi_b", "K1": "K1", "u_max": "u_max", "K_s": "Ks"}
    assert len(stated) == len(names)
    v = {n: ca.SX.sym(n) for n in d.names}
    out = d.inputs(v)
    for word, key in names.items():
        assert float(out[key]) == float(stated[word]), word
    assert (out["x_i"], out["y_i"]) == (4.0, 4.0) and "obstacle at (4, 4)" in d.description


@pytest.mark.parametrize("s", [(-0.5, 1.5), (1e-6, 1 - 1e-6)])
def test_switch_domain_is_the_range_its_words_state(s):
    d = common.switch_domain(s)
    _check(d, {"s": "s", "χ_b": "chi_b", "χ_a − χ_b": "w"})


_POLAR = {"d": "d", "(x_p, y_p)": ("x_p", "y_p"), "u": "u", "ω": "omega"}


@pytest.mark.parametrize("gains", ["box", "eq11", "fig6"])
def test_positioning_domains_are_the_ranges_their_words_state(gains):
    d = common.positioning_domain(gains=gains)
    labels = {**_POLAR, "e_ψ": "e_psi", "z": "z"}
    if gains == "box":
        labels.update({"K1": "K1", "Kp": "Kp", "Ki": "Ki", "u_max": "u_max"})
    elif gains == "eq11":
        labels.update({"t": "t", "K1": "K1", "Ki": "Ki", "u_max": "u_max"})
    _check(d, labels)
    _any_angle(d, "theta")
    if gains == "fig6":
        box = {b[0]: (b[1], b[2]) for b in d.box}
        stated = dict(re.findall(r"(K1|Kp|Ki|u_max) = ([0-9]+(?:\.[0-9]+)?(?:e-[0-9]+)?)", d.description))
        assert {k: (float(v), float(v)) for k, v in stated.items()} == {k: box[k] for k in ("K1", "Kp", "Ki", "u_max")}


def test_omega_set_domain_is_k_i_z2_le_pi2_with_exact_heading_ends():
    """Ω of Theorem 1's proof: K_i z² ≤ π² as z = s π/√K_i with s ∈ [−1, 1]; e_ψ ∈ [−π, π] with the exact π
    ((4)'s claimed range); the name as the sheet shows it (capital K of K_i kept)."""
    d = common.omega_set_domain(positioning.EQ16_D, positioning.EQ16_T)
    assert d.name == "polar-Ki-z2-le-pi2"
    _check(d, {**_POLAR, "s": "s", "t": "t", "K1": "K1", "Ki": "Ki", "u_max": "u_max"})
    box = {b[0]: (b[1], b[2]) for b in d.box}
    assert "z" not in box
    lo, hi = box["e_psi"]
    assert isinstance(lo, interpreter.ExactConstant) and isinstance(hi, interpreter.ExactConstant)
    assert (lo.exact, hi.exact) == (-interpreter.PI.exact, interpreter.PI.exact)
    assert "e_ψ ∈ [−π, π] (exact ends)" in d.description and "z ∈ [−50, 50]" not in d.description
    assert (box["d"], box["t"]) == (positioning.EQ16_D, positioning.EQ16_T)
    # z = s π / √K_i: at s = ±1, K_i z² = π²; at s = 1/2 and K_i = 1/4, z = π
    v = {n: ca.SX.sym(n) for n in d.names}
    z = ca.Function("z", [v["s"], v["Ki"], v["pi"]], [d.inputs(v)["z"]])
    assert float(z(0.5, 0.25, math.pi)) == pytest.approx(math.pi, rel=1e-15)
    for s in (-1.0, 1.0):
        assert 0.09 * float(z(s, 0.09, math.pi)) ** 2 == pytest.approx(math.pi**2, rel=1e-14)


def test_abstract_domains_are_the_ranges_their_words_state():
    d = avoidance._abstract_domain()
    _check(d, {"r": "r", "ψ": "psi", "u": "u", "ω": "omega", "ẋ_s, ẏ_s": ("Gdx", "Gdy")})
    box = {b[0]: (b[1], b[2]) for b in d.box}
    assert "φ ∈ [−π, π]" in d.description and [x.exact for x in box["phi"]] == [
        -interpreter.PI.exact,
        interpreter.PI.exact,
    ]
    d = avoidance._law_abstract_domain()
    _check(d, {"r": "r", "ψ": "psi", "the four entries of ∇²V": ("H00", "H01", "H10", "H11")})


# ---------------------------------------------------------------------------
# printed formulas at a hand-computed point
def _band_values(n: int, chi: float, chi_a: float = 2.0, chi_b: float = 1.0):
    """λ and −(Θ₁ + Θ₂ + Θ₃) as EQUATIONS.md prints them below (20), in mpmath at 40 digits."""
    pi = mpmath.pi
    c, a, b = mpmath.mpf(chi), mpmath.mpf(chi_a), mpmath.mpf(chi_b)
    rho = pi * c**2 / (b**2 - a**2)  # ρ = πχᵢ²/(χ_b² − χ_a²)
    w = pi / 2 * (c**2 - b**2) / (a**2 - b**2)  # ϖ = (π/2)(χᵢ² − χ_b²)/(χ_a² − χ_b²)
    s = pi / 2 * mpmath.sin(w) ** n  # ς = (π/2) sinⁿ(ϖ)
    sin, cos = mpmath.sin, mpmath.cos
    # λ = −(π²/2) n² cosⁿ⁻¹(ς) sin(ς) sinⁿ⁻¹(ϖ) cos(ϖ) · χᵢ/(χ_a² − χ_b²)
    lam = -(pi**2 / 2) * n**2 * cos(s) ** (n - 1) * sin(s) * sin(w) ** (n - 1) * cos(w) * c / (a**2 - b**2)
    t1 = (n - 1) * rho * cos(w) ** 2 * (cos(s) * sin(s) - sin(s) ** 2 * sin(w) ** n)  # Θ₁
    t2 = sin(w) * cos(s) * sin(s) * (cos(w) - (n - 1) * sin(w) * rho)  # Θ₂
    t3 = n * pi / 2 * cos(s) ** 2 * sin(w) ** n * cos(w) ** 2 * rho  # Θ₃
    return float(lam), float(-(t1 + t2 + t3))


def _at(expr, **values):
    f = common.fn("printed", expr)
    args = {**values, "pi": math.pi}
    return float(f(*[args[f.name_in(i)] for i in range(f.n_in())]))


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("chi", [1.25, 1.5, 1.875])
def test_printed_lambda_and_d2h_in_the_band_are_the_print(n, chi):
    """The claim's "as printed" λ and d²h/dχ² (fields.lambda_printed, d2h_printed) are the print's formulas: at
    χ in the band with χ_b = 1, χ_a = 2 they equal the print evaluated in mpmath (double rounding only)."""
    lam, d2h = _band_values(n, chi)
    pt = {"chi": chi, "chi_a": 2.0, "chi_b": 1.0}
    assert _at(fields.lambda_printed(n), **pt) == pytest.approx(lam, rel=1e-13, abs=1e-15)
    assert _at(fields.d2h_printed(n), **pt) == pytest.approx(d2h, rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("chi", [0.5, 2.5, -2.5])
def test_printed_derivatives_are_zero_outside_the_band(chi):
    """ "for χ_b ≤ |χᵢ| ≤ χ_a (0 otherwise)"."""
    pt = {"chi": chi, "chi_a": 2.0, "chi_b": 1.0}
    assert _at(fields.lambda_printed(2), **pt) == 0.0 and _at(fields.d2h_printed(2), **pt) == 0.0


def test_printed_khatib_force_of_7_is_the_print():
    """(7) as printed: F_r = β · 1/(2(χ − δ₀)χ²) · ∂χ/∂q, ∂χ/∂x = (x − x_i)/χ. At the robot (3, 4) with the
    obstacle at the origin: χ = 5; β = 2, δ₀ = 10: coefficient 2/(2·(5 − 10)·25) = −1/125, so
    F_x = −1/125 · 3/5 = −3/625 and F_y = −4/625. The corrected reading β(1/χ − 1/δ₀)/χ² = 2·(1/10)/25 = 1/125."""
    pt = {"x": 3.0, "y": 4.0, "x_i": 0.0, "y_i": 0.0, "beta": 2.0, "delta0": 10.0}
    fx, fy = fields._eq7_printed()
    assert _at(fx, **pt) == pytest.approx(-3 / 625, rel=1e-15) and _at(fy, **pt) == pytest.approx(-4 / 625, rel=1e-15)
    cx, cy = fields._eq7_printed(True)
    assert _at(cx, **pt) == pytest.approx(3 / 625, rel=1e-15) and _at(cy, **pt) == pytest.approx(4 / 625, rel=1e-15)


def _avoidance_print(n: int, pt: dict):
    """(19), λ below (20), Δ_s, (23)'s x_s, y_s and (26)'s ḣ and V̇ as EQUATIONS.md prints them, in mpmath."""
    pi, sin, cos, exp = mpmath.pi, mpmath.sin, mpmath.cos, mpmath.exp
    m = {k: mpmath.mpf(v) for k, v in pt.items()}
    x, y, xi, yi, a, b = m["x"], m["y"], m["x_i"], m["y_i"], m["chi_a"], m["chi_b"]
    chi = mpmath.sqrt((x - xi) ** 2 + (y - yi) ** 2)
    assert b < chi < a  # the band: h = cosⁿ[(π/2) sinⁿ((π/2)(χ² − χ_b²)/(χ_a² − χ_b²))]
    w = pi / 2 * (chi**2 - b**2) / (a**2 - b**2)
    s = pi / 2 * sin(w) ** n
    h = cos(s) ** n
    lam = -(pi**2 / 2) * n**2 * cos(s) ** (n - 1) * sin(s) * sin(w) ** (n - 1) * cos(w) * chi / (a**2 - b**2)
    ds = lam / chi  # Δ_s = (dh/dχᵢ)(1/χᵢ)
    sigma = ((x - xi) ** 2 + (y - yi) ** 2) / m["delta"]  # σᵢ
    k = m["beta"] * exp(-sigma) * (-2 * h / m["delta"] - ds)  # (23): βᵢ e^{−σᵢ} (−2h/δᵢ − Δ_s)
    xs, ys = x + k * (x - xi), y + k * (y - yi)
    u, psi = m["u"], m["psi"]
    radial = (x - xi) * u * cos(psi) + (y - yi) * u * sin(psi)
    hdot = -ds * radial  # (26): ḣ = −Δ_s [(x − xᵢ) u cos ψ + (y − yᵢ) u sin ψ]
    vdot = x * u * cos(psi) + y * u * sin(psi) + m["beta"] * exp(-sigma) * (-(2 * h / m["delta"]) * radial + hdot)
    return {"delta_s": ds, "xs": xs, "ys": ys, "hdot": hdot, "vdot": vdot}


@pytest.mark.parametrize("n", [1, 2])
def test_printed_23_and_26_are_the_print(n):
    """The claims' "as printed" Δ_s, x_s, y_s of (23), ḣ and V̇ of (26) at a point in the band (χ = 1.5:
    robot (1.1, 1.1), obstacle (0.2, −0.1)), against the print in mpmath; (19)'s h enters as printed too."""
    pt = {"x": 1.1, "y": 1.1, "x_i": 0.2, "y_i": -0.1, "chi_a": 2.0, "chi_b": 1.0, "beta": 3.0, "delta": 1.5}
    pt.update(u=0.7, psi=0.4)
    want = _avoidance_print(n, pt)
    got = {
        "delta_s": _at(avoidance.delta_s_printed(n), **pt),
        "xs": _at(avoidance.xs_ys_printed(n)[0], **pt),
        "ys": _at(avoidance.xs_ys_printed(n)[1], **pt),
        "hdot": _at(avoidance.hdot_printed(n), **pt),
    }
    got["vdot"] = _at(avoidance.vdot_printed(n, avoidance.hdot_printed(n)), **pt)
    for k, v in want.items():
        assert got[k] == pytest.approx(float(v), rel=1e-12, abs=1e-15), k


def _eq29_print(n: int, pt: dict):
    """(29)'s Δṡ (with (26)'s printed ḣ) and x_s1, y_s1 (reading 4ϱ/δᵢ) as EQUATIONS.md prints them, in mpmath."""
    base = _avoidance_print(n, pt)
    pi, sin, cos, exp = mpmath.pi, mpmath.sin, mpmath.cos, mpmath.exp
    m = {k: mpmath.mpf(v) for k, v in pt.items()}
    x, y, xi, yi, a, b, u, psi = (m[k] for k in ("x", "y", "x_i", "y_i", "chi_a", "chi_b", "u", "psi"))
    chi = mpmath.sqrt((x - xi) ** 2 + (y - yi) ** 2)
    w = pi / 2 * (chi**2 - b**2) / (a**2 - b**2)
    s = pi / 2 * sin(w) ** n
    h = cos(s) ** n
    rho = (x - xi) * cos(psi) + (y - yi) * sin(psi)  # ϱ
    chidot = u * rho / chi  # χ̇ᵢ = u ϱ/χᵢ
    g = 1 / (a**2 - b**2)  # γ
    A = sin(s) * sin(w) ** (n - 1) * cos(w) * g
    B = cos(s) ** (n - 1) * sin(w) ** (n - 1) * cos(w) * g
    C = cos(s) ** (n - 1) * sin(s) * cos(w) * g
    D = cos(s) ** (n - 1) * sin(s) * sin(w) ** (n - 1) * g
    bracket = (
        A * (pi**2 / 2) * n * (n - 1) * cos(s) ** (n - 2) * sin(w) ** (n - 1) * g
        + B * (pi**2 / 2) * n * cos(s) * sin(w) ** (n - 1) * g
        + C * pi * (n - 1) * sin(w) ** (n - 2) * g
        - D * pi * sin(w) * g
    )
    dsdot = -(pi**2 / 2) * n**2 * bracket * chidot - base["hdot"] / chi**2
    ds, d = base["delta_s"], m["delta"]
    k = m["beta"] * exp(-((x - xi) ** 2 + (y - yi) ** 2) / d)  # βᵢ e^{−σᵢ}
    lead = (4 * rho / d) * (h / d + ds) - dsdot / u
    xs1 = cos(psi) + k * (lead * (x - xi) - (2 * h / d + ds) * cos(psi))
    ys1 = sin(psi) + k * (lead * (y - yi) - (2 * h / d + ds) * sin(psi))
    return {"dsdot": dsdot, "xs1": xs1, "ys1": ys1}


@pytest.mark.parametrize("n", [1, 2, 3])
def test_printed_29_is_the_print(n):
    """The claims' printed Δṡ (A, B, C, D, γ) and x_s1, y_s1 of (29) at the same point in the band."""
    pt = {"x": 1.1, "y": 1.1, "x_i": 0.2, "y_i": -0.1, "chi_a": 2.0, "chi_b": 1.0, "beta": 3.0, "delta": 1.5}
    pt.update(u=0.7, psi=0.4)
    want = _eq29_print(n, pt)
    xs1, ys1 = avoidance.xs1_ys1_printed(n)
    got = {"dsdot": _at(avoidance.delta_s_dot_printed(n), **pt), "xs1": _at(xs1, **pt), "ys1": _at(ys1, **pt)}
    for k, v in want.items():
        assert got[k] == pytest.approx(float(v), rel=1e-12, abs=1e-15), k


@pytest.mark.parametrize(("x", "p"), [(0.0, 1.0), (math.pi / 2, 0.75), (-math.pi / 2, 0.75), (math.pi, 0.0)])
def test_printed_p_of_10_at_hand_computed_points(x, p):
    """(10) p(x) = (π² − x²)/π²: p(0) = 1, p(±π/2) = (π² − π²/4)/π² = 3/4, p(π) = 0."""
    assert _at(common.p_printed(common.S["e_psi"]), e_psi=x) == pytest.approx(p, rel=1e-15, abs=1e-16)


def _positioning_print(e, d, K1, Kp, um):
    """(15)'s L̇₁, (16)'s bound −W, (17)'s L̇₂ and its bound, as printed, in mpmath (p of (10))."""
    pi = mpmath.pi
    e, d, K1, Kp, um = (mpmath.mpf(v) for v in (e, d, K1, Kp, um))
    p = (pi**2 - e**2) / pi**2
    t = mpmath.tanh(K1 * d * p)
    return {
        "L1dot": e * (um * t / d - Kp) * mpmath.sin(e),  # (15)
        "bound16": e * (um * K1 * p - Kp) * mpmath.sin(e),  # (16): e_ψ [u_max K₁ p(e_ψ) − K_p] sin(e_ψ)
        "L2dot": -d * um * t * mpmath.cos(e),  # (17)
        "bound17": -(mpmath.sqrt(2) / 2) * d * um * t,
    }


def test_printed_15_16_and_17_are_the_print():
    """The positioning claims' printed L̇₁ (15), bound (16) (in e_ψ, d) and L̇₂ (17) with its bound (through the
    graph's polar d, e_ψ): robot (3, 4), target (0, 0), ψ = −2: d = 5, α = atan2(−4, −3), e_ψ = α + 2."""
    K1, Kp, um, Ki = 0.4, 0.9, 0.3, 0.01
    e = math.atan2(-4.0, -3.0) + 2.0
    want = _positioning_print(e, 5.0, K1, Kp, um)
    _, printed, bound = positioning._L1dot_parts(common.S["e_psi"])
    pt = {"e_psi": e, "d": 5.0, "K1": K1, "Kp": Kp, "u_max": um, "Ki": Ki}
    assert _at(printed, **pt) == pytest.approx(float(want["L1dot"]), rel=1e-12)
    assert _at(bound, **pt) == pytest.approx(float(want["bound16"]), rel=1e-12)
    _, printed2, bound2 = positioning._L2_parts()
    q = {"x": 3.0, "y": 4.0, "psi": -2.0, "x_p": 0.0, "y_p": 0.0, "K1": K1, "u_max": um, "sqrt2": math.sqrt(2)}
    assert _at(printed2, **q) == pytest.approx(float(want["L2dot"]), rel=1e-12)
    assert _at(bound2, **q) == pytest.approx(float(want["bound17"]), rel=1e-12)
