"""CPU-independent numbers for everything that reaches a committed text file.

numpy dispatches its transcendental ufuncs (``exp``, ``log``, ``tan``, ``arctan``,
``arctan2``, ``tanh``, ``power``, complex ``exp``, …) and ``argsort`` to code chosen for
the CPU at run time: on an Intel CPU with AVX-512 they return other last bits (and another
order of ties) than on an AVX2 machine. A committed file regenerated on one machine then
differs from the one regenerated on the other.

This module is the rule for generated files:

* elementwise transcendental functions are **correctly rounded** (mpmath at
  :data:`PRECISION_BITS` bits, then rounded once to a double): the result is the double
  nearest to the exact value, on any CPU and any libm;
* a choice among candidates (the worst points, the best start, an argmax) is made by
  :func:`stable_order`: values rounded to a stated number of significant digits, ties
  broken by the candidates' index (a stable sort, whose result is unique).

IEEE operations (+, −, ×, /, √, comparisons, ``hypot`` of doubles is avoided) and the
CasADi virtual machine (scalar libm, the same code on every x86-64 CPU with FMA) need
nothing from here.
"""

from __future__ import annotations

import mpmath
import numpy as np

__all__ = ["PRECISION_BITS", "exp", "log", "sin", "cos", "hypot", "wrap_angle", "stable_order", "stable_argmax"]

#: working precision of the correctly rounded functions (double has 53 bits)
PRECISION_BITS = 128

_CTX = mpmath.MPContext()
_CTX.prec = PRECISION_BITS


def _elementwise(fn, *arrays) -> np.ndarray:
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
    out = np.empty(arrays[0].shape, dtype=float)
    flat = [a.ravel() for a in arrays]
    res = out.ravel()
    for i in range(res.size):
        res[i] = float(fn(*(_CTX.mpf(float(a[i])) for a in flat)))
    return out


def exp(x) -> np.ndarray:
    """Correctly rounded e^x, elementwise."""
    return _elementwise(_CTX.exp, x)


def log(x) -> np.ndarray:
    """Correctly rounded natural logarithm, elementwise (x > 0)."""
    return _elementwise(_CTX.log, x)


def sin(x) -> np.ndarray:
    """Correctly rounded sine, elementwise."""
    return _elementwise(_CTX.sin, x)


def cos(x) -> np.ndarray:
    """Correctly rounded cosine, elementwise."""
    return _elementwise(_CTX.cos, x)


def hypot(x, y) -> np.ndarray:
    """Correctly rounded √(x² + y²), elementwise."""
    return _elementwise(lambda a, b: _CTX.sqrt(a * a + b * b), x, y)


def wrap_angle(x) -> np.ndarray:
    """x − 2πk in (−π, π], correctly rounded (the exact 2π, not its double), elementwise."""

    def wrap(a):
        two_pi = 2 * _CTX.pi
        r = a - two_pi * _CTX.floor((a + _CTX.pi) / two_pi)  # [−π, π)
        return r + two_pi if r == -_CTX.pi else r

    return _elementwise(wrap, x)


def _key(values, digits: int) -> np.ndarray:
    """``values`` rounded to ``digits`` significant digits (NaN and ±inf kept), as doubles."""
    v = np.asarray(values, dtype=float)
    return np.array([float(f"{x:.{digits - 1}e}") if np.isfinite(x) else x for x in v.ravel()]).reshape(v.shape)


def stable_order(values, *, descending: bool = False, digits: int = 12) -> np.ndarray:
    """Indices that sort ``values`` (1-D), the same on every CPU.

    Values are compared rounded to ``digits`` significant digits, so two values that differ
    only in their last bits (the noise of one arithmetic or another) tie; ties keep the order
    of their indices. NaN sorts last in both directions.

    Parameters
    ----------
    values : array_like
        The values to order.
    descending : bool
        Largest first.
    digits : int
        Significant digits compared.
    """
    key = _key(values, digits)
    nan = np.isnan(key)
    key = np.where(nan, 0.0, -key if descending else key)
    return np.lexsort((np.arange(key.size), key, nan))


def stable_argmax(values, *, digits: int = 12) -> int:
    """Index of the largest of ``values`` at ``digits`` significant digits; the first of ties."""
    return int(stable_order(values, descending=True, digits=digits)[0])
