"""Every claim of the registry, table-driven: its domains' words against their boxes, its lemmas' texts (issue 17).

Class tests written for one mutation sample's survivors killed none of the next sample's (session 11): the
survivors are spread over rare paths and over evidence texts. So here nothing is a hand list of claims: every
claim's ``run`` and ``correct`` is run once with the checkers replaced by recorders (a ``holds-numerically``
stub; simulations, searches and other claims' results are stubs too — a run at rest, a holds-numerically
result — so a claim runs on to the checks after them: Theorem 1's, (11)'s lemma chain, Theorem 2's), and

* every domain any claim hands a checker is read back: each range its words state ("d ∈ [0.05, 3]",
  "robot in [−3, 3]²", "e_ψ ∈ [−π, π]", "χ ∈ [χ_b, 6]") is the box's, each value they fix ("K1 = 4", Table 1's
  "β = 100") is the value the map passes, each region phrase ("the band's interior", "inside, across and outside
  the band") is what the box is, and each free box variable is stated (a range, or "any angle" with exact ±π);
* every lemma chain a claim builds: each lemma's ``uses`` names a lemma of its chain or a claim, and each bound a
  lemma's name gives ("|H00| <= 10000", "chi2 in [0, 1]") is the bound its statement gives.

The expectations are read from the words and the box, never from a committed output.
"""

from __future__ import annotations

import math
import re
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest
import sympy

from wheelbot_cas.sim import integrator, problem, result
from wheelbot_cas.sim.result import Trajectory
from wheelbot_cas.tape import interpreter
from wheelbot_cas.verify import checkers, decompose, search
from wheelbot_cas.verify import claims as claims_pkg
from wheelbot_cas.verify.claims import common, fields

_CHECKERS = (
    "check_identity",
    "check_inequality",
    "check_smoothness",
    "check_bound_along",
    "check_relations",
    "check_runs",
)


def _stub_run(scenario):
    """A run of four samples at rest at the origin (what a claim's own numbers are built from is not checked here:
    only what it hands the checkers after its simulations)."""
    z = np.zeros(4)
    tr = Trajectory(t=np.arange(4) * scenario.sim.dt, x=z, y=z, psi=z, u=z, omega=z, z=np.zeros((1, 4)))
    # every metric a run has (sim.result.metrics of the stub's samples), the outcome set by hand
    metrics = result.metrics(scenario, tr) | {
        "reached": True,
        "min_clearance": 2.0,
        "final_distance": 0.0,
        "t_reach": 1.0,
        "path_length": 1.0,
    }
    return SimpleNamespace(scenario=scenario, trajectory=tr, metrics=metrics)


class _Ctx:
    """A claims context whose simulations, searches and other claims' results are stubs: a claim runs on to the
    checks after them (Theorem 1's, (11)'s chain, Theorem 2's)."""

    sims: dict = {}
    searches: dict = {}
    results: dict = {}
    proofs: dict = {}
    deep = False
    search_budget, search_seed = 10, 0

    def sim(self, scenario):
        return _stub_run(scenario)

    def result(self, claim_id):
        return checkers.Result("holds-numerically", {})

    def search(self, theorem, run=None):
        return checkers.Result("holds-numerically", {})


#: the evidence keys a claim reads from a checker's result, given by the stubs (h_smooth_c2 reads
#: check_smoothness's order, breakpoints, pieces and scope): no claim stops half-way on a stub
STUB_EVIDENCE = {"check_smoothness": {"order_found": 0, "breakpoints": [], "pieces": [], "scope": "stub"}}


class _AtTheBatch(Exception):
    """Raised by the stubbed ``search.simulate_runs``: a claim that simulates a sampled family in the batch engine
    (the saturating-plant families) is stopped there, explicitly — its checks on the batch's outcomes are tested
    on crafted outcomes in test_claims_plant_unit.py."""


def _at_the_batch(*args, **kw):
    raise _AtTheBatch


def _capture():
    """(claim id, "run"/"correct", checker name, domain) per domain handed a checker, and (claim id, lemmas) per
    chain, over every claim of the registry."""
    domains, chains = [], []
    saved = {n: getattr(checkers, n) for n in _CHECKERS}
    real_chain = decompose.chain
    where = [None]

    def recorder(name):
        def rec(*args, **kw):
            for a in (*args, *kw.values()):
                if isinstance(a, checkers.Domain):
                    domains.append((*where[0], name, a))
            return checkers.Result("holds-numerically", STUB_EVIDENCE.get(name, {}))

        return rec

    def chain(conclusion, lemmas, direct=None, *, rule=""):
        r = real_chain(conclusion, lemmas, direct, rule=rule)
        chains.append((where[0][0], tuple(lemmas), r))
        return r

    fields._h_smoothness.cache_clear()  # a cached checker result: the stubs' must not outlive the capture
    real_loop, real_problem, real_runs = integrator.closed_loop, problem.build_problem, search.simulate_runs
    try:
        for n in _CHECKERS:
            setattr(checkers, n, recorder(n))
        decompose.chain = chain
        # run_outcome's final speed of a stub run: 0, without building the scenario's law
        integrator.closed_loop = lambda law: lambda x, p: np.zeros(np.size(x))
        problem.build_problem = lambda sc: SimpleNamespace(law=None, param_vector=lambda: np.zeros(0))
        search.simulate_runs = _at_the_batch
        for c in claims_pkg.registry():
            for which in ("run", "correct"):
                f = getattr(c, which)
                if f is None:
                    continue
                where[0] = (c.id, which)
                try:
                    f(_Ctx())  # every claim runs to its end on the stubs (an error is the claim's, not swallowed)
                except _AtTheBatch:
                    pass  # only a sampled family's batch simulation stops a claim (what it built before is kept)
    finally:
        for n, f in saved.items():
            setattr(checkers, n, f)
        decompose.chain = real_chain
        integrator.closed_loop, problem.build_problem, search.simulate_runs = real_loop, real_problem, real_runs
        fields._h_smoothness.cache_clear()
    return domains, chains


def _unique_domains(captured):
    out, seen = [], set()
    for cid, which, _, d in captured:
        key = (d.name, d.description, tuple((b[0], repr(b[1]), repr(b[2])) for b in d.box))
        if key not in seen:
            seen.add(key)
            out.append(pytest.param(d, id=f"{cid}-{which}-{d.name}-{len(out)}"))
    return out


def _extra_domains():
    """The domain builders with every option the claims may use (regions, gains, switch ranges)."""
    out = [common.obstacle_domain(r) for r in common.REGIONS]
    out += [common.obstacle_domain(r, e=(-0.5, 0.25)) for r in ("all", "band")]
    out += [common.positioning_domain(gains=g) for g in ("box", "eq11", "fig6")]
    out += [common.positioning_domain(gains="eq11", t=(0.5, 3.0), z=(-7.0, 2.0), d=(0.2, 9.0))]
    out += [common.omega_set_domain((0.05, 3.0), (0.01, 2.0))]
    out += [common.switch_domain(s) for s in ((-0.5, 1.5), (0.25, 0.75), (1e-6, 0.999999))]
    return [pytest.param(d, id=f"builder-{d.name}-{i}") for i, d in enumerate(out)]


# ---------------------------------------------------------------------------
# the words' labels: which box variables (or map inputs) a label in a domain's words stands for
LABELS = {
    "(x_p, y_p)": ("x_p", "y_p"),
    "robot anywhere": ("x", "y"),
    "robot": ("x", "y"),
    "goal": ("x_p", "y_p"),
    "obstacle": ("x_i", "y_i"),
    "χ_a − χ_b": ("w",),
    "ẋ_s, ẏ_s": ("Gdx", "Gdy"),
    "∇²V": ("H00", "H01", "H10", "H11"),
    "e_ψs": ("e_psi",),
    "e_ψ": ("e_psi",),
    "u_max": ("u_max",),
    "s_e": ("s_e",),
    "χ_b": ("chi_b",),
    "chi2": ("chi2",),
    "xi": ("xi",),
    "K1": ("K1",),
    "Kp": ("Kp",),
    "Ki": ("Ki",),
    "δ₀": ("delta0",),
    "d": ("d",),
    "e": ("e_psi",),  # in (10)'s domain a map input (e_ψ = π·s_e): compared through the map
    "t": ("t",),
    "s": ("s",),
    "u": ("u",),
    "z": ("z",),
    "r": ("r",),
    "ω": ("omega",),
    "ψ": ("psi",),
    "χ": ("chi",),
    "η": ("eta",),
    "φ": ("phi",),
    "µ": ("mu",),
    "β": ("beta",),
}
#: values a domain's words fix ("K1 = 4", Table 1's "β = 100"): label -> the map's input
FIXED = {
    "K1": "K1",
    "Kp": "Kp",
    "Ki": "Ki",
    "u_max": "u_max",
    "β": "beta",
    "δ": "delta",
    "χ_a": "chi_a",
    "χ_b": "chi_b",
}
FIXED["K_s"] = "Ks"
_NUM = r"[−-]?(?:\d+(?:\.\d+)?(?:e[−-]?\d+)?)"
_END = rf"(?:{_NUM}|[−-]?\d*π(?: − \d+)?|χ_b|χ_a)"
_RANGE = re.compile(rf"(∈|in) \[({_END}), ({_END})\]")


def _exact(token: str):
    """A stated end as an exact sympy number (a decimal as written) and the decimals it shows (None: exact)."""
    t = token.replace("−", "-")
    if t in ("χ_b", "χ_a"):
        return sympy.nsimplify(common.TABLE1[t.replace("χ", "chi")]), None
    if "π" in t:
        head, _, tail = t.partition("π")
        k = {"": 1, "-": -1}.get(head, None)
        k = sympy.Integer(head) if k is None else k
        return k * sympy.pi - (sympy.Integer(tail.split("-")[1]) if "-" in tail else 0), None
    shown = None if ("e" in t or "." not in t) else len(t.split(".")[1])
    return sympy.Rational(t), shown


def _agrees(token: str, v) -> bool:
    """The box end ``v`` is the stated end: an exact ±π-end is that ExactConstant; a decimal, ``v`` rounded to the
    decimals shown (−3.142 for −π); an integer or 1e-5 the double of it."""
    want, shown = _exact(token)
    if "π" in token:
        return isinstance(v, interpreter.ExactConstant) and sympy.simplify(v.exact - want) == 0
    if shown is not None:
        return round(float(v), shown) == float(want)
    return float(v) == float(want)


def _label_before(text: str, pos: int) -> str:
    """The longest known label ending just before ``pos`` (the words "label ∈ [" / "label in [")."""
    before = text[:pos].rstrip()
    for label in sorted(LABELS, key=len, reverse=True):
        if before.endswith(label) and (len(before) == len(label) or not before[-len(label) - 1].isalnum()):
            return label
    raise AssertionError(f"unknown label before {text[pos : pos + 20]!r} in {text!r}")


def _map_values(d: checkers.Domain, at) -> dict:
    """The map's inputs (doubles) at the box's lo (or hi) corner, or at a point (a dict of the box's variables);
    π, √2 and fixed variables at their values."""
    v = {n: ca.SX.sym(n) for n in d.names}
    out = d.inputs(dict(v))
    ends = at if isinstance(at, dict) else {b[0]: float(b[1] if at == "lo" else b[2]) for b in d.box}
    vals = {}
    for k, x in out.items():
        e = ca.SX(x) if not isinstance(x, interpreter.ExactConstant) else ca.SX(float(x))
        f = ca.Function("m", list(v.values()), [e])
        vals[k] = float(f(*[ends[n] for n in d.names]))
    return vals


def _statements(d: checkers.Domain):
    """(label, lo token, hi token) of every range the words state."""
    return [(_label_before(d.description, m.start()), m.group(2), m.group(3)) for m in _RANGE.finditer(d.description)]


def _everything():
    """The capture, the domains to check (captured, then the builders'), those worded on their own, the ids."""
    domains, chains = _capture()
    every = _unique_domains(domains) + _extra_domains()
    own = [p for p in every if p.values[0].description != "as for the print"]
    return SimpleNamespace(
        domains=domains, chains=chains, all=every, own=own, ids={c.id for c in claims_pkg.registry()}
    )


#: at collection: the test ids and counts only. Every test reads the claims afresh (the ``cap`` fixture, at run
#: time), so a mutant of the package active only while tests run is what they read; a different number of
#: domains or chains than at collection fails (:func:`_at`)
_COLLECTED = _everything()


@pytest.fixture(scope="module")
def cap():
    return _everything()


def _at(cap, key: str, i: int):
    now, then = getattr(cap, key), getattr(_COLLECTED, key)
    assert [p.id for p in now] == [p.id for p in then], f"the claims now build other {key} than at collection"
    return now[i].values[0]


def _ids(key):
    return {"argvalues": range(len(getattr(_COLLECTED, key))), "ids": [p.id for p in getattr(_COLLECTED, key)]}


def test_the_capture_reached_the_claims_with_domains(cap):
    """Every identity/inequality/smoothness claim hands at least one domain to a checker, or stops for a
    simulation (counted here from the registry, not a list)."""
    with_domain = {cid for cid, *_ in cap.domains}
    symbolic = {c.id for c in claims_pkg.registry() if c.kind in ("identity", "inequality")}
    missing = symbolic - with_domain
    assert not missing, missing
    assert len(cap.all) >= 30


def test_as_for_the_print_is_the_prints_box(cap):
    """A corrected form's domain worded "as for the print" has the box of the print's domain of that claim."""
    runs = {(cid, d.name): d for cid, which, _, d in cap.domains if which == "run"}
    n = 0
    for cid, which, _, d in cap.domains:
        if d.description == "as for the print":
            assert which == "correct" and runs[(cid, d.name)].box == d.box, (cid, d.name)
            n += 1
    assert n >= 1


@pytest.mark.parametrize("i", **_ids("own"))
def test_every_stated_range_is_the_box(cap, i):
    d = _at(cap, "own", i)
    box = {b[0]: (b[1], b[2]) for b in d.box}
    stated = _statements(d)
    for label, lo_t, hi_t in stated:
        for name in LABELS[label]:
            if name in box:
                lo, hi = box[name]
                assert _agrees(lo_t, lo) and _agrees(hi_t, hi), (
                    f"{d.name}: {name} = [{lo}, {hi}], words {label} ∈ [{lo_t}, {hi_t}]"
                )
            else:  # a map input (e = π·s_e): the map's values at the box's ends are the stated ends
                lo_v, hi_v = sorted((_map_values(d, "lo")[name], _map_values(d, "hi")[name]))
                assert lo_v == float(_exact(lo_t)[0]) and hi_v == float(_exact(hi_t)[0]), (d.name, name, lo_v, hi_v)


_ANY = {"theta": ("any bearing θ", "any angle"), "psi": ("any heading", "angle and heading")}


@pytest.mark.parametrize("i", **_ids("own"))
def test_every_free_variable_is_stated(cap, i):
    d = _at(cap, "own", i)
    """A box variable of positive width (π and √2 are fixed) is in a stated range, or is an angle the words
    call "any" — then its ends are the exact ±π."""
    stated = {n for label, *_ in _statements(d) for n in LABELS[label]}
    for n, lo, hi in d.box:
        if float(lo) == float(hi) or n in stated:
            continue
        phrases = _ANY.get(n, ())
        assert any(p in d.description for p in phrases), f"{d.name}: {n} ∈ [{lo}, {hi}] is not in the words"
        assert _agrees("−π", lo) and _agrees("π", hi), (d.name, n, lo, hi)


@pytest.mark.parametrize("i", **_ids("all"))
def test_every_fixed_value_is_the_maps(cap, i):
    d = _at(cap, "all", i)
    """ "K1 = 4", "β = 100", …: the map passes that value (a box variable of width 0 or a number of the map)."""
    found = re.findall(rf"(?:^|\(|, |gains )({'|'.join(map(re.escape, FIXED))}) = ({_NUM})(?![\d.])", d.description)
    lo, hi = _map_values(d, "lo"), _map_values(d, "hi")
    for label, value in found:
        want = float(value.replace("−", "-"))
        assert lo[FIXED[label]] == want == hi[FIXED[label]], (d.name, label, value, lo[FIXED[label]])
    if "target at the origin" in d.description and "x_p" in lo:  # (the avoidance law's target is the graph's)
        assert lo["x_p"] == lo["y_p"] == hi["x_p"] == hi["y_p"] == 0.0, d.name
    m = re.search(r"obstacle at \((\d+), (\d+)\)", d.description)
    if m:
        assert (lo["x_i"], lo["y_i"]) == (hi["x_i"], hi["y_i"]) == (float(m.group(1)), float(m.group(2))), d.name


@pytest.mark.parametrize("i", **_ids("all"))
def test_excluded_and_inset_are_the_box(cap, i):
    d = _at(cap, "all", i)
    box = {b[0]: (float(b[1]), float(b[2])) for b in d.box}
    for label, value in re.findall(rf"Excluded: (\S+) < ({_NUM})", d.description):
        (name,) = LABELS[label]
        assert box[name][0] >= float(value), (d.name, label, value)  # a region box may start further out
    m = re.search(rf"inset by ({_NUM}) in the region boxes", d.description)
    if m:
        inset, (cb, ca_) = float(m.group(1)), (common.TABLE1["chi_b"], common.TABLE1["chi_a"])
        lo, hi = box["chi"]
        for end in (lo, hi):  # an end near a breakpoint is the breakpoint ± the inset
            for bp in (cb, ca_):
                if 0 < abs(end - bp) < 1e-6:
                    assert abs(end - bp) == pytest.approx(inset, rel=1e-6), (d.name, end, bp)


def _region_of(d):
    """Where the box's χ lies against the band [χ_b, χ_a]: (below χ_b, inside, above χ_a) as booleans."""
    box = {b[0]: (float(b[1]), float(b[2])) for b in d.box}
    if "chi" in box:
        lo, hi = box["chi"]
        cb, ca_ = common.TABLE1["chi_b"], common.TABLE1["chi_a"]
        return lo < cb, hi > cb and lo < ca_, hi > ca_
    if {"s", "chi_b", "w"} <= set(box):  # χ = χ_b + s(χ_a − χ_b): the band is s ∈ [0, 1]
        lo, hi = box["s"]
        return lo < 0, hi > 0 and lo < 1, hi > 1
    return None


_PHRASES = {
    "inside, across and outside the band": (True, True, True),
    "the band's interior": (False, True, False),
    "the switching band χ_b < χ < χ_a": (False, True, False),
    "inside χ_b (h = 1)": (True, False, False),
    "outside χ_a (h = 0)": (False, False, True),
}


@pytest.mark.parametrize("i", **_ids("all"))
def test_the_region_phrase_is_where_the_box_is(cap, i):
    d = _at(cap, "all", i)
    region = _region_of(d)
    said = [p for p in _PHRASES if p in d.description]
    if region is None or not said:
        assert region is None or d.name in ("khatib",) or "χ ∈ [χ_b" in d.description, (d.name, d.description)
        return
    assert len(said) == 1, (d.name, said)
    assert _PHRASES[said[0]] == region, (d.name, said[0], region)


# ---------------------------------------------------------------------------
# lemmas
def _chain_at(cap, i):
    assert len(cap.chains) == len(_COLLECTED.chains), "the claims now build another number of chains"
    return cap.chains[i][1]


def _chain_result_at(cap, i):
    _chain_at(cap, i)
    return cap.chains[i][2]


_CHAIN_IDS = {
    "argvalues": range(len(_COLLECTED.chains)),
    "ids": [f"{c}-{i}" for i, (c, *_) in enumerate(_COLLECTED.chains)],
}


def test_the_capture_reached_the_chains(cap):
    """The chained claims (those whose run builds a chain) each built one: counted from the capture."""
    assert {cid for cid, *_ in cap.chains} >= {"eq10", "eq16", "eq29", "eq30"}


@pytest.mark.parametrize("i", **_CHAIN_IDS)
def test_every_use_names_a_lemma_of_the_chain_or_a_claim(cap, i):
    lemmas = _chain_at(cap, i)
    names = [lem.name for lem in lemmas]
    for i, lem in enumerate(lemmas):
        for u in lem.uses:
            assert u in names[:i] or u in names or u in cap.ids, f"{lem.name!r} uses {u!r}: not in {names}"


_ASCII = {"<=": "≤", ">=": "≥"}


def _bounds(text: str):
    """The bounds a text gives: ("≤", "10000"), ("∈", "[0, 1]")."""
    t = text
    for a, b in _ASCII.items():
        t = t.replace(a, b)
    out = [(op, n) for op, n in re.findall(rf"([≤≥]) ({_NUM})(?![\d.])", t)]
    out += [("∈", r) for r in re.findall(r"(?:∈|in) (\[[^\]]+\])", t)]
    return [(op, b.replace("−", "-").replace("pi", "π")) for op, b in out]


@pytest.mark.parametrize("i", **_CHAIN_IDS)
def test_every_bound_a_lemma_name_gives_is_its_statements(cap, i):
    lemmas = _chain_at(cap, i)
    for lem in lemmas:
        for op, bound in _bounds(lem.name):
            assert (op, bound) in _bounds(lem.statement), f"{lem.name!r} gives {op} {bound}: {lem.statement!r}"


@pytest.mark.parametrize("i", **_CHAIN_IDS)
def test_a_hessian_entry_lemma_names_its_entry(cap, i):
    lemmas = _chain_at(cap, i)
    """ "Hij = …" / "|Hij| <= …": the statement names entry (i, j) — as "Hij", "(i, j) entry" or ∂²V/∂·∂·."""
    d2 = {"00": "∂²V/∂x²", "01": "∂²V/∂x∂y", "11": "∂²V/∂y²", "10": "(1, 0) entry"}
    for lem in lemmas:
        for ij in re.findall(r"(?<![\w])H(\d\d)(?!\d)", lem.name):
            s = lem.statement
            assert f"H{ij}" in s or d2[ij] in s or f"({ij[0]}, {ij[1]}) entry" in s, (lem.name, s)


def test_every_sign_lemma_of_a_factor_chain_is_a_factor_of_its_link(cap):
    """decompose's link "g = (f₁) · (f₂) …" names exactly the factors whose sign lemmas follow it."""
    checked = 0
    for _, lemmas, _ in cap.chains:
        link = [lem for lem in lemmas if lem.name.startswith("g = (")]
        if not link:
            continue
        signs = [lem.name[: -len(" ≥ 0")] for lem in lemmas if re.search(r" [≥≤] 0$", lem.name) and " " in lem.name]
        signs = [s for s in signs if not re.fullmatch(r"\w+ [<>]=? ?\S*", s)]
        assert link[0].name == "g = " + " · ".join(f"({s})" for s in signs), (link[0].name, signs)
        checked += 1
    assert checked >= 4


def test_pi_is_exact_in_every_domain(cap):
    """Every claim domain (the captured ones) fixes π and √2 to the exact numbers, when it has them."""
    for _, _, _, d in cap.domains:
        box = {b[0]: (b[1], b[2]) for b in d.box}
        if "pi" in box:
            assert box["pi"] == (interpreter.PI, interpreter.PI), d.name
            assert box["sqrt2"] == (interpreter.SQRT2, interpreter.SQRT2), d.name
    assert math.isclose(float(interpreter.PI), math.pi)


# ---------------------------------------------------------------------------
# what the words say the map does ("robot at distance d and any bearing θ from the target", "χ = χ_b + s(χ_a − χ_b)")
def _inner(d):
    """A point inside the box (37 % of each range from its lower end) and the map's inputs there."""
    p = {n: float(lo) + 0.37 * (float(hi) - float(lo)) for n, lo, hi in d.box}
    return p, _map_values(d, p)


def _angle_eq(a, b):
    return abs(math.remainder(a - b, 2 * math.pi)) < 1e-12


def _near(a, b):
    return abs(a - b) <= 1e-12 * max(1.0, abs(b))


def _robot_from_obstacle(d, p, m):
    at = re.search(r"obstacle at \((\d+), (\d+)\)", d.description)
    ox, oy = (float(at.group(1)), float(at.group(2))) if at else (m["x_i"], m["y_i"])
    assert _near(math.hypot(m["x"] - ox, m["y"] - oy), p["chi"]), (d.name, "distance χ")
    assert _angle_eq(math.atan2(m["y"] - oy, m["x"] - ox), p["theta"]), (d.name, "angle θ")


def _robot_from_target(d, p, m):
    dx, dy = m["x"] - m["x_p"], m["y"] - m["y_p"]
    assert _near(math.hypot(dx, dy), p["d"]), (d.name, "distance d")
    assert _angle_eq(math.atan2(dy, dx), p["theta"]), (d.name, "bearing θ")
    if "e_psi" in p:  # "heading error e_ψ": α − ψ with α the bearing of the target from the robot
        assert _angle_eq(math.atan2(-dy, -dx) - m["psi"], p["e_psi"]), (d.name, "heading error")


def _khatib_robot(d, p, m):
    assert _near(math.hypot(m["x"] - m["x_i"], m["y"] - m["y_i"]), p["s"] * p["delta0"]), d.name
    assert _angle_eq(math.atan2(m["y"] - m["y_i"], m["x"] - m["x_i"]), p["theta"]), d.name


_MAP_PHRASES = {
    "robot at distance χ": _robot_from_obstacle,
    "and any bearing θ from the target": _robot_from_target,
    "robot at χ = s δ₀": _khatib_robot,
    "χ = χ_b + s(χ_a − χ_b)": lambda d, p, m: (
        (_near(m["chi"], p["chi_b"] + p["s"] * p["w"]) and _near(m["chi_a"] - m["chi_b"], p["w"]))
        or pytest.fail(d.name)
    ),
    "e_ψ = π − η": lambda d, p, m: _near(m["e_psi"], math.pi - p["eta"]) or pytest.fail(d.name),
    "e_ψ = η − π": lambda d, p, m: _near(m["e_psi"], p["eta"] - math.pi) or pytest.fail(d.name),
    "e = π·s_e": lambda d, p, m: _near(m["e_psi"], math.pi * p["s_e"]) or pytest.fail(d.name),
    "∇V = r (cos φ, sin φ)": lambda d, p, m: (
        (_near(m["Gx"], p["r"] * math.cos(p["phi"])) and _near(m["Gy"], p["r"] * math.sin(p["phi"])))
        or pytest.fail(d.name)
    ),
    "Kp = K1 u_max (1 + t)": lambda d, p, m: _near(m["Kp"], m["K1"] * m["u_max"] * (1 + p["t"])) or pytest.fail(d.name),
    "z = s π/√K_i": lambda d, p, m: _near(m["z"], p["s"] * math.pi / math.sqrt(m["Ki"])) or pytest.fail(d.name),
}


@pytest.mark.parametrize("i", **_ids("all"))
def test_the_map_is_what_the_words_say(cap, i):
    """Each map phrase of the words holds at a point inside the box (the map evaluated there)."""
    d = _at(cap, "all", i)
    p, m = _inner(d)
    for phrase, holds in _MAP_PHRASES.items():
        if phrase in d.description:
            holds(d, p, m)


def test_every_map_phrase_is_met():
    """Each phrase of the table is in some domain's words (a phrase no domain says would test nothing)."""
    said = {ph for p in _COLLECTED.all for ph in _MAP_PHRASES if ph in p.values[0].description}
    assert said == set(_MAP_PHRASES)


@pytest.mark.parametrize("i", **_CHAIN_IDS)
def test_the_sheet_shows_every_lemma_of_the_chain(cap, i):
    """audit.chain_text of a claim's chain: the conclusion, then one line per lemma with its name, statement, uses
    and verdict (rebuilt here from the lemma's own data)."""
    from wheelbot_cas.verify import audit

    lemmas, r = _chain_at(cap, i), _chain_result_at(cap, i)
    lines = audit.chain_text(r.evidence)
    assert lines[0].startswith(f"- Proof from lemmas of: {r.evidence['conclusion']}.")
    for lem in lemmas:
        uses = f" (uses {', '.join(lem.uses)})" if lem.uses else ""
        want = f"- Lemma `{lem.name}` — {lem.statement}{uses}: **{lem.result.verdict}**"
        assert lines.count(want) == 1, want


def _interval(text: str):
    """ "[a, b]" with a, b numbers or expressions in pi, as exact sympy numbers."""
    a, b = (sympy.sympify(x.strip().replace("π", "pi").replace("−", "-")) for x in text.strip()[1:-1].split(","))
    return a, b


@pytest.mark.parametrize("i", **_CHAIN_IDS)
def test_a_cover_lemma_says_pieces_that_cover_its_target(cap, i):
    """ "pieces cover T": its statement "I₁ ∪ I₂ ∪ … covers T" names the target of its name, and those intervals
    (read exactly) do cover T; a "piece P" lemma says it is about the piece P."""
    for lem in _chain_at(cap, i):
        m = re.fullmatch(r"pieces cover (.+)", lem.name)
        if m:
            union, _, target = lem.statement.partition(" covers ")
            if target.startswith("["):
                lo, hi = _interval(target)
                if m.group(1).startswith("["):
                    assert _interval(m.group(1)) == (lo, hi), (lem.name, lem.statement)
                pieces = sorted((_interval(p) for p in union.split(" ∪ ")), key=lambda ab: float(ab[0]))
                reach = pieces[0][0]
                assert sympy.simplify(reach - lo) <= 0, lem.statement
                reach = lo
                for a, b in pieces:
                    assert sympy.simplify(a - reach) <= 0, f"gap before {a} in {lem.statement!r}"
                    reach = b if sympy.simplify(b - reach) > 0 else reach
                assert sympy.simplify(reach - hi) >= 0, lem.statement
        m = re.fullmatch(r"piece (\w+)", lem.name)
        if m:
            assert lem.statement.endswith(f"on the piece {m.group(1)}"), (lem.name, lem.statement)


def test_the_cover_lemmas_were_met(cap):
    names = [lem.name for _, lemmas, _ in cap.chains for lem in lemmas]
    assert any(n.startswith("pieces cover [") for n in names) and any(re.fullmatch(r"piece \w+", n) for n in names)


# ---------------------------------------------------------------------------
# the records themselves
_EQUATION = r"(?:\(\d+\)(?:-\(\d+\))?|Theorem \d|Figs?\. \d+(?:-\d+)?|Remark \d|(?:below|after) \(\d+\))"


def test_every_record_is_consistent_with_itself():
    """For every claim: its equation is a paper reference, its erratum begins with it, a correction text comes with
    a correction check (and corrected formulas only with both), and the derived lists are the records'."""
    reg = claims_pkg.registry()
    for c in reg:
        assert re.fullmatch(rf"{_EQUATION}(?:, {_EQUATION})*", c.equation), (c.id, c.equation)
        assert c.statement.strip() and c.kind in claims_pkg.KINDS, c.id
        if c.erratum:
            first = c.equation.split(", ")[0]
            assert c.erratum.replace("–", "-").startswith(first), (c.id, c.equation, c.erratum[:30])
        assert (c.correction is None) == (c.correct is None), c.id
        assert not c.corrected or c.correction is not None, c.id
        assert c.extra == (not c.required)
    assert claims_pkg.ERRATA == {c.id: c.erratum for c in reg if c.erratum}
    assert claims_pkg.REQUIRED_IDS == [c.id for c in reg if c.required]
    assert [claims_pkg.by_id(c.id) for c in reg] == list(reg)
    with pytest.raises(KeyError) as e:
        claims_pkg.by_id("no-such-claim")
    assert e.value.args[0] == "no claim 'no-such-claim'; known: " + ", ".join(c.id for c in reg)


def test_the_registry_is_in_paper_order_of_the_sections():
    mods = [c.run.__module__ for c in claims_pkg.registry()]
    rank = [[m.__name__ for m in claims_pkg.SECTIONS].index(m) for m in mods]
    assert rank == sorted(rank) and set(rank) == set(range(len(claims_pkg.SECTIONS)))


_SYMBOLS = (("sqrt(Ki)", "√K_i"), ("Kp", "K_p"), ("^2", "²"), ("pi", "π"))


@pytest.mark.parametrize("i", **_CHAIN_IDS)
def test_a_symbolic_bound_in_a_lemma_name_is_its_statements(cap, i):
    """ "omega <= Kp + sqrt(Ki) pi", "K_i z^2 <= pi^2": the statement bounds by the same expression (in its
    symbols: "≤ K_p + √K_i π", "≤ π²")."""
    for lem in _chain_at(cap, i):
        m = re.fullmatch(r"(.+?) (<=|>=) (.+)", lem.name)
        if not m or re.fullmatch(_NUM, m.group(3)):
            continue
        rhs = m.group(3)
        for a, b in _SYMBOLS:
            rhs = rhs.replace(a, b)
        op = "≤" if m.group(2) == "<=" else "≥"
        assert re.search(rf"{op} {re.escape(rhs)}(?![\w²])", lem.statement), (lem.name, lem.statement)


def test_symbolic_bounds_were_met(cap):
    names = {lem.name for _, lemmas, _ in cap.chains for lem in lemmas}
    assert {"omega <= Kp + sqrt(Ki) pi", "-omega <= Kp + sqrt(Ki) pi", "K_i z^2 <= pi^2"} <= names


def _formulas():
    out = []
    for c in claims_pkg.registry():
        for part in ("printed", "derived", "corrected"):
            out += [(c.id, part, f) for f in getattr(c, part)]
    return out


def test_every_formula_of_the_sheet_is_on_the_pool_and_picks_the_band_at_its_reference():
    """Each printed/derived/corrected Formula of every claim: a Function of the claims' symbols, labels unique per
    claim, and a reference point that is where its words put it — in the band χ_b < χ < χ_a, the robot's (x, y)
    at that χ from the obstacle (BAND_REF: (4 + 0.9, 4 + 1.2) is χ = 1.5 from (4, 4)), or (7)'s 0 < s < 1."""
    forms = _formulas()
    assert len(forms) >= 15
    labels: dict = {}
    for cid, _part, f in forms:
        assert set(f.function.name_in()) <= set(common.NAMES), (cid, f.label)
        labels.setdefault(cid, []).append(f.label)
        ref = f.reference
        if ref is None:
            continue
        if "chi" not in ref:  # (7)'s χ = s δ₀: inside the influence distance, where the force is nonzero
            assert set(ref) == {"s"} and 0 < ref["s"] < 1, (cid, f.label, ref)
            continue
        assert ref["chi_b"] < ref["chi"] < ref["chi_a"], (cid, f.label, ref)
        if "x" in ref:
            assert math.isclose(math.hypot(ref["x"] - ref["x_i"], ref["y"] - ref["y_i"]), ref["chi"]), (cid, ref)
    for cid, ls in labels.items():
        assert len(ls) == len(set(ls)), (cid, ls)
