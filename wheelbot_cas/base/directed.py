"""Exact numbers shown with a few significant digits, rounded in a stated direction.

A bound that reaches a committed file (a proved volume, an undecided volume, a margin's lower
bound) is shown with a few significant digits. Rounding it to nearest could overstate a lower
bound or understate an upper one, so it is rounded *down* or *up*, in rational arithmetic:

* the decimal exponent is found exactly (integer comparisons, not ``log10`` of a double, which
  is off by one just below a power of ten and fails for values below the doubles);
* the result ``r`` is a double such that both ``r`` itself and the decimal text ``repr(r)`` are
  on the stated side of the exact value. For ``digits`` ≤ 15 the text is the rounded decimal
  (every such decimal survives the trip through a double); where it would not be (subnormal
  doubles, or an exact value within half an ulp of the decimal), ``r`` is stepped outward to the
  next double until both hold;
* beyond the doubles: rounding up a positive value below the least double gives the least
  positive double (never 0), rounding down a value above the largest gives the largest double,
  rounding up gives ``inf``; and symmetrically for negative values.
"""

from __future__ import annotations

import math
from fractions import Fraction
from numbers import Rational

__all__ = ["round_down", "round_up"]


def round_down(x: Rational | float, digits: int) -> float:
    """The largest ``digits``-significant-digit decimal ≤ ``x``, as a double that is ≤ ``x`` too.

    Parameters
    ----------
    x : Fraction, int or float
        The exact value (a float is read exactly).
    digits : int
        Significant digits, 1 to 15.

    Returns
    -------
    float
        ``r`` with ``r ≤ x`` and ``Fraction(repr(r)) ≤ x``.
    """
    return _directed(x, digits, down=True)


def round_up(x: Rational | float, digits: int) -> float:
    """The least ``digits``-significant-digit decimal ≥ ``x``, as a double ``r`` with ``r ≥ x`` and
    ``Fraction(repr(r)) ≥ x`` (parameters as :func:`round_down`)."""
    return _directed(x, digits, down=False)


def _exponent(q: Fraction, digits: int) -> int:
    """The ``e`` with ``10**(digits-1) ≤ q / 10**e < 10**digits`` for ``q > 0`` (exact)."""
    e = math.floor((q.numerator.bit_length() - q.denominator.bit_length()) * math.log10(2)) - digits + 1
    while q >= Fraction(10) ** (e + digits):
        e += 1
    while q < Fraction(10) ** (e + digits - 1):
        e -= 1
    return e


def _directed(x, digits: int, *, down: bool) -> float:
    if isinstance(x, bool) or not isinstance(x, (Rational, float)):
        raise TypeError(f"a rational or float is needed to round, not {type(x).__name__}")
    if not isinstance(digits, int) or not 1 <= digits <= 15:
        raise ValueError(f"digits must be an integer from 1 to 15, not {digits!r}")
    if isinstance(x, float) and not math.isfinite(x):
        if math.isnan(x):
            raise ValueError("NaN has no directed rounding")
        return x
    q = Fraction(x)
    if q == 0:
        return 0.0
    if q < 0:
        return -_directed(-q, digits, down=not down)
    step = Fraction(10) ** _exponent(q, digits)
    k = q / step
    d = (math.floor(k) if down else math.ceil(k)) * step
    try:
        r = float(d)
    except OverflowError:
        r = math.inf
    if r == math.inf and down:
        r = math.nextafter(math.inf, 0.0)
    if r == 0.0 and not down:
        r = math.ulp(0.0)
    side = math.inf if not down else -math.inf

    def wrong(v: float) -> bool:
        if math.isinf(v):
            return False
        w, t = Fraction(v), Fraction(repr(v))
        return (w > q or t > q) if down else (w < q or t < q)

    while wrong(r):
        r = math.nextafter(r, side)
    return r
