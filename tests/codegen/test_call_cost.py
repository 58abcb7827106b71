"""What makes a controller call cheaper must change nothing else (issue 12, controller latency).

Three changes cut the cost of a call of the generated controllers; each is checked here against
what it must keep:

* the parameter check of law (22) is written with few instructions: it must accept exactly the
  structs the header documents (every used field finite; K1, Ks, u_max, chi_b, delta_i > 0;
  chi_a > chi_b; omega_max, beta_i >= 0; 0 <= n_obstacles <= the slots), checked field by field
  with the values where a shortcut would go wrong (±0, subnormals, the largest finite, ±inf, NaN);
* CasADi's helpers (``casadi_sq``, ``casadi_fmax``, …) are ``static``: nothing exported, same bits;
* the controller library is built with ``-fno-math-errno``: not one output bit may differ from a
  build without it, in either precision, on the equivalence tests' kinds of states.
"""

import re
import subprocess

import numpy as np
import pytest

from wheelbot_cas.codegen import reference
from wheelbot_cas.codegen.controllers import controller_files, static_helpers
from wheelbot_cas.codegen.harness import BUILD_FLAGS, controller_library
from wheelbot_cas.codegen.params import avoidance_dtype, positioning_dtype

EPARAM = -1
M = 4  # obstacle slots of the default generation

#: Values where a cheap finiteness or sign test could differ from the documented one.
SPECIAL = {
    "double": [0.0, -0.0, 5e-324, -5e-324, 1e-300, 1.0, -1.0, 1.7976931348623157e308, -1.7976931348623157e308],
    "float": [0.0, -0.0, 1e-45, -1e-45, 1e-38, 1.0, -1.0, 3.4028235e38, -3.4028235e38],
}
NONFINITE = [np.inf, -np.inf, np.nan]


def _documented_ok(p: np.ndarray) -> np.ndarray:
    """The header's conditions on a struct (``wheelbot_avoidance.h``), as the test's oracle."""
    fin = np.isfinite
    n = p["n_obstacles"]
    ok = (n >= 0) & (n <= M)
    for f in ("target_x", "target_y", "chi_a", "omega_max"):
        ok &= fin(p[f])
    for f in ("K1", "Ks", "u_max", "chi_b"):
        ok &= fin(p[f]) & (p[f] > 0)
    ok &= p["chi_a"] > p["chi_b"]
    ok &= p["omega_max"] >= 0
    obs = p["obstacles"]
    for i in range(M):
        used = i < n
        good = fin(obs["x"][:, i]) & fin(obs["y"][:, i]) & fin(obs["beta"][:, i]) & fin(obs["delta"][:, i])
        good &= (obs["beta"][:, i] >= 0) & (obs["delta"][:, i] > 0)
        ok &= ~used | good
    return ok


def _valid(prec: str, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    s, p = reference.avoidance_inputs(rng, n)
    return s, p.astype(avoidance_dtype(prec, M))


def _fields(p):
    """(setter, name) of every scalar of a record, obstacle slots included."""
    out = [(lambda q, v, f=f: q.__setitem__(f, v), f) for f in p.dtype.names if f not in ("obstacles", "n_obstacles")]
    for i in range(M):
        for f in ("x", "y", "beta", "delta"):
            setter = lambda q, v, f=f, i=i: q["obstacles"][f].__setitem__((slice(None), i), v)  # noqa: E731
            out.append((setter, f"obstacles[{i}].{f}"))
    return out


@pytest.mark.parametrize("prec", ["double", "float"])
def test_the_check_accepts_exactly_the_documented_structs_field_by_field(prec):
    lib = controller_library(prec)
    values = SPECIAL[prec] + NONFINITE
    rng = np.random.default_rng(11)
    s, base = _valid(prec, 1, rng)
    base["n_obstacles"] = 2  # slots 0, 1 used, 2, 3 not: a bad value there must not matter
    rows = []
    for setter, _name in _fields(base):
        for v in values:
            q = base.copy()
            setter(q, v)
            rows.append(q)
    for n in (-1, 0, 1, M, M + 1, 2**31 - 1, -(2**31)):
        q = base.copy()
        q["n_obstacles"] = n
        rows.append(q)
    for d in (0.0, 1e-12, -1e-12):  # chi_a at, just above, just below chi_b
        q = base.copy()
        q["chi_a"] = q["chi_b"] * (1 + d)
        rows.append(q)
    p = np.concatenate(rows)
    _, rc = lib.avoidance(np.repeat(s, p.size, axis=0), p)
    want = _documented_ok(p)
    assert 0.2 * p.size < want.sum() < 0.8 * p.size  # both outcomes well represented
    bad = np.flatnonzero((rc == EPARAM) == want)
    assert bad.size == 0, f"{bad.size} structs judged differently, e.g. row {bad[:5]}"


@pytest.mark.parametrize("prec", ["double", "float"])
def test_the_check_agrees_with_the_documented_conditions_on_random_mixtures(prec):
    """Several fields special at once (the check sums and takes minima over all of them)."""
    lib = controller_library(prec)
    rng = np.random.default_rng(12)
    N = 6000
    s, p = _valid(prec, N, rng)
    values = np.array(SPECIAL[prec] + NONFINITE, dtype=p["K1"].dtype)
    for setter, _name in _fields(p):
        hit = rng.random(N) < 0.04
        cur = p.copy()
        setter(cur, rng.choice(values, N))
        for f in p.dtype.names:
            p[f][hit] = cur[f][hit]
    p["n_obstacles"] = np.where(rng.random(N) < 0.02, rng.choice([-1, M + 1], N), p["n_obstacles"])
    _, rc = lib.avoidance(s, p)
    want = _documented_ok(p)
    assert 0.2 * N < want.sum() < 0.8 * N
    assert np.array_equal(rc == EPARAM, ~want)


def test_casadi_helpers_are_static_and_not_exported():
    files = controller_files()
    for name in ("wheelbot_positioning_graph.c", "wheelbot_avoidance_graph.c"):
        text = files[name]
        assert re.search(r"^static casadi_real casadi_sq\(", text, re.MULTILINE), name
        assert not re.search(r"^casadi_real casadi_", text, re.MULTILINE), name
    with pytest.raises(RuntimeError, match="no CasADi helper"):
        static_helpers("int f(void) { return 0; }\n")
    lib = controller_library("double")
    syms = subprocess.run(["nm", "-D", "--defined-only", str(lib.build.path)], capture_output=True, text=True)
    if syms.returncode != 0:
        pytest.skip("nm is not available")
    exported = {line.split()[-1] for line in syms.stdout.splitlines() if line.strip()}
    assert "wheelbot_avoidance_step" in exported
    assert not [s for s in exported if re.search(r"_graph_(sq|fmax|fmin)$", s)]


def _states(prec, rng):
    """States of the equivalence tests' kinds, with headings at e_psi_s = ±pi (the wrap's slow path)."""
    s, p = reference.avoidance_inputs(rng, 20_000)
    s = reference.avoidance_flip_headings(rng, s, reference.avoidance_graph(s, p))
    t, q = reference.positioning_inputs(rng, 20_000)
    return (s, p.astype(avoidance_dtype(prec, M))), (t, q.astype(positioning_dtype(prec)))


@pytest.mark.parametrize("prec", ["double", "float"])
def test_no_math_errno_changes_no_output_bit(prec):
    assert "-fno-math-errno" in BUILD_FLAGS
    fast, plain = controller_library(prec), controller_library(prec, build_flags=())
    assert fast.build.path != plain.build.path
    rng = np.random.default_rng(13)
    (s, p), (t, q) = _states(prec, rng)
    for law, x, r in (("avoidance", s, p), ("positioning", t, q)):
        a, rca = getattr(fast, law)(x, r)
        b, rcb = getattr(plain, law)(x, r)
        assert np.array_equal(rca, rcb)
        assert np.array_equal(a.view(np.uint8), b.view(np.uint8)), law  # bit for bit, NaN payloads included


def _helpers_library(prec: str):
    """The generated casadi_fmax / casadi_fmin helpers, compiled alone and exported for the test."""
    from wheelbot_cas.build import compiler as cbuild
    from wheelbot_cas.build import csource

    text = controller_files()["wheelbot_avoidance_graph.c"]
    helpers = [m.group(0) for m in re.finditer(r"^static casadi_real casadi_f(max|min)\(.*?^}\n", text, re.S | re.M)]
    assert len(helpers) == 2
    src = '#include "wheelbot_real.h"\n#define casadi_real wb_real\n' + "".join(helpers)
    src += "wb_real t_fmax(wb_real x, wb_real y) { return casadi_fmax(x, y); }\n"
    src += "wb_real t_fmin(wb_real x, wb_real y) { return casadi_fmin(x, y); }\n"
    flags = ("-DWHEELBOT_FLOAT",) if prec == "float" else ()
    b = cbuild.build_shared(f"wbt_minmax_{prec}", {"t.c": src, "wheelbot_real.h": csource.REAL_HEADER}, flags)
    return cbuild.load(b)


@pytest.mark.parametrize("prec", ["double", "float"])
def test_the_inline_fmax_fmin_give_libms_bits(prec):
    import ctypes
    import ctypes.util
    import platform

    import casadi as ca

    real, c_real, suffix = (np.float64, ctypes.c_double, "") if prec == "double" else (np.float32, ctypes.c_float, "f")
    lib = _helpers_library(prec)
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    tiny = np.finfo(real).smallest_subnormal
    big = np.finfo(real).max
    vals = [0.0, -0.0, tiny, -tiny, 1.0, -1.0, 1.5, big, -big, np.inf, -np.inf, np.nan, -np.nan]
    glibc = platform.libc_ver()[0] == "glibc"
    for op in ("fmax", "fmin"):
        ours, theirs = getattr(lib, f"t_{op}"), getattr(libm, op + suffix)
        for f in (ours, theirs):
            f.restype, f.argtypes = c_real, (c_real, c_real)
        for x in vals:
            for y in vals:
                a, b = real(ours(x, y)), real(theirs(x, y))
                if not glibc and a == 0 and b == 0:
                    continue  # C99 leaves the sign of fmax(+0, -0) to the library
                assert a.tobytes() == b.tobytes(), (op, x, y, a, b)
                if prec == "double":  # the graph's own fmax / fmin (CasADi's VM)
                    v = float(getattr(ca, op)(ca.DM(x), ca.DM(y)))
                    assert real(v).tobytes() == a.tobytes() or (glibc is False and a == 0), (op, x, y, v, a)


def _graph_call(lib, name, prec, ins, outs):
    """Call ``name`` of the library with CasADi's pointer arrays (None: a NULL pointer)."""
    import ctypes

    real = ctypes.c_double if prec == "double" else ctypes.c_float
    fn = getattr(lib.lib, name)
    fn.restype = ctypes.c_int
    arg = (ctypes.POINTER(real) * len(ins))(
        *[None if a is None else a.ctypes.data_as(ctypes.POINTER(real)) for a in ins]
    )
    res = (ctypes.POINTER(real) * len(outs))(
        *[None if a is None else a.ctypes.data_as(ctypes.POINTER(real)) for a in outs]
    )
    return fn(arg, res, None, None, 0)


@pytest.mark.parametrize("prec", ["double", "float"])
def test_direct_entries_give_casadis_bits_and_the_public_entries_keep_its_null_convention(prec, monkeypatch):
    """The wrapper calls ``wheelbot_avoidance_graph_k<k>_direct`` (no NULL tests): every output bit of the
    step equals a build of CasADi's own entries; the public ``_k<k>`` still reads a NULL input as zeros
    and leaves a NULL output unwritten, bit for bit as the same call with a zero input."""
    from wheelbot_cas.codegen import controllers, harness

    files = controller_files()
    assert files["wheelbot_avoidance.c"].count(controllers.DIRECT + ",") == M + 1
    assert "arg[0]? arg[0][0] : 0" not in files["wheelbot_avoidance_graph.c"]
    assert files["wheelbot_avoidance_graph.h"].count(controllers.DIRECT + "(") == M + 1
    with pytest.raises(RuntimeError, match="not CasADi's known entry"):
        controllers.direct_entries("int f(void);\n", "", [controllers.avoidance_function(k=0)])
    new = controller_library(prec)
    monkeypatch.setattr(controllers, "direct_entries", lambda c, h, fns: (c, h))
    monkeypatch.setattr(controllers, "DIRECT", "")
    old = harness.controller_library.__wrapped__(prec)
    monkeypatch.undo()
    assert old.build.path != new.build.path
    rng = np.random.default_rng(17)
    (s, p), _ = _states(prec, rng)
    a, rca = new.avoidance(s, p)
    b, rcb = old.avoidance(s, p)
    assert np.array_equal(rca, rcb) and np.array_equal(a.view(np.uint8), b.view(np.uint8))
    dtype = np.float64 if prec == "double" else np.float32
    for k in (0, 1, 2):
        f = controllers.avoidance_function(k=k)
        for trial in range(4):
            ins = [rng.uniform(0.5, 3, f.nnz_in(i)).astype(dtype) for i in range(f.n_in())]
            outs = [np.full(f.nnz_out(i), 7.0, dtype) for i in range(f.n_out())]
            name = f.name()
            assert _graph_call(new, name, prec, ins, outs) == 0
            direct = [np.full_like(o, 7.0) for o in outs]
            assert _graph_call(new, name + controllers.DIRECT, prec, ins, direct) == 0
            for o, d in zip(outs, direct, strict=True):
                assert o.view(np.uint8).tobytes() == d.view(np.uint8).tobytes()
            i = trial % f.n_in()  # a NULL input: the same bits as zeros there
            with_null = [np.full_like(o, 7.0) for o in outs]
            with_zero = [np.full_like(o, 7.0) for o in outs]
            _graph_call(new, name, prec, [None if j == i else x for j, x in enumerate(ins)], with_null)
            _graph_call(new, name, prec, [np.zeros_like(x) if j == i else x for j, x in enumerate(ins)], with_zero)
            for o, z in zip(with_null, with_zero, strict=True):
                assert o.view(np.uint8).tobytes() == z.view(np.uint8).tobytes()
            j = trial % f.n_out()  # a NULL output: the others written as before
            part = [np.full_like(o, 7.0) for o in outs]
            _graph_call(new, name, prec, ins, [None if m == j else o for m, o in enumerate(part)])
            for m, (o, q) in enumerate(zip(part, outs, strict=True)):
                if m != j:
                    assert o.view(np.uint8).tobytes() == q.view(np.uint8).tobytes()
