"""Validation of numbers in settings (scenario files, ``[mpc]``, C parameter structs)."""

from __future__ import annotations

import math


def check_number(value, key: str, *, error, positive=False, negative=False, nonnegative=False, integer=False):
    """Validate one number: a real (or integer) that is finite and has the asked sign.

    Returns it as ``float`` (``int`` when ``integer``). Raises ``error(key, condition)``
    (e.g. :class:`~wheelbot_cas.scenario.ScenarioError`): the one validator of scenario
    files, ``[mpc]`` settings and the C parameter structs.
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        kind = "an integer" if integer else "a number"
        raise error(key, f"must be {kind}, got {type(value).__name__} {value!r}")
    if integer and not isinstance(value, int):
        raise error(key, f"must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise error(key, f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise error(key, f"must be > 0, got {value!r}")
    if negative and value >= 0:
        raise error(key, f"must be < 0, got {value!r}")
    if nonnegative and value < 0:
        raise error(key, f"must be >= 0, got {value!r}")
    return value if integer else float(value)
