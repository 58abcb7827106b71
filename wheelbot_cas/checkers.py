"""Checkers that turn a claim on the graph into a verdict with evidence.

Verdicts (:data:`VERDICTS`): ``proved`` (symbolic, or exact), ``holds-numerically``,
``refuted`` (with a counterexample re-checked at high precision) and ``inconclusive``.

* :func:`check_identity` — lhs ≡ rhs on a domain: mpmath at ≥ 50 digits on ≥ 1000
  points (corners, face centres and random points of the box), then sympy on the tape
  (branch by branch) for a proof.
* :func:`check_inequality` — g ≤ 0 on a domain: dense sampling plus multi-start IPOPT
  maximising g on the same graph; a violation is re-checked in mpmath.
* :func:`check_smoothness` — one-sided derivatives of each branch at each breakpoint
  (the branch expressions come from the tape, differentiated in sympy and evaluated
  exactly at the breakpoint; no ``limit`` of a ``Piecewise``).
* :func:`check_runs` — a stability claim by simulation: every run must reach the
  target (an equilibrium elsewhere is a counterexample) and keep its clearance.
* :func:`check_relations` — a figure's comparison (named numbers, named relations).

Every checker works on ``casadi.Function`` objects with scalar, named inputs; a
:class:`Domain` maps its box variables onto those inputs (so a domain can be a polar
box around an obstacle, or encode a gain constraint such as (11)).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import mpmath
import numpy as np
import sympy

from . import tape as T

VERDICTS = ("proved", "holds-numerically", "refuted", "inconclusive")
#: relative mismatch above which an identity is refuted (confirmed at twice the digits)
REFUTE_RTOL = 1e-20
#: relative mismatch below which it holds numerically (at 50 digits)
HOLD_RTOL = 1e-25
#: sympy works on a difference only when it has at most this many operations
SYMBOLIC_MAX_OPS = 400


@dataclass
class Result:
    """A verdict with its evidence (JSON-ready numbers and strings)."""

    verdict: str
    evidence: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")


def combine(results: dict[str, Result]) -> Result:
    """One verdict for several sub-checks: refuted if any is, proved if all are, …"""
    verdicts = [r.verdict for r in results.values()]
    if "refuted" in verdicts:
        v = "refuted"
    elif all(x == "proved" for x in verdicts):
        v = "proved"
    elif "inconclusive" in verdicts:
        v = "inconclusive"
    else:
        v = "holds-numerically"
    return Result(v, {k: {"verdict": r.verdict, **r.evidence} for k, r in results.items()})


def num(x, digits: int = 6):
    """A float rounded to ``digits`` significant digits (stable text in the outputs)."""
    if x is None:
        return None
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    return float(f"{x:.{digits}g}")


# ---------------------------------------------------------------------------
# domains
@dataclass(frozen=True)
class Domain:
    """A box in some variables, mapped onto a claim's inputs.

    Attributes
    ----------
    name : str
    box : tuple of (name, lo, hi)
        The variables and their ranges (lo == hi fixes a variable).
    inputs : callable
        ``inputs(v) -> dict``: from the variables (dict name -> SX) to a value (SX or
        number) for every input name a claim Function may have.
    description : str
        In words, including what is excluded (singular points) and why.
    """

    name: str
    box: tuple
    inputs: Callable
    description: str = ""

    @property
    def names(self) -> list[str]:
        return [b[0] for b in self.box]

    @property
    def lo(self) -> np.ndarray:
        return np.array([b[1] for b in self.box], float)

    @property
    def hi(self) -> np.ndarray:
        return np.array([b[2] for b in self.box], float)

    def compose(self, f: ca.Function) -> ca.Function:
        """``f`` as a Function of the box variables (each a scalar input)."""
        v = {n: ca.SX.sym(n) for n in self.names}
        values = self.inputs(dict(v))
        args = []
        for i in range(f.n_in()):
            name = f.name_in(i)
            if name not in values:
                raise KeyError(f"domain {self.name!r} gives no value for input {name!r} of {f.name()}")
            args.append(values[name])
        outs = f.call(args)
        return ca.Function(f"{f.name()}_on_{self.name}", list(v.values()), outs, self.names, list(f.name_out()))

    def points(self, n: int, seed: int = 0) -> np.ndarray:
        """``n`` points (rows): box corners (at most 256), face centres, centre, then uniform random."""
        lo, hi = self.lo, self.hi
        k = len(lo)
        free = [i for i in range(k) if hi[i] > lo[i]]
        pts = []
        corners = itertools.product(*[(lo[i], hi[i]) if i in free else (lo[i],) for i in range(k)])
        pts.extend(np.array(c) for c in itertools.islice(corners, 256))
        mid = (lo + hi) / 2
        for i in free:
            for side in (lo[i], hi[i]):
                p = mid.copy()
                p[i] = side
                pts.append(p)
        pts.append(mid)
        rng = np.random.default_rng(seed)
        rest = max(n - len(pts), 0)
        pts.extend(lo + (hi - lo) * rng.random((rest, k)))
        return np.array(pts[: max(n, len(pts))])

    def describe(self) -> dict:
        return {
            "name": self.name,
            "box": {b[0]: [num(b[1]), num(b[2])] for b in self.box},
            "description": self.description,
        }


def _eval_float(F: ca.Function, pts: np.ndarray) -> list[np.ndarray]:
    """Outputs of ``F`` (scalar inputs) at every row of ``pts``; one (n_pts, nnz) array per output."""
    Fm = F.map(pts.shape[0])
    res = Fm(*[pts[:, i] for i in range(pts.shape[1])])
    if F.n_out() == 1:
        res = [res]
    return [np.array(ca.DM(r).full(), float).reshape(F.nnz_out(i), pts.shape[0]).T for i, r in enumerate(res)]


def _mp_point(F: ca.Function, p, dps, record=None):
    vals = [[mpmath.mpf(float(v))] for v in p]
    return T.evaluate_mp(F, vals, dps=dps, record=record)


def _point_dict(domain: Domain, p) -> dict:
    return {n: num(v, 12) for n, v in zip(domain.names, p, strict=True)}


def _sym_vars(domain: Domain):
    out = []
    for name, lo, hi in domain.box:
        if lo == hi:
            out.append(T.exact_constant(lo))
        else:
            extra = {"positive": True} if lo > 0 else ({"negative": True} if hi < 0 else {})
            out.append(sympy.Symbol(name, real=True, **extra))
    return out


def is_zero(expr) -> tuple[bool, str]:
    """Whether sympy shows ``expr`` ≡ 0 (expand / cancel, then simplify when small)."""
    expr = sympy.sympify(expr)
    if expr == 0:
        return True, "identical"
    ops = sympy.count_ops(expr)
    if ops > SYMBOLIC_MAX_OPS:
        return False, f"too large for sympy ({ops} operations)"
    e = sympy.expand(expr)
    if e == 0:
        return True, "expand"
    e = sympy.cancel(sympy.together(e))
    if e == 0:
        return True, "cancel"
    e = sympy.simplify(e)
    if e == 0:
        return True, "simplify"
    e = sympy.simplify(sympy.expand_trig(e))
    if e == 0:
        return True, "expand_trig + simplify"
    return False, "sympy could not reduce the difference to 0"


# ---------------------------------------------------------------------------
def check_identity(
    lhs: ca.Function,
    rhs: ca.Function,
    domain: Domain,
    *,
    n_points: int = 1000,
    dps: int = 50,
    seed: int = 0,
    symbolic: bool = True,
    max_groups: int = 4,
) -> Result:
    """Check lhs ≡ rhs (componentwise) on ``domain``.

    Both Functions have scalar inputs named like the domain's inputs and one output
    each (same shape). mpmath at ``dps`` digits on ``n_points`` points; the relative
    mismatch at a point is |l − r| / max(|l|, |r|, 1e-12·S), S the largest |value| on the
    domain. ``refuted`` above :data:`REFUTE_RTOL` (re-checked at 2·dps digits at the
    worst point); below :data:`HOLD_RTOL` the points are grouped by branch signature and
    sympy tries to reduce the difference to 0 on each group's branch: ``proved`` when it
    does on all, else ``holds-numerically``.
    """
    L, R = domain.compose(lhs), domain.compose(rhs)
    pts = domain.points(n_points, seed)
    sigs, lv, rv = [], [], []
    for p in pts:
        rec_l, rec_r = [], []
        lo = _mp_point(L, p, dps, rec_l)[0]
        ro = _mp_point(R, p, dps, rec_r)[0]
        if len(lo) != len(ro):
            raise ValueError(f"lhs and rhs of different sizes ({len(lo)} vs {len(ro)})")
        sigs.append((tuple(rec_l), tuple(rec_r)))
        lv.append(lo)
        rv.append(ro)
    with mpmath.workdps(dps):
        finite = [all(mpmath.isfinite(a) for a in lo + ro) for lo, ro in zip(lv, rv, strict=True)]
        scale = max([max(abs(a) for a in lo + ro) for lo, ro, ok in zip(lv, rv, finite, strict=True) if ok] or [1])
        floor = max(scale * mpmath.mpf("1e-12"), mpmath.mpf("1e-300"))
        errs = []
        for lo, ro, ok in zip(lv, rv, finite, strict=True):
            if not ok:
                errs.append(mpmath.inf)
                continue
            errs.append(max(abs(a - b) / max(abs(a), abs(b), floor) for a, b in zip(lo, ro, strict=True)))
        worst = int(np.argmax([float(min(e, 1e300)) for e in errs]))
        max_err = errs[worst]
    ev = {
        "points": len(pts),
        "digits": dps,
        "max_rel_error": num(float(min(max_err, 1e300)), 3),
        "domain": domain.describe(),
    }
    n_bad = sum(not ok for ok in finite)
    if n_bad:
        ev["non_finite_points"] = n_bad
    if max_err > REFUTE_RTOL:
        p = pts[worst]
        lo2, ro2 = _mp_point(L, p, 2 * dps)[0], _mp_point(R, p, 2 * dps)[0]
        with mpmath.workdps(2 * dps):
            err2 = max(abs(a - b) / max(abs(a), abs(b), floor) for a, b in zip(lo2, ro2, strict=True))
        ev["counterexample"] = {
            "point": _point_dict(domain, p),
            "lhs": [mpmath.nstr(a, 12) for a in lo2],
            "rhs": [mpmath.nstr(b, 12) for b in ro2],
            "rel_error_at_2x_digits": num(float(min(err2, 1e300)), 3),
        }
        ev["mismatching_points"] = sum(e > REFUTE_RTOL for e in errs)
        return Result("refuted" if err2 > REFUTE_RTOL else "inconclusive", ev)
    if max_err > HOLD_RTOL:
        return Result("inconclusive", ev)
    if not symbolic:
        return Result("holds-numerically", ev)
    groups: dict = {}
    for p, s in zip(pts, sigs, strict=True):
        groups.setdefault(s, p)
    ev["branch_groups"] = len(groups)
    if len(groups) > max_groups:
        ev["symbolic"] = f"not tried: {len(groups)} branch groups on the domain"
        return Result("holds-numerically", ev)
    sym = _sym_vars(domain)
    methods = []
    for ref in groups.values():
        refv = [[float(v)] for v in ref]
        vals = [[s] for s in sym]
        le = T.to_sympy(L, vals, reference=refv)[0]
        re = T.to_sympy(R, vals, reference=refv)[0]
        for a, b in zip(le, re, strict=True):
            ok, how = is_zero(a - b)
            if not ok:
                ev["symbolic"] = how
                return Result("holds-numerically", ev)
            methods.append(how)
    ev["symbolic"] = "difference reduced to 0 by sympy on every branch group (" + ", ".join(sorted(set(methods))) + ")"
    return Result("proved", ev)


# ---------------------------------------------------------------------------
def _nlp_maximise(G: ca.Function, domain: Domain, starts: np.ndarray):
    """Multi-start IPOPT: maximise the scalar output of G over the box; best (x, g)."""
    free = [i for i, b in enumerate(domain.box) if b[2] > b[1]]
    v = ca.SX.sym("v", len(free))
    full = []
    k = 0
    for i, b in enumerate(domain.box):
        if i in free:
            full.append(v[k])
            k += 1
        else:
            full.append(b[1])
    g = G(*full)
    opts = {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes", "ipopt.max_iter": 200}
    solver = ca.nlpsol("maximise", "ipopt", {"x": v, "f": -g}, opts)
    lo, hi = domain.lo[free], domain.hi[free]
    best_x, best_g = None, -np.inf
    for s in starts:
        try:
            sol = solver(x0=s[free], lbx=lo, ubx=hi)
        except RuntimeError:
            continue
        gx = -float(sol["f"])
        if np.isfinite(gx) and gx > best_g:
            x = s.copy()
            x[free] = np.clip(np.array(sol["x"]).ravel(), lo, hi)
            best_x, best_g = x, gx
    return best_x, best_g


def check_inequality(
    g: ca.Function,
    domain: Domain,
    *,
    n_samples: int = 4000,
    n_starts: int = 6,
    dps: int = 50,
    seed: int = 0,
    prover: Callable | None = None,
) -> Result:
    """Check g ≤ 0 on ``domain`` (``g`` a Function with one scalar output).

    Dense sampling (the domain's points) in double precision, then IPOPT maximising g
    from the ``n_starts`` best samples. The best point found is re-evaluated in mpmath at
    ``dps`` digits: ``refuted`` when g > 0 there (the counterexample), otherwise
    ``holds-numerically`` with the number of points and the best margin −max g.
    ``prover(domain) -> bool`` (optional) may turn a hold into ``proved``.
    """
    G = domain.compose(g)
    pts = domain.points(n_samples, seed)
    vals = _eval_float(G, pts)[0][:, 0]
    finite = np.isfinite(vals)
    order = np.argsort(np.where(finite, -vals, np.inf))
    starts = pts[order[:n_starts]]
    x_opt, g_opt = _nlp_maximise(G, domain, starts)
    best_i = int(order[0])
    cand = [(float(vals[best_i]), pts[best_i])]
    if x_opt is not None:
        cand.append((g_opt, x_opt))
    g_best, x_best = max(cand, key=lambda t: t[0])
    with mpmath.workdps(dps):
        g_mp = _mp_point(G, x_best, dps)[0][0]
    ev = {
        "samples": len(pts),
        "starts": len(starts),
        "max_g": num(g_best),
        "max_g_mp": mpmath.nstr(g_mp, 12),
        "argmax": _point_dict(domain, x_best),
        "domain": domain.describe(),
    }
    if (~finite).any():
        ev["non_finite_samples"] = int((~finite).sum())
    if g_mp > 0:
        ev["counterexample"] = {"point": _point_dict(domain, x_best), "g": mpmath.nstr(g_mp, 12), "digits": dps}
        return Result("refuted", ev)
    ev["margin"] = num(-g_best)
    if prover is not None and prover(domain):
        return Result("proved", ev)
    return Result("holds-numerically", ev)


# ---------------------------------------------------------------------------
def one_sided_derivatives(f: ca.Function, var: str, point, params: dict, order: int, side: int, offset=1e-6):
    """Exact derivatives 0 … ``order`` of the branch of ``f`` active just ``side`` (±1) of ``point``.

    The branch expression comes from the tape (branches resolved at point + side·offset),
    is differentiated by sympy in ``var`` and evaluated at ``point``; the other inputs
    are the exact numbers ``params``.
    """
    x = sympy.Symbol(var, real=True)
    p_exact = T.exact_constant(float(point))
    values, ref = [], []
    for i in range(f.n_in()):
        name = f.name_in(i)
        if name == var:
            values.append([x])
            ref.append([float(point) + side * offset * max(1.0, abs(float(point)))])
        else:
            values.append([T.exact_constant(float(params[name]))])
            ref.append([float(params[name])])
    expr = T.to_sympy(f, values, reference=ref)[0][0]
    out = []
    for j in range(order + 1):
        out.append(sympy.simplify(sympy.diff(expr, x, j).subs(x, p_exact)))
    return out


def check_smoothness(
    f: ca.Function,
    var: str,
    breakpoints,
    params: dict,
    claimed_order: int,
    *,
    dps: int = 50,
) -> Result:
    """Check that ``f`` is C^claimed_order in ``var`` across each breakpoint.

    At every breakpoint the one-sided derivatives 0 … claimed_order + 1 of the branches
    left and right are computed exactly (:func:`one_sided_derivatives`). The order of
    continuity found is the largest k with equal derivatives 0 … k at every breakpoint.
    ``proved`` when k ≥ claimed_order (exact equality), ``refuted`` otherwise, naming the
    breakpoint, the derivative order and both one-sided values.
    """
    per_bp = []
    order_found = claimed_order + 1
    first_jump = None
    for b in breakpoints:
        left = one_sided_derivatives(f, var, b, params, claimed_order + 1, -1)
        right = one_sided_derivatives(f, var, b, params, claimed_order + 1, +1)
        k_here = claimed_order + 1
        for j, (a, c) in enumerate(zip(left, right, strict=True)):
            if sympy.simplify(a - c) != 0:
                k_here = j - 1
                if first_jump is None or j - 1 < order_found:
                    first_jump = {"breakpoint": num(b), "derivative": j, "left": str(a), "right": str(c)}
                    first_jump["left_value"] = num(sympy.N(a, dps))
                    first_jump["right_value"] = num(sympy.N(c, dps))
                break
        order_found = min(order_found, k_here)
        per_bp.append(
            {
                "breakpoint": num(b),
                "continuous_derivatives": k_here,
                "left": [str(v) for v in left],
                "right": [str(v) for v in right],
            }
        )
    ev = {
        "variable": var,
        "params": {k: num(v) for k, v in params.items()},
        "claimed_order": claimed_order,
        "order_found": order_found,
        "breakpoints": per_bp,
        "method": "branch expressions from the tape; sympy derivatives evaluated exactly at the breakpoint",
    }
    if order_found >= claimed_order:
        return Result("proved", ev)
    ev["counterexample"] = first_jump
    return Result("refuted", ev)


# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RunOutcome:
    """What one simulated run says about a stability claim."""

    label: str
    reached: bool
    stalled: bool
    min_clearance: float | None
    final_distance: float
    details: dict


def check_runs(outcomes: list[RunOutcome], *, clearance: float | None = None, need_reach=True) -> Result:
    """A stability claim over simulated runs.

    ``refuted`` by a run that stalls at an equilibrium away from the target (when
    ``need_reach``) or comes closer than ``clearance`` to an obstacle; ``inconclusive``
    when a run neither reaches nor stalls (still moving at the horizon); otherwise
    ``holds-numerically`` with the number of runs.
    """
    fails, open_ = [], []
    for o in outcomes:
        if clearance is not None and o.min_clearance is not None and o.min_clearance < clearance:
            fails.append({"run": o.label, "why": f"clearance {o.min_clearance:.4g} < {clearance:g}", **o.details})
        elif need_reach and not o.reached:
            if o.stalled:
                fails.append(
                    {"run": o.label, "why": f"stalls at an equilibrium at distance {o.final_distance:.4g}", **o.details}
                )
            else:
                open_.append({"run": o.label, "why": "still moving at the horizon", **o.details})
    ev = {"runs": len(outcomes), "failures": len(fails)}
    clear = [o.min_clearance for o in outcomes if o.min_clearance is not None]
    if clear:
        ev["min_clearance"] = num(min(clear))
    if fails:
        ev["counterexample"] = fails[0]
        ev["failing_runs"] = [f["run"] for f in fails]
        return Result("refuted", ev)
    if open_:
        ev["open_runs"] = open_
        return Result("inconclusive", ev)
    return Result("holds-numerically", ev)


def check_relations(values: dict, relations: list[tuple[str, Callable[[dict], bool]]]) -> Result:
    """A figure's claim as named relations between named numbers (all must hold)."""
    failed = [text for text, rel in relations if not rel(values)]
    ev = {"values": {k: num(v) if isinstance(v, float | int) else v for k, v in values.items()}}
    ev["relations"] = [text for text, _ in relations]
    if failed:
        ev["failed"] = failed
        return Result("refuted", ev)
    return Result("holds-numerically", ev)
