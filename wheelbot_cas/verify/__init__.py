"""Verification: claims on the graph turned into verdicts with evidence.

The public entry points check a formula of your own::

    import casadi as ca
    from wheelbot_cas.verify import check_identity, check_inequality, PI

    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [ca.sin(x) ** 2 + ca.cos(x) ** 2], ["x"], ["out"])
    one = ca.Function("one", [x], [ca.SX(1)], ["x"], ["out"])
    check_identity(f, one, {"x": (-3.0, 3.0)}).verdict           # 'proved'

A verdict is one of ``proved`` (a proof: symbolic on every branch, or interval arithmetic
on the whole box), ``holds-numerically`` (no counterexample, no proof; the evidence says
how much was left undecided), ``refuted`` (with a counterexample re-evaluated at high
precision) and ``inconclusive``.

Constants are what they are: a tape constant is its double's exact binary value (``0.1``
is 3602879701896397 / 2**55, ``ca.pi`` is 884279719003555 / 2**48, not π). A claim that
needs the exact π takes it as an input and fixes it in the box: ``{"pi": PI}``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from wheelbot_cas.tape import interpreter
from wheelbot_cas.tape.interpreter import PI, SQRT2, E, ExactConstant
from wheelbot_cas.verify import checkers
from wheelbot_cas.verify.checkers import VERDICTS, Result

__all__ = ["check_identity", "check_inequality", "Result", "VERDICTS", "PI", "SQRT2", "E", "ExactConstant"]


def _domain(fs: list[ca.Function], box: dict) -> checkers.Domain:
    """A :class:`checkers.Domain` on the named inputs of ``fs`` from ``box`` (name -> (lo, hi) or a number)."""
    if not isinstance(box, dict):
        raise TypeError(f"box must be a dict input name -> (lo, hi), got {type(box).__name__}")
    names: list[str] = []
    for f in fs:
        for i in range(f.n_in()):
            if f.nnz_in(i) != 1 or f.size_in(i) != (1, 1):
                raise ValueError(f"{f.name()}: input {f.name_in(i)!r} is not a scalar")
            if f.name_in(i) not in names:
                names.append(f.name_in(i))
    missing = [n for n in names if n not in box]
    if missing:
        raise KeyError(f"box gives no range for input(s) {missing} of {', '.join(f.name() for f in fs)}")
    extra = sorted(set(box) - set(names))
    if extra:
        raise KeyError(f"box names {extra}, which are not inputs of {', '.join(f.name() for f in fs)}")
    entries = []
    for n in names:
        r = box[n]
        pair = isinstance(r, tuple | list) and len(r) == 2
        ends = r if pair else (r, r)
        # a number (an ExactConstant is a float) fixes the input, a pair (lo, hi) is its range; anything else (a
        # string, None, a 3-tuple, a bool) is a clear error, not a Python unpacking message or a silent float("0.1")
        if (
            isinstance(r, bool)
            or not (pair or isinstance(r, int | float | np.integer | np.floating))
            or not all(isinstance(e, int | float | np.integer | np.floating) and not isinstance(e, bool) for e in ends)
        ):
            raise ValueError(f"box[{n!r}] = {r!r}: must be a number (a fixed input) or a pair (lo, hi) of numbers")
        for e in ends:
            # float(e) would move an end that is not a double (2**53 + 1, a long double): the verdict would be about
            # another box (found in review: x − 2⁵³ ≤ 0 was proved on [0, 2⁵³ + 1])
            if not isinstance(e, float) and checkers.box_end_double(e) is None:  # a float (np.float64) is a double
                raise ValueError(
                    f"box[{n!r}] = {r!r}: {e!r} is not a double (beyond the double range, or between two doubles);"
                    " give a double, or an ExactConstant for an exact number"
                )
        lo, hi = (e if isinstance(e, ExactConstant) else float(e) for e in ends)
        if not lo <= hi:
            raise ValueError(f"box[{n!r}] = ({lo!r}, {hi!r}): lo must be ≤ hi")
        entries.append((n, lo, hi))
    text = "box " + ", ".join(f"{n} ∈ [{lo!r}, {hi!r}]" for n, lo, hi in entries)
    return checkers.Domain("box", tuple(entries), lambda v: dict(v), text)


def check_identity(f: ca.Function, g: ca.Function, box: dict, **options) -> Result:
    """Check f ≡ g on a box.

    Parameters
    ----------
    f, g : casadi.Function
        SX (or expandable MX) Functions with named scalar inputs and one output of the same
        shape; ``g``'s inputs are matched to ``f``'s by name.
    box : dict
        Input name -> ``(lo, hi)`` (floats, or :data:`PI`-like :class:`ExactConstant` s), or a
        single number / constant to fix an input (``{"pi": PI}`` reads π exactly).
    **options
        Passed to :func:`checkers.check_identity` (``n_points``, ``dps``, ``seed``,
        ``symbolic``, ``max_groups``, ``cover``).

    Returns
    -------
    Result
        ``verdict``, ``evidence`` (JSON-able), ``counterexample`` (input name -> double, or None).

    Notes
    -----
    ``proved`` means: every branch of the tapes (every comparison, ``if_else``, ``fmin``/``fmax``,
    ``fabs``, ``sign``, ``floor``/``ceil``/``fmod`` outcome) that may occur on the box was found by
    interval arithmetic, and sympy reduced f − g to 0 on each of them (or showed it empty). See
    :func:`checkers.check_identity`.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> f = ca.Function("f", [x], [x + ca.fmax(0, 1e-10 - (x - 0.3) ** 2)], ["x"], ["out"])
    >>> g = ca.Function("g", [x], [x], ["x"], ["out"])
    >>> r = check_identity(f, g, {"x": (0.0, 1.0)})
    >>> r.verdict
    'refuted'
    """
    dom = _domain([f, g], box)
    return checkers.check_identity(_on(f, dom.names), _on(g, dom.names), dom, **options)


def check_inequality(g: ca.Function, box: dict, **options) -> Result:
    """Check g ≤ 0 on a box.

    Parameters
    ----------
    g : casadi.Function
        Named scalar inputs, one scalar output.
    box : dict
        As for :func:`check_identity`.
    **options
        Passed to :func:`checkers.check_inequality` (``n_samples``, ``n_starts``, ``dps``, ``seed``,
        ``prover``).

    Returns
    -------
    Result
        ``proved`` when interval arithmetic shows g ≤ 0 on every sub-box; ``refuted`` with a
        point where g > 0 at 100 digits (found by sampling, IPOPT, a box on which the interval
        enclosure of g is > 0, or a branch boundary); else ``holds-numerically``.

    Examples
    --------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x")
    >>> g = ca.Function("g", [x], [ca.sin(x) - 1], ["x"], ["out"])
    >>> check_inequality(g, {"x": (-10.0, 10.0)}).verdict
    'proved'
    """
    dom = _domain([g], box)
    return checkers.check_inequality(_on(g, dom.names), dom, **options)


def _on(f: ca.Function, names: list[str]) -> ca.Function:
    """``f`` with inputs ``names`` (those it does not have are unused)."""
    if list(f.name_in()) == names:
        return f
    v = {n: ca.SX.sym(n) for n in names}
    # f's own trees (interpreter.exact_call), not f.call: a rebuild through SX's simplifying constructors turns a
    # tape's 0·log(x) into 0 (found in review: 0 ≡ 0·log(x) was *proved* on x ∈ [−1, 1] when the two sides' inputs
    # came in different orders)
    out = interpreter.exact_call(f, [v[f.name_in(i)] for i in range(f.n_in())])
    return ca.Function(f.name(), list(v.values()), out, names, list(f.name_out()))
