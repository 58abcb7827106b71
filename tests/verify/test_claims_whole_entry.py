"""verify/__init__.py's entry points, table-driven: the domain a box dict becomes, and every refusal (issue 17).

The public ``check_identity(f, g, box)`` / ``check_inequality(g, box)`` turn a box dict into a
:class:`checkers.Domain` (:func:`wheelbot_cas.verify._domain`) and put the Functions on its variables
(:func:`wheelbot_cas.verify._on`). Each row below is a box; what the domain must be (variables in the Functions'
input order, ends as given, the words rebuilt from the box) and each refusal's type and message are worked out
from the row, not from a run. No checker runs here.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import wheelbot_cas.verify as V
from wheelbot_cas.tape import interpreter

X, Y, Z = (ca.SX.sym(n) for n in "xyz")
F = ca.Function("f", [X, Y], [X * Y], ["x", "y"], ["out"])
G = ca.Function("g", [Y, Z], [Y + Z], ["y", "z"], ["out"])

OK = [
    ({"x": (0.0, 1.0), "y": (-2, 3)}, [F], [("x", 0.0, 1.0), ("y", -2.0, 3.0)]),
    ({"y": 0.5, "x": (1, 1)}, [F], [("x", 1.0, 1.0), ("y", 0.5, 0.5)]),  # a number fixes; the Functions' order
    ({"x": [0.0, 2.0], "y": np.float64(1.5), "z": (interpreter.PI, interpreter.PI)}, [F, G], None),
    ({"x": (-interpreter.PI, interpreter.PI), "y": 0, "z": (np.int64(-1), 4)}, [F, G], None),
]


@pytest.mark.parametrize(("box", "fs", "want"), OK)
def test_the_domain_is_the_box(box, fs, want):
    d = V._domain(fs, box)
    names = [n for f in fs for n in f.name_in()]
    names = list(dict.fromkeys(names))  # each input once, first Function first
    assert d.names == names and d.name == "box"
    for n, lo, hi in d.box:
        r = box[n]
        ends = tuple(r) if isinstance(r, tuple | list) else (r, r)
        for got, given in zip((lo, hi), ends, strict=True):
            if isinstance(given, interpreter.ExactConstant):
                assert got is given  # an exact end stays the ExactConstant (not its double)
            else:
                assert type(got) is float and got == float(given)
    if want is not None:
        assert list(d.box) == want
    assert d.description == "box " + ", ".join(f"{n} ∈ [{lo!r}, {hi!r}]" for n, lo, hi in d.box)
    assert d.inputs({"x": 1, "q": 2}) == {"x": 1, "q": 2}  # the identity map


BAD = [
    ([("x", 0, 1)], [F], TypeError, "box must be a dict input name -> (lo, hi), got list"),
    ({"x": (0, 1)}, [F], KeyError, "box gives no range for input(s) ['y'] of f"),
    # eight extra names: their set's order is sorted only by a 1-in-40320 chance of the string hash seed
    ({"x": (0, 1), "y": (0, 1), **dict.fromkeys("wahqbkce", 1)}, [F], KeyError, "box names ['a', 'b', 'c', 'e', 'h',"),
    ({"x": (0, 1), "y": "0.1"}, [F], ValueError, "box['y'] = '0.1': must be a number (a fixed input) or a pair"),
    ({"x": (0, 1), "y": True}, [F], ValueError, "box['y'] = True: must be a number"),
    ({"x": (0, 1), "y": (0, 1, 2)}, [F], ValueError, "box['y'] = (0, 1, 2): must be a number"),
    ({"x": (0, 1), "y": (None, 1)}, [F], ValueError, "box['y'] = (None, 1): must be a number"),
    ({"x": (0, 1), "y": (False, 1)}, [F], ValueError, "box['y'] = (False, 1): must be a number"),
    ({"x": (0, 2**53 + 1), "y": 1}, [F], ValueError, f"box['x'] = (0, {2**53 + 1}): {2**53 + 1} is not a double"),
    ({"x": (2.0, 1.0), "y": 1}, [F], ValueError, "box['x'] = (2.0, 1.0): lo must be ≤ hi"),
]


@pytest.mark.parametrize(("box", "fs", "exc", "text"), BAD)
def test_every_refusal_names_the_key_and_the_condition(box, fs, exc, text):
    with pytest.raises(exc) as e:
        V._domain(fs, box)
    assert text in (e.value.args[0] if exc is KeyError else str(e.value))


def test_a_matrix_input_is_refused_by_name():
    M = ca.SX.sym("m", 2)
    f = ca.Function("fm", [M], [M[0]], ["m"], ["out"])
    with pytest.raises(ValueError, match=r"fm: input 'm' is not a scalar"):
        V._domain([f], {"m": (0.0, 1.0)})


def test_on_puts_a_function_on_the_domains_variables():
    g2 = V._on(G, ["x", "z", "y"])
    assert list(g2.name_in()) == ["x", "z", "y"]
    assert float(g2(10.0, 2.0, 3.0)) == 5.0  # y + z = 3 + 2; x unused
    assert V._on(F, ["x", "y"]) is F  # already in order: the Function itself


def test_the_entry_points_check_on_that_domain(monkeypatch):
    seen = []
    from wheelbot_cas.verify import checkers

    monkeypatch.setattr(
        checkers, "check_identity", lambda f, g, d, **kw: seen.append((f.name_in(), g.name_in(), d, kw)) or "r"
    )
    monkeypatch.setattr(checkers, "check_inequality", lambda g, d, **kw: seen.append((g.name_in(), d, kw)) or "s")
    box = {"x": (0.0, 1.0), "y": 2.0, "z": (1.0, 3.0)}
    assert V.check_identity(F, G, box, n_points=9) == "r"
    assert V.check_inequality(G, {"z": 1.0, "y": (0.0, 1.0)}, seed=3) == "s"
    (fi, gi, d, kw), (gi2, d2, kw2) = seen
    assert fi == gi == ["x", "y", "z"] and d.names == ["x", "y", "z"] and kw == {"n_points": 9}
    assert gi2 == ["y", "z"] and d2.names == ["y", "z"] and kw2 == {"seed": 3}
