"""Attacks on :func:`wheelbot_cas.mpc.blockwise.blockwise` (review 16): any owner labels, Functions it must refuse,
outputs its MX graph must keep whole."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.mpc import blockwise


def _bits(a) -> list[int]:
    return np.ascontiguousarray(np.asarray(a, float).ravel()).view(np.uint64).tolist()


def _buffered(fn: ca.Function, args: list[np.ndarray]) -> list[np.ndarray]:
    """``fn`` evaluated as the RTI does (:class:`wheelbot_cas.mpc.rti._Buffered`): in place, by ``Function.buffer``."""
    buf, run = fn.buffer()
    ins = [np.ascontiguousarray(a, float) for a in args]
    res = [np.full(fn.nnz_out(i), 12345.0) for i in range(fn.n_out())]
    for i, a in enumerate(ins):
        buf.set_arg(i, memoryview(a))
    for i, r in enumerate(res):
        buf.set_res(i, memoryview(r))
    run()
    return res


def _same(fn: ca.Function, fb: ca.Function, args: list[np.ndarray]) -> None:
    """``fb`` has ``fn``'s name, inputs and outputs (sparsity too), and its values bit for bit, called and buffered."""
    assert (fb.name(), fb.name_in(), fb.name_out()) == (fn.name(), fn.name_in(), fn.name_out())
    assert all(fb.sparsity_in(i) == fn.sparsity_in(i) for i in range(fn.n_in()))
    assert all(fb.sparsity_out(i) == fn.sparsity_out(i) for i in range(fn.n_out()))
    ref = [np.array(v.nonzeros()) for v in fn.call([ca.DM(fn.sparsity_in(i), a) for i, a in enumerate(args)])]
    got = [np.array(v.nonzeros()) for v in fb.call([ca.DM(fb.sparsity_in(i), a) for i, a in enumerate(args)])]
    for r, g, b in zip(ref, got, _buffered(fb, args), strict=True):
        assert _bits(g) == _bits(r)
        assert _bits(b) == _bits(r)


@pytest.mark.parametrize("labels", [[-1, -2, -1, -2], [-7, 3, -7, 3]], ids=["negative", "mixed"])
def test_negative_owner_labels(labels):
    """Owners are any integers: a negative label only names a block (it was put in the block Function's name,
    which CasADi refused: 'f_b-1' is not a valid Function name)."""
    x = ca.SX.sym("x", 4)
    f = ca.Function("f", [x], [ca.vertcat(2 * x[0], 3 * x[1], 2 * x[2], 3 * x[3])], ["x"], ["y"])
    fb = blockwise.blockwise(f, {"y": labels})
    assert sorted(m for m, _ in fb.groups) == sorted([[labels[0]], [labels[1]]])
    _same(f, fb, [np.array([0.5, -1.25, np.inf, -0.0])])


def test_a_function_name_ending_in_an_underscore():
    """``f_`` is a valid Function name; ``f__b0`` (two underscores) is not."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f_", [x], [2 * x], ["x"], ["y"])
    _same(f, blockwise.blockwise(f, {"y": [0, 1]}), [np.array([1.5, -0.0])])


def test_an_mx_function_is_refused():
    """Evaluated as SX an MX Function's numbers change: its product A x sums from +0.0 (−0 · 1 → +0.0), the SX
    expansion from the first term (−0.0). That blockwise gave −0.0 where ``fn`` gives +0.0."""
    A, x = ca.MX.sym("A", 3, 3), ca.MX.sym("x", 3)
    f = ca.Function("f", [A, x], [A @ x], ["A", "x"], ["y"])
    with pytest.raises(ValueError, match="must be an SX Function"):
        blockwise.blockwise(f, {"y": [0, 1, 2]})


def test_an_sx_function_calling_other_functions_is_refused():
    """A call's tape (OP_CALL, operands, results) does not say which Function it calls: sin(x0) and cos(x1)
    had equal tapes, one map computed sin(x1) for the second entry."""
    u = ca.SX.sym("u")
    g1 = ca.Function("g1", [u], [ca.sin(u)], {"never_inline": True})
    g2 = ca.Function("g2", [u], [ca.cos(u)], {"never_inline": True})
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(g1(x[0]), g2(x[1]))], ["x"], ["y"])
    with pytest.raises(ValueError, match="calls other Functions"):
        blockwise.blockwise(f, {"y": [0, 1]})


def test_free_variables_are_refused():
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p")
    f = ca.Function("f", [x], [x * p], ["x"], ["y"], {"allow_free": True})
    with pytest.raises(ValueError, match="free variables"):
        blockwise.blockwise(f, {"y": [0, 1]})


def test_owners_of_another_shape_are_refused():
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [2 * x], ["x"], ["y"])
    with pytest.raises(ValueError, match="'y'.*one owner per entry"):
        blockwise.blockwise(f, {"y": [[0], [1]]})


def test_a_function_without_outputs():
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [], ["x"], [])
    fb = blockwise.blockwise(f, {})
    assert fb.n_out() == 0 and fb.groups == []


@pytest.mark.parametrize(
    "out",
    [ca.SX(ca.Sparsity.dense(1, 1), 0), ca.SX(ca.Sparsity.triplet(3, 3, [2], [1]), 0)],
    ids=["scalar", "one-nonzero-matrix"],
)
def test_a_block_of_constant_zeros_keeps_its_entries(out):
    """A block reading no input whose entries are all the constant 0 is called on an empty input; CasADi returns
    that call's output as a structural zero, and the output lost its nonzero (fb's sparsity 1x1,0nz against
    fn's 1x1: the buffer's result array one entry short, the RTI's shared array left as it was)."""
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [out, 2 * x], ["x"], ["y", "z"])
    fb = blockwise.blockwise(f, {"y": [7], "z": [0, 1]})
    _same(f, fb, [np.array([1.5, -2.0])])


_SPECIAL = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 1.0, -1.0, 0.5, 3.0, 1e308, 5e-324])
_UNARY = [ca.sin, ca.exp, ca.log, ca.sqrt, ca.fabs, lambda a: -a, ca.floor, ca.sign, lambda a: 1 / a, ca.logic_not]
_BINARY = [
    lambda a, b: a + b,
    lambda a, b: a - b,
    lambda a, b: a * b,
    lambda a, b: a / b,
    ca.fmin,
    ca.fmax,
    lambda a, b: a < b,
    lambda a, b: a == b,
    ca.fmod,
    lambda a, b: ca.if_else(a > 0, a, b),
    ca.copysign,
]


def _random_function(rng: np.random.Generator) -> tuple[ca.Function, dict]:
    """Random SX: inputs of 0 … 3 rows and 1 … 2 columns, ops on them and on constants (0, ±inf, NaN, …),
    outputs of any shape and sparsity (empty ones too), each entry a random node; owners of one of four kinds."""
    ins = [ca.SX.sym(f"i{j}", int(rng.integers(0, 4)), int(rng.integers(1, 3))) for j in range(rng.integers(1, 4))]
    pool = [e for v in ins for e in ca.vertsplit(ca.vec(v))] or [ca.SX(1.0)]
    for _ in range(rng.integers(3, 25)):
        r = rng.random()
        if r < 0.15:
            pool.append(ca.SX(float(rng.choice([0.0, 1.0, -1.0, 0.5, 2.0, np.inf, np.nan]))))
        elif r < 0.45:
            pool.append(_UNARY[rng.integers(len(_UNARY))](pool[rng.integers(len(pool))]))
        else:
            pool.append(
                _BINARY[rng.integers(len(_BINARY))](pool[rng.integers(len(pool))], pool[rng.integers(len(pool))])
            )
    outs = []
    for _ in range(rng.integers(0, 4)):
        rows, cols = int(rng.integers(0, 4)), int(rng.integers(1, 3))
        sp = ca.DM(rng.random((rows, cols)) < 0.6).sparsity() if rows else ca.Sparsity(0, cols)
        sp = ca.Sparsity(rows, cols, sp.colind(), sp.row())  # the pattern, not the values
        vals = [pool[rng.integers(len(pool))] for _ in range(sp.nnz())]
        outs.append(ca.SX(sp, ca.vertcat(*vals)) if vals else ca.SX(sp))
    f = ca.Function("f", ins, outs, [f"i{j}" for j in range(len(ins))], [f"o{o}" for o in range(len(outs))])
    kind = rng.integers(0, 4)
    labels = {
        0: lambda n: rng.integers(-3, 3, n),
        1: lambda n: np.zeros(n, int),
        2: lambda n: np.arange(n),
        3: lambda n: np.arange(n) % 2,
    }[int(kind)]
    return f, {f"o{o}": labels(f.nnz_out(o)).tolist() for o in range(len(outs))}


def test_random_functions_and_owners_bit_for_bit():
    """Random SX Functions and owner labels, evaluated at points holding ±0, ±inf, NaN, subnormals: the same
    outputs (sparsity included) and bits, called and buffered."""
    rng = np.random.default_rng(16)
    for _ in range(150):
        f, owners = _random_function(rng)
        fb = blockwise.blockwise(f, owners)
        for _ in range(4):
            args = []
            for i in range(f.n_in()):
                v = rng.standard_normal(f.nnz_in(i))
                special = rng.random(v.size) < 0.3
                v[special] = rng.choice(_SPECIAL, special.sum())
                args.append(v)
            _same(f, fb, args)


@pytest.mark.parametrize("values", [[1.0, 0.0, 2.0], [0.0]], ids=["constants", "zero"])
def test_a_function_without_inputs(values):
    """No inputs: ``fn.call([])`` evaluates numerically (DM), and ``symvar`` of a DM raised a RuntimeError."""
    f = ca.Function("f", [], [ca.SX(ca.DM(values))], [], ["y"])
    fb = blockwise.blockwise(f, {"y": [k % 2 for k in range(len(values))]})
    _same(f, fb, [])
