"""SIMD lanes for the batch integrator: the RK4 step's SX tape as vector C (AVX2 or AVX-512).

The step Function's tape (read by :class:`wheelbot_cas.tape.interpreter.Tape`) becomes
straight-line C over a GCC vector of W lanes (one trajectory per lane): W = 4 doubles
(AVX2, libmvec ``_ZGVdN4v_*``) or 8 doubles (AVX-512, ``_ZGVeN8v_*``), or in the opt-in
single precision 8 / 16 floats (``_ZGVdN8v_*f`` / ``_ZGVeN16v_*f``). :func:`simd_isa` picks
the widest instruction set this machine runs (see :data:`TARGETS`), at run time.

Before it is written as C the step is made *lean* (:func:`lean_step`, :func:`lane_function`),
by rules applied to the tape, never by a second copy of a formula:

* the wrap of a heading error, ``atan2(sin(atan2(y, x) − b), cos(atan2(y, x) − b))``, becomes
  ``atan2(y cos b − x sin b, x cos b + y sin b)`` (the same angle, ρ = |(x, y)| cancels; at
  x = y = 0, where ``atan2(0, 0) = 0``, it is ``atan2(−sin b, cos b)``): two sin/cos and one
  atan2 fewer per stage, and the sin b, cos b it needs are the unicycle's own;
* the instructions that depend only on the parameters and dt (gains, χ_a², 1/δ, …) are
  computed once per parameter set (a *prep* function, in scalar double), not once per step;
* a division by such an invariant becomes a multiplication by its reciprocal (computed once);
* tanh x = expm1(2x) / (expm1(2x) + 2) (±1 beyond |x| ≥ 20): libmvec's expm1 and a division
  cost less than its tanh.

(libmvec's exported ``sincos`` takes vectors of pointers; one sincos instead of a sin and a cos
of the same value was measured slower, so it is off: ``_OPTS``. Inline Cephes polynomials for
sin/cos/exp/tanh/atan2 instead of libmvec's calls were measured slower too, +5 to +20 % per step.)

One call of the lanes computes ``groups`` vectors (:attr:`SimdTarget.groups`: 4 with AVX2,
2 with AVX-512), each statement once per vector, the copies side by side: the step is one long
dependency chain (RK4 stages, libmvec's calls, divisions), and independent chains interleaved
hide its latency (1.4× per step with 4 AVX2 vectors, measured). The driver's block is then a
wide vector (``wbw``) of ``groups × lanes`` trajectories; its comparisons run vector by vector
(GCC scalarizes comparisons wider than the hardware's). A comparison's 1.0/0.0 is the mask ANDed
with the bits of 1.0 (AVX2 has no 64-bit int → double conversion).

The other operations are the tape's, in the tape's order (+, −, ×, √, comparisons and
selections as in scalar C, no FMA contraction); libmvec's functions are accurate to a few
ulp but not identical to the scalar libm, and the rewrites above round differently, so
trajectories differ from the ``vm`` backend at round-off level (the tests bound it).
Needs x86-64, GCC or Clang (vector extensions) and glibc's libmvec.
"""

from __future__ import annotations

import ctypes.util
import itertools
import math
import os
import platform
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import casadi as ca

from wheelbot_cas.tape.interpreter import INFIX, Tape


@dataclass(frozen=True)
class SimdTarget:
    """One vector instruction set and precision of the SIMD lanes.

    ``isa`` is ``"avx2"`` or ``"avx512"``, ``precision`` ``"double"`` or ``"single"``,
    ``lanes`` the trajectories per vector, ``flags`` the compiler flags, ``cpu_flag`` the
    ``/proc/cpuinfo`` flag the machine needs, ``groups`` the vectors one call of the lanes
    computes side by side (their instructions interleaved: independent chains that hide the
    latency of the step's long dependency chain and of libmvec's calls).
    """

    isa: str
    precision: str
    lanes: int
    flags: tuple[str, ...]
    cpu_flag: str
    groups: int = 2

    @property
    def block(self) -> int:
        """Trajectories per block of the driver (``lanes`` × ``groups``)."""
        return self.lanes * self.groups

    @property
    def real(self) -> str:
        """C element type."""
        return "double" if self.precision == "double" else "float"

    @property
    def bytes(self) -> int:
        """Vector size in bytes."""
        return self.lanes * (8 if self.precision == "double" else 4)

    def mvec(self, fn: str, nargs: int = 1) -> str:
        """libmvec name of ``fn`` (vector function ABI: ``_ZGV`` + d/e + N + lanes + v… + name)."""
        code = {"avx2": "d", "avx512": "e"}[self.isa]
        return f"_ZGV{code}N{self.lanes}{'v' * nargs}_{fn}{'' if self.precision == 'double' else 'f'}"


# no FMA contraction: the tape's roundings; no strict aliasing: the lanes read the driver's wide
# vectors (wbw, the block) as their narrow parts (wbv)
_COMMON = ("-fno-math-errno", "-ffp-contract=off", "-fno-strict-aliasing")
#: The SIMD targets by (isa, precision).
#: Groups: 4 AVX2 vectors side by side (measured on the AVX2 bench run, CPU time per step, one
#: thread: 1 group 181 ns, 2 160 ns, 4 128 ns, 8 128 ns); 2 AVX-512 vectors (32 registers, twice the
#: lanes: the same 16 trajectories per block; not timed, no AVX-512 machine at hand).
TARGETS = {
    ("avx2", "double"): SimdTarget("avx2", "double", 4, ("-mavx2", *_COMMON), "avx2", 4),
    ("avx512", "double"): SimdTarget("avx512", "double", 8, ("-mavx512f", *_COMMON), "avx512f", 2),
    ("avx2", "single"): SimdTarget("avx2", "single", 8, ("-mavx2", *_COMMON), "avx2", 4),
    ("avx512", "single"): SimdTarget("avx512", "single", 16, ("-mavx512f", *_COMMON), "avx512f", 2),
}
#: Instruction sets, widest first.
ISAS = ("avx512", "avx2")
#: Lanes of the AVX2 double target (the narrowest SIMD width).
LANES = 4
#: Extra flags of the AVX2 double build.
SIMD_FLAGS = TARGETS["avx2", "double"].flags


@cache
def cpu_flags() -> frozenset[str]:
    """The CPU's feature flags (``/proc/cpuinfo``; empty where it cannot be read)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return frozenset(line.split(":", 1)[1].split())
    except OSError:
        pass
    return frozenset()


@cache
def _libmvec() -> str | None:
    return ctypes.util.find_library("mvec")


@cache
def has_libmvec_symbol(name: str) -> bool:
    """Whether glibc's libmvec on this machine exports ``name``."""
    path = _libmvec()
    if path is None:
        return False
    try:
        return hasattr(ctypes.CDLL(path), name)
    except OSError:
        return False


def available_isas() -> tuple[str, ...]:
    """The instruction sets of :data:`ISAS` this machine runs (CPU flag and libmvec), widest first.

    ``$WHEELBOT_CAS_SIMD`` = ``avx2`` / ``avx512`` caps the choice, ``off`` disables SIMD
    (to reproduce a narrower machine's run).
    """
    if platform.machine() not in ("x86_64", "AMD64") or _libmvec() is None:
        return ()
    cap = os.environ.get("WHEELBOT_CAS_SIMD", "").strip().lower()
    if cap == "off":
        return ()
    flags = cpu_flags()
    out = []
    for isa in ISAS:
        t = TARGETS[isa, "double"]
        if t.cpu_flag in flags and has_libmvec_symbol(t.mvec("sin")):
            out.append(isa)
    if cap in ISAS:
        out = out[out.index(cap) :] if cap in out else [i for i in out if ISAS.index(i) > ISAS.index(cap)]
    return tuple(out)


def simd_isa() -> str | None:
    """The widest instruction set :func:`available_isas` finds, or None (scalar only)."""
    isas = available_isas()
    return isas[0] if isas else None


def simd_available() -> bool:
    """x86-64 with AVX2 (or AVX-512) and glibc's libmvec: the SIMD path can run here."""
    return simd_isa() is not None


def target(isa: str | None = None, precision: str = "double") -> SimdTarget:
    """The :class:`SimdTarget` of ``isa`` (default: :func:`simd_isa`) and ``precision``.

    Raises
    ------
    ValueError
        Unknown precision, or an instruction set this machine does not run.
    """
    if precision not in ("double", "single"):
        raise ValueError(f"precision must be 'double' or 'single', got {precision!r}")
    isa = isa or simd_isa()
    if isa not in available_isas():
        have = ", ".join(available_isas()) or "none"
        raise ValueError(f"SIMD instruction set {isa!r} is not available on this machine (available: {have})")
    return TARGETS[isa, precision]


# --------------------------------------------------------------------------- lean step


def lean_step(fn: ca.Function) -> ca.Function:
    """``fn`` with every wrapped heading error ``atan2(sin(atan2(y, x) − b), cos(atan2(y, x) − b))``
    rewritten as ``atan2(y cos b − x sin b, x cos b + y sin b)`` (see the module docstring).

    The tape is re-evaluated over SX with each value tagged by how it was made; the rewrite
    fires only on that exact pattern. Returns an SX Function of the same signature (CSE on).
    """
    t = Tape(fn)
    ins = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    outs = [[ca.SX(0)] * fn.nnz_out(i) for i in range(fn.n_out())]
    work: list = [None] * t.n_work
    tag: list = [None] * t.n_work
    ids = itertools.count()
    for op, a, r, c in t.program:
        if op == ca.OP_OUTPUT:
            outs[r[0]][r[1]] = work[a[0]]
            continue
        tg = None
        if op == ca.OP_INPUT:
            v = ins[a[0]].nz[a[1]]
        elif op == ca.OP_CONST:
            v = ca.SX(c)
        else:
            args = [work[i] for i in a]
            tags = [tag[i] for i in a]
            v = None
            if op == ca.OP_ATAN2:
                s, co = tags
                if s and co and s[0] == "sin" and co[0] == "cos" and s[1] == co[1]:
                    _, _, y, x, b = s[2]
                    sb, cb = ca.sin(b), ca.cos(b)
                    zero = ca.logic_and(x == 0, y == 0)
                    v = ca.atan2(ca.if_else(zero, -sb, y * cb - x * sb), ca.if_else(zero, cb, x * cb + y * sb))
                else:
                    tg = ("polar", next(ids), args[0], args[1])
            elif op == ca.OP_SUB and tags[0] and tags[0][0] == "polar":
                tg = ("diff", next(ids), tags[0][2], tags[0][3], args[1])
            elif op in (ca.OP_SIN, ca.OP_COS) and tags[0] and tags[0][0] == "diff":
                tg = ("sin" if op == ca.OP_SIN else "cos", tags[0][1], tags[0])
            if v is None:
                v = ca.SX.binary(op, *args) if len(args) == 2 else ca.SX.unary(op, args[0])
        work[r[0]], tag[r[0]] = v, tg
    res = [ca.vertcat(*o) if o else ca.SX(0, 1) for o in outs]
    res = [ca.SX(fn.sparsity_out(i), e) if e.numel() else e for i, e in enumerate(res)]
    return ca.Function(fn.name(), ins, res, list(fn.name_in()), list(fn.name_out()), {"cse": True})


# --------------------------------------------------------------------------- C text


def vector_header(tg: SimdTarget | None = None) -> str:
    """Vector type ``wbv`` (and mask ``wbl``), libmvec declarations and helpers of ``tg``."""
    tg = tg or TARGETS["avx2", "double"]
    real, mask = tg.real, ("long long" if tg.precision == "double" else "int")
    sq = {
        ("avx2", "double"): "_mm256_sqrt_pd((__m256d)a)",
        ("avx512", "double"): "_mm512_sqrt_pd((__m512d)a)",
        ("avx2", "single"): "_mm256_sqrt_ps((__m256)a)",
        ("avx512", "single"): "_mm512_sqrt_ps((__m512)a)",
    }[tg.isa, tg.precision]
    anyq = {  # one test instruction, not a loop over the lanes
        ("avx2", "double"): "!_mm256_testz_si256((__m256i)m, (__m256i)m)",
        ("avx512", "double"): "_mm512_test_epi64_mask((__m512i)m, (__m512i)m) != 0",
        ("avx2", "single"): "!_mm256_testz_si256((__m256i)m, (__m256i)m)",
        ("avx512", "single"): "_mm512_test_epi32_mask((__m512i)m, (__m512i)m) != 0",
    }[tg.isa, tg.precision]
    lines = [
        "#include <immintrin.h>",
        f"#define WB_W {tg.lanes}",
        f"typedef {real} wbs;",
        f"typedef {real} wbv __attribute__((vector_size({tg.bytes})));",
        f"typedef {mask} wbl __attribute__((vector_size({tg.bytes})));",
    ]
    for fn in ("sin", "cos", "tan", "exp", "log", "tanh", "atan"):
        lines.append(f"extern wbv {tg.mvec(fn)}(wbv);")
    lines.append(f"extern wbv {tg.mvec('expm1')}(wbv);")
    lines += [f"extern wbv {tg.mvec('atan2', 2)}(wbv, wbv);", f"extern wbv {tg.mvec('pow', 2)}(wbv, wbv);"]
    if tg.precision == "double":
        lines.append(f"extern void {tg.mvec('sincos', 3)}(wbv, wbl, wbl);")
    lines += [
        "static inline wbv wbv_b2d(wbl m) { const wbv one = {0}; return (wbv)(m & (wbl)(one + 1)); }"
        " /* -1/0 mask -> 1.0/0.0: the bits of 1.0 or none (AVX2 has no int64 -> double conversion) */",
        "static inline wbv wbv_sel(wbl m, wbv a, wbv b) { return (wbv)(((wbl)a & m) | ((wbl)b & ~m)); }",
        f"static inline wbv wbv_sqrt(wbv a) {{ return (wbv){sq}; }}",
        "static inline wbv wbv_fabs(wbv a) { const wbv z = {0}; return (wbv)((wbl)a & ~(wbl)(-z)); }",
        f"static inline int wbl_any(wbl m) {{ return {anyq}; }} /* some lane's mask set */",
    ]
    lines += [  # the driver's block: WB_G vectors of WB_W lanes
        f"#define WB_G {tg.groups}",
        "#define WB_L (WB_G * WB_W)",
        f"typedef {real} wbw __attribute__((vector_size({tg.bytes * tg.groups})));",
        f"typedef {mask} wbm __attribute__((vector_size({tg.bytes * tg.groups})));",
        "static inline wbw wbw_sel(wbm m, wbw a, wbw b) { return (wbw)(((wbm)a & m) | ((wbm)b & ~m)); }",
        "static inline wbw wbw_fabs(wbw a) { const wbw z = {0}; return (wbw)((wbm)a & ~(wbm)(-z)); }",
        "static inline wbw wbw_sqrt(wbw a)",
        "{ int g; for (g = 0; g < WB_G; ++g) ((wbv *)&a)[g] = wbv_sqrt(((wbv *)&a)[g]); return a; }",
        "static inline wbm wbw_lt(wbw a, wbw b)  /* comparisons group by group (GCC scalarizes wider ones) */",
        "{ wbm r; int g; for (g = 0; g < WB_G; ++g) ((wbl *)&r)[g] = ((wbv *)&a)[g] < ((wbv *)&b)[g]; return r; }",
        "static inline wbm wbw_le(wbw a, wbw b)",
        "{ wbm r; int g; for (g = 0; g < WB_G; ++g) ((wbl *)&r)[g] = ((wbv *)&a)[g] <= ((wbv *)&b)[g]; return r; }",
        "static inline int wbm_any(wbm m)",
        "{ wbl o = ((wbl *)&m)[0]; int g; for (g = 1; g < WB_G; ++g) o |= ((wbl *)&m)[g]; return wbl_any(o); }",
    ]
    if tg.precision == "double":
        lines += [
            "static inline void wbv_sincos(wbv a, wbv *s, wbv *c)",
            "{",
            "    wbl ps, pc; int l;",
            "    for (l = 0; l < WB_W; ++l) { ps[l] = (long long)((wbs *)s + l); pc[l] = (long long)((wbs *)c + l); }",
            f"    {tg.mvec('sincos', 3)}(a, ps, pc);",
            "}",
        ]
    return "\n".join(lines) + "\n"


def _vector_ops(tg: SimdTarget) -> dict:
    f = "" if tg.precision == "double" else "f"
    return {
        **INFIX,
        ca.OP_DIV: "{0} / {1}",
        ca.OP_ATAN2: tg.mvec("atan2", 2) + "({0}, {1})",
        ca.OP_POW: tg.mvec("pow", 2) + "({0}, {1})",
        ca.OP_FMIN: "wbv_sel(({0} < {1}) | ({1} != {1}), {0}, {1})",
        ca.OP_FMAX: "wbv_sel(({0} > {1}) | ({1} != {1}), {0}, {1})",
        ca.OP_LE: "wbv_b2d({0} <= {1})",
        ca.OP_LT: "wbv_b2d({0} < {1})",
        ca.OP_EQ: "wbv_b2d({0} == {1})",
        ca.OP_NE: "wbv_b2d({0} != {1})",
        ca.OP_AND: "wbv_b2d(({0} != 0) & ({1} != 0))",
        ca.OP_OR: "wbv_b2d(({0} != 0) | ({1} != 0))",
        ca.OP_IF_ELSE_ZERO: "wbv_sel({0} != 0, {1}, zero)",
        ca.OP_TWICE: f"2.{f} * {{0}}",
        ca.OP_INV: f"1.{f} / {{0}}",
        ca.OP_FABS: "wbv_fabs({0})",
        ca.OP_NOT: "wbv_b2d({0} == 0)",
        ca.OP_SQRT: "wbv_sqrt({0})",
        **{op: tg.mvec(n) + "({0})" for op, n in _UNARY_MVEC.items()},
    }


#: Optional rewrites of the lean step: ``"tanh"`` (tanh from expm1, kept: faster than libmvec's tanh)
#: and ``"sincos"`` (libmvec's exported sincos takes vectors of pointers; measured slower than a sin
#: and a cos, so off).
_OPTS = frozenset({"tanh"})
_COMPARISONS = frozenset((ca.OP_LE, ca.OP_LT, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR))
_UNARY_MVEC = {
    ca.OP_SIN: "sin",
    ca.OP_COS: "cos",
    ca.OP_TAN: "tan",
    ca.OP_EXP: "exp",
    ca.OP_LOG: "log",
    ca.OP_TANH: "tanh",
    ca.OP_ATAN: "atan",
}

#: Scalar double C of the invariant (parameter-only) instructions, with the vector semantics.
_SCALAR_OPS = {
    **INFIX,
    ca.OP_DIV: "{0} / {1}",
    ca.OP_ATAN2: "atan2({0}, {1})",
    ca.OP_POW: "pow({0}, {1})",
    ca.OP_FMIN: "(({0} < {1}) || ({1} != {1}) ? {0} : {1})",
    ca.OP_FMAX: "(({0} > {1}) || ({1} != {1}) ? {0} : {1})",
    ca.OP_LE: "(double)({0} <= {1})",
    ca.OP_LT: "(double)({0} < {1})",
    ca.OP_EQ: "(double)({0} == {1})",
    ca.OP_NE: "(double)({0} != {1})",
    ca.OP_AND: "(double)({0} != 0 && {1} != 0)",
    ca.OP_OR: "(double)({0} != 0 || {1} != 0)",
    ca.OP_IF_ELSE_ZERO: "({0} != 0 ? {1} : 0.)",
    ca.OP_TWICE: "2. * {0}",
    ca.OP_INV: "1. / {0}",
    ca.OP_FABS: "fabs({0})",
    ca.OP_NOT: "(double)({0} == 0)",
    ca.OP_SQRT: "sqrt({0})",
    **{op: n + "({0})" for op, n in _UNARY_MVEC.items()},
}


def _literal(c: float) -> str:
    if math.isnan(c):
        return '__builtin_nan("")'
    if math.isinf(c):
        return "__builtin_inf()" if c > 0 else "-__builtin_inf()"
    return repr(c)


@dataclass(frozen=True)
class LaneCode:
    """C of one step as SIMD lanes: ``prep(p, h, pre)`` (``n_pre`` invariants) and ``lanes(x, pre, o…)``."""

    prep: str
    lanes: str
    n_pre: int


def lane_function(fn: ca.Function, name: str, tg: SimdTarget | None = None, lean: bool = True) -> str:
    """C of ``{name}_prep`` and ``{name}`` for the step Function ``fn`` ``(x, p, dt) -> (x_next, u, omega)``.

    ``static void {name}_prep(const double *p, double h, double *pre)`` computes the
    instructions that depend only on ``p`` and ``dt``; ``static void {name}(const wbv *x,
    const wbv *pre, wbv *o0, wbv *o1, wbv *o2)`` the rest, one trajectory per lane (``pre``: the
    invariants as vectors, one lane per trajectory's parameter set, so the lanes may have their own).
    ``lean=False`` writes the tape as it is (no rewrite, no reciprocal, no sincos): the
    comparison the benchmark counts instructions of.
    """
    code = lane_code(fn, name, tg, lean)
    return code.prep + code.lanes


def lane_code(fn: ca.Function, name: str, tg: SimdTarget | None = None, lean: bool = True) -> LaneCode:
    """:func:`lane_function` with the number of invariants (the driver's ``pre`` buffer size)."""
    tg = tg or TARGETS["avx2", "double"]
    if not fn.is_a("SXFunction") or fn.n_in() != 3 or fn.n_out() != 3:
        raise TypeError(f"{fn.name()}: expected an SX step Function (x, p, dt) -> (x_next, u, omega)")
    vops = _vector_ops(tg)
    tape = Tape(fn)
    missing = set(tape.ops) - set(vops)
    if missing:  # the one message for an operation without a translation
        tape.translate(vops, str, str, str, language="SIMD")
    if lean:
        fn = lean_step(fn)
        tape = Tape(fn)
    prog = tape.program
    # def-use in SSA: the instruction k that last wrote each work slot
    cur: dict[int, int] = {}
    src: list[tuple[int, ...]] = []
    for k, (op, a, r, _c) in enumerate(prog):
        src.append(tuple(cur[i] for i in a) if op not in (ca.OP_INPUT, ca.OP_CONST) else ())
        if op != ca.OP_OUTPUT:
            cur[r[0]] = k
    inv = [False] * len(prog)
    for k, (op, a, _r, _c) in enumerate(prog):
        if not lean:
            break
        if op == ca.OP_INPUT:
            inv[k] = a[0] != 0
        elif op == ca.OP_CONST:
            inv[k] = True
        elif op != ca.OP_OUTPUT:
            inv[k] = all(inv[j] for j in src[k])
    # sin/cos pairs of one value (double: one sincos)
    pair: dict[tuple[int, int], int] = {}
    if lean and tg.precision == "double" and "sincos" in _OPTS:
        for k, (op, _a, _r, _c) in enumerate(prog):
            if op in (ca.OP_SIN, ca.OP_COS) and not inv[k]:
                pair.setdefault((op, src[k][0]), k)
    prep = [f"static void {name}_prep(const double *p, double h, double *pre)", "{", "    (void)p; (void)h;"]
    body: list[str] = []
    exported: dict[int, int] = {}
    recip: dict[int, int] = {}

    def s_name(k):  # scalar invariant
        return f"s{k}"

    def export(k) -> str:
        """The vector broadcast of invariant k (a slot of pre)."""
        if k not in exported:
            exported[k] = len(exported)
            prep.append(f"    pre[{exported[k]}] = {s_name(k)};")
        return f"c{exported[k]}"

    def operand(j) -> str:
        return export(j) if inv[j] else f"t{j}"

    done: set[int] = set()
    # values that are a comparison (0/1) or a sum of two: x / that is x times 1, 1/2 or 1/0, exactly
    boolean = {k for k, (op, *_r) in enumerate(prog) if op in _COMPARISONS}
    boolsum = {k for k, (op, *_r) in enumerate(prog) if op == ca.OP_ADD and all(j in boolean for j in src[k])}
    for k, (op, a, r, c) in enumerate(prog):
        if op == ca.OP_OUTPUT:
            j = src[k][0]
            body.append(f"    o{r[0]}[{r[1]}] = {operand(j)};")
            continue
        if inv[k]:
            if op == ca.OP_INPUT:
                val = f"p[{a[1]}]" if a[0] == 1 else "h"
            elif op == ca.OP_CONST:
                val = _literal(c)
            else:
                val = _SCALAR_OPS[op].format(*(s_name(j) for j in src[k]))
            prep.append(f"    const double {s_name(k)} = {val};")
            continue
        if k in done:
            continue
        if op == ca.OP_INPUT:  # lean: only x; plain: p and dt broadcast from pre (copied by prep)
            j = (0, a[1], fn.nnz_in(1))[a[0]]
            val = f"x[{a[1]}]" if a[0] == 0 else f"pre[{j}]"
            body.append(f"    const wbv t{k} = {val};")
            continue
        if op == ca.OP_CONST:
            body.append(f"    const wbv t{k} = zero + ({tg.real})({_literal(c)});")
            continue
        js = src[k]
        if lean and op == ca.OP_DIV and inv[js[1]]:
            d = js[1]
            if d not in recip:
                recip[d] = len(recip)
                prep.append(f"    const double r{d} = 1. / {s_name(d)};")
            key = -1 - d
            if key not in exported:
                exported[key] = len(exported)
                prep.append(f"    pre[{exported[key]}] = r{d};")
            body.append(f"    const wbv t{k} = {operand(js[0])} * c{exported[key]};")
            continue
        if lean and op == ca.OP_DIV and js[1] in boolsum and not inv[js[1]]:
            y = operand(js[1])
            body.append(
                f"    const wbv t{k} = {operand(js[0])} * wbv_sel({y} == 1, zero + 1, "
                f"wbv_sel({y} == 2, zero + 0.5f, zero + __builtin_inff()));"
            )
            continue
        if op in (ca.OP_SIN, ca.OP_COS) and pair:
            other = pair.get((ca.OP_COS if op == ca.OP_SIN else ca.OP_SIN, js[0]))
            if other is not None:
                s, co = (k, other) if op == ca.OP_SIN else (other, k)
                body.append(f"    wbv t{s}, t{co}; wbv_sincos({operand(js[0])}, &t{s}, &t{co});")
                done.add(other)
                continue
        if lean and op == ca.OP_TANH and "tanh" in _OPTS:  # tanh x = expm1(2x) / (expm1(2x) + 2)
            body.append(f"    const wbv e{k} = {tg.mvec('expm1')}(2 * {operand(js[0])});")
            x = operand(js[0])
            body.append(
                f"    const wbv t{k} = wbv_sel(wbv_fabs({x}) >= 20, wbv_sel({x} < 0, zero - 1, zero + 1), "
                f"e{k} / (e{k} + 2));"
            )
            continue
        body.append(f"    const wbv t{k} = {vops[op].format(*(operand(j) for j in js))};")
    if not lean:
        n_p = fn.nnz_in(1)
        prep.append(f"    {{ int j; for (j = 0; j < {n_p}; ++j) pre[j] = p[j]; }} pre[{n_p}] = h;")
        exported = {i: i for i in range(n_p + 1)}
    prep.append("}")
    n = len(exported) if lean else 0
    G = tg.groups
    head = [
        f"static void {name}(const wbw *xw, const wbw *prew, wbw *o0w, wbw *o1w, wbw *o2w)",
        "{",
        "    const wbv zero = {0}, *x = (const wbv *)xw, *pre = (const wbv *)prew;",
        "    wbv *o0 = (wbv *)o0w, *o1 = (wbv *)o1w, *o2 = (wbv *)o2w;",
        "    (void)pre; (void)zero;",
    ]
    head += [f"    const wbv c{i}_{g} = pre[{i * G + g}];" for i in range(n) for g in range(G)]
    # each statement once per group, the groups' copies side by side
    lanes = "\n".join([*head, *(_group(line, g, G) for line in body for g in range(G)), "}"]) + "\n"
    return LaneCode("\n".join(prep) + "\n", lanes, max(len(exported), 1))


_VALUE = re.compile(r"\b([tce])(\d+)\b")
_INDEXED = re.compile(r"\b(x|pre|o[0-2])\[(\d+)\]")


def _group(line: str, g: int, groups: int) -> str:
    """A statement of the lanes for group ``g`` of ``groups``: its values suffixed ``_g``, the
    inputs, invariants and outputs at their narrow vector ``[i · groups + g]`` of the wide block."""
    line = _VALUE.sub(lambda m: f"{m.group(1)}{m.group(2)}_{g}", line)
    return _INDEXED.sub(lambda m: f"{m.group(1)}[{int(m.group(2)) * groups + g}]", line)


DRIVER_SIMD_C = """\
/* SIMD driver: blocks of WB_L trajectories, one per vector lane. The per-sample checks
 * (reach, collision, stall, clearance, path length, limits, finiteness) are vector operations
 * on all lanes at once; only a lane's exit (and kept samples) is handled lane by lane. Each
 * lane may have its own parameters, obstacles (clearance, collision) and collision radius. */
#include <string.h>
#define NX {nx}
#define WB_SKIP {skip}
#define WB_M {m}
#define WB_NTAIL {ntail}
#define WB_IDX_CHI_A {idx_chi_a}
#define WB_IDX_U_MAX {idx_u_max}
#define WB_NP {np}
#define WB_NPRE {npre}
typedef void (*wb_prep_fn)(const double *p, double h, double *pre);
typedef void (*wb_lanes_fn)(const wbw *x, const wbw *pre, wbw *o0, wbw *o1, wbw *o2);
typedef int (*wb_step_fn)(const double **arg, double **res, int *iw, double *w, int mem);
static const wb_prep_fn wb_prep_tab[] = {{ {prep_table} }};
static const wb_lanes_fn wb_lanes_tab[] = {{ {lanes_table} }};
static const wb_step_fn wb_steps_tab[] = {{ {steps_table} }};

#if WB_SKIP
/* The parameters pf packed for the k obstacles sel into pk (the k-obstacle law's layout). */
static void wb_pack(const double *pf, const int *sel, int k, double *pk)
{{
    int j, t;
{pack_selected}
}}
#endif

/* For the first nset lanes (1: one parameter set for all), the parameters of the law restricted
 * to the obstacles near any active lane (each lane with its own obstacles; all of them without
 * WB_SKIP): pk[l * (WB_NP + 1) + ...]. */
static int wb_select(const wbw *xv, wbm act, const double *const *pl, int nset, const wbw *opx, const wbw *opy,
                     wbw reach2, double *pk)
{{
    int j, l, k = 0;
#if WB_SKIP
    int sel[WB_M + 1];
    for (j = 0; j < WB_M; ++j) {{
        wbw dx = xv[0] - opx[j], dy = xv[1] - opy[j];
        if (wbm_any(act & ~wbw_le(reach2, dx * dx + dy * dy))) sel[k++] = j; /* near (or NaN): keep */
    }}
    for (l = 0; l < nset; ++l) wb_pack(pl[l], sel, k, pk + (size_t)l * (WB_NP + 1));
#else
    (void)xv; (void)act; (void)reach2; (void)opx; (void)opy;
    for (l = 0; l < nset; ++l)
        for (j = 0; j < WB_NP; ++j) pk[(size_t)l * (WB_NP + 1) + j] = pl[l][j];
#endif
    return k;
}}

/* u, omega of the law at one lane's state (the scalar step with dt = 0). */
static void wb_law_at(const double *x, const double *pf, double reach2, double *u, double *w)
{{
    double pk[WB_NP + 1], xn[NX], zero = 0;
    const double *arg[3];
    double *res[3];
    int j, k = 0;
#if WB_SKIP
    int sel[WB_M + 1];
    for (j = 0; j < WB_M; ++j) {{
        double dx = x[0] - pf[2 + 2 * j], dy = x[1] - pf[3 + 2 * j];
        if (!(dx * dx + dy * dy >= reach2)) sel[k++] = j;
    }}
    wb_pack(pf, sel, k, pk);
#else
    (void)reach2;
    for (j = 0; j < WB_NP; ++j) pk[j] = pf[j];
#endif
    arg[0] = x; arg[1] = pk; arg[2] = &zero;
    res[0] = xn; res[1] = u; res[2] = w;
    wb_steps_tab[k](arg, res, 0, 0, 0);
}}

static void wb_run_block(int i0, int nl, int M, int N, double dt, const double *P, int p_stride, double *X,
                         double tol, double tx, double ty, int n_obs, const double *obs, int obs_stride,
                         const double *r_col, int r_col_stride, int early_exit, int stride, double *traj,
                         int n_samples, int *status, int *steps, double *t_reach, double *final_d, double *min_clear,
                         double *max_u, double *max_w, double *path, double r_stall, double d_stall, int n_stall)
{{
    const wbw zero = {{0}};
    wbw xv[NX], xn[NX], uv[1], wv[1], clear2 = zero + __builtin_inff(), mu = zero, mw = zero, len = zero;
    wbw pre[WB_NPRE], reach2 = zero, rcol2, ax = zero, ay = zero, kanc = zero;
    wbw obx[n_obs > 0 ? n_obs : 1], oby[n_obs > 0 ? n_obs : 1]; /* the lanes' obstacles (clearance, collision) */
    wbw opx[WB_M + 1], opy[WB_M + 1]; /* the law's obstacles of the lanes' parameters (the selection) */
    double pk[WB_L * (WB_NP + 1)], pk_prev[WB_L * (WB_NP + 1)], pre1[WB_NPRE], tr[WB_L], fd[WB_L], rc2[WB_L];
    double tol2 = tol >= 0 ? tol * tol : -1, rst2 = r_stall * r_stall, dst2 = d_stall >= 0 ? d_stall * d_stall : -1;
    const double *pl[WB_L];
    int st[WB_L], nst[WB_L], c, i, j, l, k, kq, kq_prev = -1, nset = p_stride == 0 ? 1 : WB_L;
    size_t npk = (size_t)nset * (WB_NP + 1) * sizeof(double);
    wbm act;
    for (l = 0; l < WB_L; ++l) {{
        int src = i0 + (l < nl ? l : 0);
        double r = r_col[(size_t)src * r_col_stride];
        pl[l] = P + (size_t)src * p_stride;
        for (c = 0; c < NX; ++c) xv[c][l] = (wbs)X[(size_t)c * M + src];
        for (j = 0; j < n_obs; ++j) {{
            obx[j][l] = (wbs)obs[(size_t)src * obs_stride + 2 * j];
            oby[j][l] = (wbs)obs[(size_t)src * obs_stride + 2 * j + 1];
        }}
        rc2[l] = r >= 0 ? r * r : -1;
        rcol2[l] = (wbs)rc2[l];
        act[l] = l < nl ? -1 : 0;
        st[l] = 0; nst[l] = 0; tr[l] = NAN; fd[l] = 0;
#if WB_SKIP
        {{
            double reach = pl[l][WB_IDX_CHI_A] + dt * pl[l][WB_IDX_U_MAX];
            reach2[l] = (wbs)(reach * reach * 1.00001);
        }}
        for (j = 0; j < WB_M; ++j) {{
            opx[j][l] = (wbs)pl[l][2 + 2 * j];
            opy[j][l] = (wbs)pl[l][3 + 2 * j];
        }}
#endif
    }}
    memset(pk, 0, sizeof pk);
    memset(pk_prev, 0, sizeof pk_prev);
    for (k = 0;; ++k) {{
        wbw dx = xv[0] - (wbs)tx, dy = xv[1] - (wbs)ty, d2 = dx * dx + dy * dy, c2 = zero + __builtin_inff();
        wbm near, ev, stall = act & (act ^ act), hit;
        for (j = 0; j < n_obs; ++j) {{
            wbw ex = xv[0] - obx[j], ey = xv[1] - oby[j], e2 = ex * ex + ey * ey;
            c2 = wbw_sel(wbw_lt(e2, c2), e2, c2);
        }}
        clear2 = wbw_sel(act & wbw_lt(c2, clear2), c2, clear2);
        near = act & wbw_le(d2, zero + (wbs)tol2);
        if (wbm_any(near))
            for (l = 0; l < nl; ++l) if (near[l] && isnan(tr[l])) tr[l] = k * dt;
        if (traj && k % stride == 0 && k / stride < n_samples)
            for (l = 0; l < nl; ++l) if (act[l])
                for (c = 0; c < NX; ++c) traj[((size_t)(k / stride) * NX + c) * M + i0 + l] = xv[c][l];
        /* stall: within r_stall of an anchor for n_stall steps, away from the target (the anchor
         * moves to the state whenever the state leaves that disc) */
        if (n_stall > 0) {{
            wbw sx = xv[0] - ax, sy = xv[1] - ay;
            wbm leave = ~wbw_le(sx * sx + sy * sy, zero + (wbs)rst2);
            if (k == 0) leave = act | ~act;
            ax = wbw_sel(leave, xv[0], ax);
            ay = wbw_sel(leave, xv[1], ay);
            kanc = wbw_sel(leave, zero + (wbs)k, kanc);
            stall = act & wbw_le(zero + (wbs)n_stall, (wbs)k - kanc) & wbw_lt(zero + (wbs)dst2, d2);
        }}
        hit = act & wbw_le(c2, rcol2);
        ev = (k == N ? act : (act ^ act)) | stall;
        if (early_exit) ev |= near | hit;
        if (wbm_any(ev)) {{
            for (l = 0; l < nl; ++l) {{
                double xs[NX], u, w;
                if (!ev[l]) continue;
                if (early_exit && hit[l]) st[l] = 2;
                else if (early_exit && near[l]) st[l] = 1;
                else if (stall[l]) st[l] = 4;
                for (c = 0; c < NX; ++c) xs[c] = xv[c][l];
                wb_law_at(xs, pl[l], reach2[l], &u, &w);
                if (fabs(u) > mu[l]) mu[l] = (wbs)fabs(u);
                if (fabs(w) > mw[l]) mw[l] = (wbs)fabs(w);
                fd[l] = hypot(xs[0] - tx, xs[1] - ty);
                nst[l] = k;
            }}
            act &= ~ev;
        }}
        if (!wbm_any(act)) break;
        kq = wb_select(xv, act, pl, nset, opx, opy, reach2, pk);
        if (kq != kq_prev || memcmp(pk, pk_prev, npk) != 0) {{
            if (nset == 1) {{ /* one parameter set: one prep, broadcast */
                wb_prep_tab[kq](pk, dt, pre1);
                for (i = 0; i < WB_NPRE; ++i) pre[i] = zero + (wbs)pre1[i];
            }} else {{
                for (l = 0; l < WB_L; ++l) {{
                    wb_prep_tab[kq](pk + (size_t)l * (WB_NP + 1), dt, pre1);
                    for (i = 0; i < WB_NPRE; ++i) pre[i][l] = (wbs)pre1[i];
                }}
            }}
            memcpy(pk_prev, pk, npk);
            kq_prev = kq;
        }}
        wb_lanes_tab[kq](xv, pre, xn, uv, wv);
        mu = wbw_sel(act & wbw_lt(mu, wbw_fabs(uv[0])), wbw_fabs(uv[0]), mu);
        mw = wbw_sel(act & wbw_lt(mw, wbw_fabs(wv[0])), wbw_fabs(wv[0]), mw);
        {{
            wbm fin = act;
            wbw ex, ey;
            for (c = 0; c < NX; ++c) fin &= wbw_le(xn[c] - xn[c], zero); /* NaN and inf give NaN */
            if (wbm_any(act & ~fin)) {{
                for (l = 0; l < nl; ++l) if (act[l] && !fin[l]) {{
                    st[l] = 3; nst[l] = k; fd[l] = hypot(xv[0][l] - tx, xv[1][l] - ty);
                }}
                act = fin;
            }}
            ex = xn[0] - xv[0]; ey = xn[1] - xv[1];
            len += wbw_sel(act, wbw_sqrt(ex * ex + ey * ey), zero);
            for (c = 0; c < NX; ++c) xv[c] = wbw_sel(act, xn[c], xv[c]);
        }}
    }}
    for (l = 0; l < nl; ++l) {{
        i = i0 + l;
        for (c = 0; c < NX; ++c) X[(size_t)c * M + i] = xv[c][l];
        status[i] = st[l]; steps[i] = nst[l]; t_reach[i] = tr[l]; final_d[i] = fd[l];
        min_clear[i] = n_obs ? sqrt((double)clear2[l]) : NAN; max_u[i] = mu[l]; max_w[i] = mw[l]; path[i] = len[l];
    }}
}}

/* The scalar driver's entry (wheelbot_cas.sim.batch.DRIVER_C): per trajectory i the parameters
 * P + i*p_stride, obstacles obs + i*obs_stride and collision radius r_col[i*r_col_stride]; the stall
 * exit (status 4) when n_stall > 0. No plant: noise must be NULL (the plant arguments are unused).
 * wheelbot_cas.sim.batch.BATCH_RUN_C (wb_batch_run) follows, the same for both drivers. */
int wb_batch_run_ex(int M, int N, double dt, const double *P, int p_stride, double *X, double tol, double tx,
                    double ty, int n_obs, const double *obs, int obs_stride, const double *r_col, int r_col_stride,
                    int early_exit, int stride, double *traj, int n_samples, int *status, int *steps,
                    double *t_reach, double *final_d, double *min_clear, double *max_u, double *max_w, double *path,
                    double r_stall, double d_stall, int n_stall, int n_threads, const double *noise,
                    int noise_stride, double u_lim, double w_lim, double *max_ua, double *max_wa, int *sat_u,
                    int *sat_w)
{{
    int b, nb = (M + WB_L - 1) / WB_L;
    (void)n_threads; (void)noise_stride; (void)u_lim; (void)w_lim; (void)max_ua; (void)max_wa; (void)sat_u;
    (void)sat_w;
    if (noise) return -1;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(n_threads)
#endif
    for (b = 0; b < nb; ++b) {{
        int i0 = WB_L * b, nl = M - i0 < WB_L ? M - i0 : WB_L;
        wb_run_block(i0, nl, M, N, dt, P, p_stride, X, tol, tx, ty, n_obs, obs, obs_stride, r_col, r_col_stride,
                     early_exit, stride, traj, n_samples, status, steps, t_reach, final_d, min_clear, max_u, max_w,
                     path, r_stall, d_stall, n_stall);
    }}
    return 0;
}}
"""
