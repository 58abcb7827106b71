"""Validation of numbers in settings (scenario files, ``[mpc]``, C parameter structs)."""

from __future__ import annotations

import math
import numbers


def check_number(value, key: str, *, error, positive=False, negative=False, nonnegative=False, integer=False):
    """Validate one number: a real (or integer) that is finite and has the asked sign.

    Any real number type is accepted (``int``, ``float``, numpy scalars such as ``np.int64``
    and ``np.float32``, ``Fraction``), never a ``bool`` or a string. Returns it as a Python
    ``float`` (``int`` when ``integer``). Raises ``error(key, condition)`` (e.g.
    :class:`~wheelbot_cas.config.scenario.ScenarioError`): the one validator of scenario files,
    ``[mpc]`` settings and the C parameter structs.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # np.bool_ is no numbers.Real
        kind = "an integer" if integer else "a number"
        raise error(key, f"must be {kind}, got {type(value).__name__} {value!r}")
    if integer and not isinstance(value, numbers.Integral):
        raise error(key, f"must be an integer, got {value!r}")
    try:
        as_float = float(value)
    except OverflowError:  # an int (or Fraction) beyond the double range: 10**400
        digits = int(abs(int(value)).bit_length() * math.log10(2)) + 1  # str() of a huge int is refused
        raise error(
            key, f"must be finite (within the double range, |x| < 1.8e308), got a number of about {digits} digits"
        ) from None
    if not math.isfinite(as_float):
        raise error(key, f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise error(key, f"must be > 0, got {value!r}")
    if negative and value >= 0:
        raise error(key, f"must be < 0, got {value!r}")
    if nonnegative and value < 0:
        raise error(key, f"must be >= 0, got {value!r}")
    return int(value) if integer else as_float
