"""Review hunt9's open items (session 15): an ExactConstant is read-only, and an exact value Python cannot print
(an integer of more than ``sys.get_int_max_str_digits()`` digits in it) is a clear error, not a crash mid-check."""

from __future__ import annotations

import pickle
import sys

import casadi as ca
import pytest
import sympy

from wheelbot_cas.tape import interpreter
from wheelbot_cas.tape.interpreter import ExactConstant
from wheelbot_cas.verify import checkers

X = ca.SX.sym("x")
#: sin(10**10000): its expression holds a 10 001-digit integer (> Python's default limit of 4 300)
HUGE = sympy.sin(sympy.Integer(10) ** 10000)


@pytest.mark.parametrize("key", ["exact", "name", "other"])
def test_an_exact_constant_cannot_be_changed_after_it_is_made(key):
    # a reassigned exact would leave the double (what sampling and IPOPT use) the old number's
    c = ExactConstant("c", sympy.sqrt(2))
    with pytest.raises(AttributeError, match="read-only"):
        setattr(c, key, sympy.pi)
    assert c.exact == sympy.sqrt(2) and c.name == "c" and float(c) == float(sympy.sqrt(2))
    with pytest.raises(AttributeError, match="read-only"):
        del c.exact
    back = pickle.loads(pickle.dumps(c))
    assert (back.name, back.exact, float(back)) == ("c", sympy.sqrt(2), float(c))
    assert interpreter.PI.exact == sympy.pi


def test_an_exact_constant_python_cannot_print_is_refused_when_made():
    assert sys.get_int_max_str_digits() < 10001  # the interpreter's limit that this case is beyond
    with pytest.raises(ValueError, match=r"ExactConstant 'b': its expression holds an integer of more than"):
        ExactConstant("b", HUGE)


@pytest.mark.parametrize(
    ("breakpoints", "domain", "named"),
    [([HUGE], (-1.0, 1.0), r"breakpoints\[0\]"), ([0.3], (HUGE, 1.0), "domain end a")],
    ids=["breakpoint", "domain-end"],
)
def test_check_smoothness_names_a_value_it_cannot_print(breakpoints, domain, named):
    f = ca.Function("f", [X], [ca.if_else(X > 0.3, X, 0)], ["x"], ["o"])
    with pytest.raises(ValueError, match=rf"check_smoothness: {named}: its expression holds an integer of more than"):
        checkers.check_smoothness(f, "x", breakpoints, {}, 0, domain=domain)
