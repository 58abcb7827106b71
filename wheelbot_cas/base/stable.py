"""CPU-independent numbers for everything that reaches a committed text file.

numpy dispatches its transcendental ufuncs (``exp``, ``log``, ``tan``, ``arctan``,
``arctan2``, ``tanh``, ``power``, complex ``exp``, …) and ``argsort`` to code chosen for
the CPU at run time: on an Intel CPU with AVX-512 they return other last bits (and another
order of ties) than on an AVX2 machine. A committed file regenerated on one machine then
differs from the one regenerated on the other.

This module is the rule for generated files:

* elementwise transcendental functions are **correctly rounded** (MPFR through gmpy2, which
  rounds correctly by specification; mpmath at :data:`PRECISION_BITS` bits where gmpy2 is
  missing): the result is the double nearest to the exact value, on any CPU and any libm;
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

#: working precision of the mpmath fallback (double has 53 bits)
PRECISION_BITS = 128

_CTX = mpmath.MPContext()
_CTX.prec = PRECISION_BITS

try:  # MPFR rounds every function correctly by specification: the same double as mpmath's, faster
    import gmpy2

    _IEEE = gmpy2.ieee(64)  # 53-bit mantissa, double's exponent range and subnormals
except ImportError:  # pragma: no cover - gmpy2 is a dependency; mpmath gives the same doubles
    gmpy2 = None


def _elementwise(name: str, *arrays) -> np.ndarray:
    """The correctly rounded ``name`` (an MPFR / mpmath function) of each element."""
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in arrays))
    flat = [a.ravel().tolist() for a in arrays]
    if gmpy2 is not None:
        fn = getattr(gmpy2, name)
        with gmpy2.context(_IEEE):
            res = [float(fn(*args)) for args in zip(*flat, strict=True)]
    else:
        fn = {"exp": _CTX.exp, "log": _CTX.log, "sin": _CTX.sin, "cos": _CTX.cos, "hypot": _CTX.hypot}[name]
        res = [float(fn(*(_CTX.mpf(a) for a in args))) for args in zip(*flat, strict=True)]
    return np.array(res, dtype=float).reshape(arrays[0].shape)


def exp(x) -> np.ndarray:
    """Correctly rounded e^x, elementwise."""
    return _elementwise("exp", x)


def log(x) -> np.ndarray:
    """Correctly rounded natural logarithm, elementwise (x > 0)."""
    return _elementwise("log", x)


def sin(x) -> np.ndarray:
    """Correctly rounded sine, elementwise."""
    return _elementwise("sin", x)


def cos(x) -> np.ndarray:
    """Correctly rounded cosine, elementwise."""
    return _elementwise("cos", x)


def hypot(x, y) -> np.ndarray:
    """Correctly rounded √(x² + y²), elementwise."""
    return _elementwise("hypot", x, y)


def wrap_angle(x) -> np.ndarray:
    """x − 2πk in (−π, π] (the exact 2π, not its double), elementwise; mpmath at :data:`PRECISION_BITS` bits."""

    def wrap(a):
        a = _CTX.mpf(a)
        two_pi = 2 * _CTX.pi
        r = a - two_pi * _CTX.floor((a + _CTX.pi) / two_pi)  # [−π, π)
        return float(r + two_pi if r == -_CTX.pi else r)

    v = np.asarray(x, dtype=float)
    return np.array([wrap(a) for a in v.ravel().tolist()], dtype=float).reshape(v.shape)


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
