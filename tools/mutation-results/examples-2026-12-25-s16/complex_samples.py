"""checkers._sample_doubles 4.

Samples given as complex numbers are refused: "complex samples; give real numbers (np.abs of them for a modulus)";
the mutant compares the dtype kind with "XXcXX", so a complex array falls through to the per-value loop and is
refused by require_double's generic words instead ("… is not a finite double (a complex128, not a Python or numpy
number); give a double"). Still refused (no verdict on complex samples), not a soundness gap. Prints the message.
"""

import numpy as np

from wheelbot_cas.verify import checkers

try:
    checkers.check_bound_along({"a": np.array([1 + 100j, 0.5])}, {"a": 2.0})
except ValueError as exc:
    print(exc)
