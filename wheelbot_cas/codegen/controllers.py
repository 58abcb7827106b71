"""Embedded controllers: the positioning law (9) and the avoidance law (22) as C.

Each law becomes two layers of C:

* ``wheelbot_<law>_graph.c/.h`` — CasADi's code of the law Function of
  :mod:`wheelbot_cas.graph.laws` (outputs restricted to what a robot needs, common
  subexpressions merged), made precision-generic by :mod:`.csource`;
* ``wheelbot_<law>.c/.h`` — a hand-friendly wrapper: a parameter struct, a check
  of the struct, one step function. No malloc, no stdio, no static state: the law
  needs no work vector (``sz_w = 0``), only a few pointers on the stack, so the
  step function is reentrant.

The integral state z of law (9) belongs to the caller: it is the 4th entry of the
state passed to ``wheelbot_positioning_step``, which returns ż = e_ψ as its 3rd
output for the caller to integrate.

The avoidance law is generated for a maximum obstacle count M fixed at generation
(default 4), as M + 1 Functions: the law with k = 0 … M obstacles. ``n_obstacles``
obstacles are active. Of those, an obstacle farther than χ_a from the robot adds
exactly zero to V, ∇V and ∇²V (h of (19) is the constant 0 there, and so is its AD
derivative), so the wrapper passes only the obstacles within χ_a (with a relative
margin of 1e-5 on χ_a², so no obstacle the graph counts as inside is dropped) to the
k-obstacle Function: the result equals the law with all ``n_obstacles`` obstacles,
at the cost of only the near ones.

One rule is applied to CasADi's C of both laws, checked against the law's tape
(:func:`wrap_fast_path`): the wrap of a heading error, ``atan2(sin a, cos a)`` of (4) and
(28), is ``a`` itself for ``|a| ≤`` :data:`WRAP_FAST_BOUND` (< π), so there the C takes
``a`` and skips a sin, a cos and an atan2 (the costliest libm calls of a step); farther out
it evaluates the graph's round trip as before. The two differ by the round trip's rounding
only (measured ≤ 1 ulp: 1.1e-16 in double, 2.4e-7 in float, over 2·10⁷ angles in
[−3, 3]; 96 % bit-equal in double), far from the jump of the wrap at ±π, which keeps
the graph's own arithmetic.

Two more rewrites change no bit, only what a call costs: CasADi's helper functions become
``static`` (:func:`static_helpers`: in a shared library a global helper is called through the
PLT instead of inlined), and its ``casadi_fmax``/``casadi_fmin`` compute C99's fmax/fmin
without the libm call (:func:`inline_fmin_fmax`; glibc's bits, NaN and ±0 included). And the
avoidance wrapper calls ``wheelbot_avoidance_graph_k<k>_direct``, CasADi's body without its tests
of NULL pointers (:func:`direct_entries`; the public ``_k<k>`` entries keep CasADi's convention).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

import casadi as ca

from wheelbot_cas.codegen.templates import template
from wheelbot_cas.graph import laws

#: Default maximum obstacle count of the generated avoidance controller.
DEFAULT_MAX_OBSTACLES = 4
#: Default switch order n of (19) for the generated avoidance controller (Table 1).
DEFAULT_SWITCH_ORDER = 1


@dataclass(frozen=True)
class ControllerSpec:
    """What is fixed at generation time.

    Attributes
    ----------
    max_obstacles : int
        Obstacle slots of the avoidance controller (≥ 1).
    n : int
        Switch order of (19) (≥ 1).
    """

    max_obstacles: int = DEFAULT_MAX_OBSTACLES
    n: int = DEFAULT_SWITCH_ORDER

    def __post_init__(self):
        for key, v in (("max_obstacles", self.max_obstacles), ("n", self.n)):
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{key} must be an integer >= 1, got {v!r}")
        if self.max_obstacles > MAX_OBSTACLE_SLOTS:
            raise ValueError(
                f"max_obstacles must be at most {MAX_OBSTACLE_SLOTS}, got {self.max_obstacles}: the generated C "
                "grows with the square of the slot count (measured: 64 slots take 12 s and 6 MB of C, 128 take 50 s)"
            )


#: Most obstacle slots of a generated avoidance controller (generation time and code size grow quadratically).
MAX_OBSTACLE_SLOTS = 64

#: The default generation settings.
DEFAULT_SPEC = ControllerSpec()


def _restrict(law: ca.Function, name: str, outputs: list[str]) -> ca.Function:
    """``law`` with only ``outputs``, renamed, common subexpressions merged (same graph)."""
    ins = law.sx_in()
    res = law.call(ins)
    keep = [res[law.index_out(o)] for o in outputs]
    return ca.Function(name, ins, keep, law.name_in(), outputs, {"cse": True})


@cache
def positioning_function() -> ca.Function:
    """Law (9)-(10) as generated: ``(q, z, target, K1, Kp, Ki, u_max) -> (u, omega, z_dot)``."""
    return _restrict(laws.positioning(), "wheelbot_positioning_graph", ["u", "omega", "z_dot"])


@cache
def avoidance_function(spec: ControllerSpec = DEFAULT_SPEC, k: int | None = None) -> ca.Function:
    """Law (22)-(24) as generated for ``k`` obstacles (default ``spec.max_obstacles``).

    ``(q, target, obstacles, beta, delta, chi_a, chi_b, K1, Ks, u_max) -> (u, omega)``, named
    ``wheelbot_avoidance_graph_k<k>``.
    """
    k = spec.max_obstacles if k is None else k
    law = laws.avoidance(spec.n, k)
    return _restrict(law, f"wheelbot_avoidance_graph_k{k}", ["u", "omega"])


#: |a| up to which the C takes the wrapped heading error atan2(sin a, cos a) to be ``a`` itself
#: (exact in real arithmetic on (−π, π); 3 keeps the fast path 0.14 rad away from the jump at ±π).
WRAP_FAST_BOUND = 3.0

#: The three statements CasADi writes for atan2(sin a, cos a) when sin a and cos a have no other use:
#: ``s=sin(a); a=cos(a); s=atan2(s,a);`` (registers reused, after the precision-generic rewrite).
_WRAP_TEXT = re.compile(
    r"^(?P<ind>[ \t]*)(?P<s>a\d+)=WB_MATH\(sin\)\((?P<a>a\d+)\);\n"
    r"(?P=ind)(?P=a)=WB_MATH\(cos\)\((?P=a)\);\n"
    r"(?P=ind)(?P=s)=WB_MATH\(atan2\)\((?P=s),(?P=a)\);\n",
    re.MULTILINE,
)


def wrap_count(fn: ca.Function) -> int:
    """Number of ``atan2(sin a, cos a)`` in ``fn``'s tape whose sin and cos feed nothing else.

    Values are followed by the instruction that made them (the tape reuses work slots), so a
    sin or cos with any second use, or an atan2 of a sin and cos of different values, is not
    counted.
    """
    from wheelbot_cas.tape.interpreter import Tape

    made: dict[int, int] = {}  # work slot -> instruction that wrote its current value
    args_of: list[tuple[int, ...]] = []
    uses: dict[int, int] = {}
    prog = Tape(fn).program
    for k, (op, a, r, _) in enumerate(prog):
        src = () if op == ca.OP_INPUT else tuple(made[i] for i in a)
        for j in src:
            uses[j] = uses.get(j, 0) + 1
        args_of.append(src)
        if op != ca.OP_OUTPUT:
            made[r[0]] = k
    n = 0
    for k, (op, _, _, _) in enumerate(prog):
        if op != ca.OP_ATAN2:
            continue
        s, c = args_of[k]
        if (prog[s][0], prog[c][0]) == (ca.OP_SIN, ca.OP_COS) and args_of[s] == args_of[c]:
            n += uses[s] == 1 and uses[c] == 1
    return n


def wrap_fast_path(c_text: str, fns: list[ca.Function]) -> str:
    """CasADi's C of ``fns`` with every wrap ``atan2(sin a, cos a)`` given the fast path ``a``.

    ``s=sin(a); a=cos(a); s=atan2(s,a);`` becomes ``if (|a| <= B) s=a; else { …the same… }``
    with B = :data:`WRAP_FAST_BOUND`: only the choice of the statements to run is added, no
    arithmetic. Since sin a and cos a have no other use (checked on the tape by
    :func:`wrap_count`), the register ``a`` is dead after the atan2 on both paths.

    Raises
    ------
    RuntimeError
        If the text holds a different number of such patterns than the tapes (CasADi wrote
        them differently): the generation stops rather than guess.
    """
    want = sum(wrap_count(f) for f in fns)

    def fast(m: re.Match) -> str:
        ind, s, a = m["ind"], m["s"], m["a"]
        _check_dead(c_text, m.end(), a)
        slow = f"{s}=WB_MATH(sin)({a}); {a}=WB_MATH(cos)({a}); {s}=WB_MATH(atan2)({s},{a});"
        return (
            f"{ind}/* wrap(a) = a for |a| <= {WRAP_FAST_BOUND:g} (< pi): no sin, cos, atan2 round trip */\n"
            f"{ind}if (WB_MATH(fabs)({a}) <= WB_C({WRAP_FAST_BOUND!r})) {s}={a};\n"
            f"{ind}else {{ {slow} }}\n"
        )

    out, got = _WRAP_TEXT.subn(fast, c_text)
    if got != want:
        raise RuntimeError(f"{[f.name() for f in fns]}: {got} wrap patterns in CasADi's C, {want} in the tapes")
    return out


def _check_dead(c_text: str, pos: int, reg: str) -> None:
    """Raise unless register ``reg`` is written before it is read again after ``pos`` (or never read).

    The text-level twin of :func:`wrap_count`'s single-use condition: after the wrap the register
    of ``a`` holds cos a on the slow path and a on the fast one, so nothing may read it.
    """
    name = re.compile(rf"\b{reg}\b")
    for line in c_text[pos:].splitlines():
        if line.startswith("}") or line.strip().startswith("return"):
            return
        if not name.search(line):
            continue
        lhs, eq, rhs = line.partition("=")
        if eq and lhs.strip() == reg and not name.search(rhs):
            return
        raise RuntimeError(f"wrap fast path: {reg} is read after the wrap ({line.strip()!r})")


#: A helper CasADi writes into a generated file (``casadi_sq``, ``casadi_fmax``, …): a global
#: function of the file, named through the file's ``CASADI_PREFIX``.
_HELPER_DEF = re.compile(r"^casadi_real (casadi_\w+)\(", re.MULTILINE)


def static_helpers(c_text: str) -> str:
    """CasADi's C with its helper functions (``casadi_sq``, ``casadi_fmax``, …) made ``static``.

    CasADi defines them as global functions. In a shared library (``-fPIC``, how the harness and
    any host-side user builds it) a global function may be interposed, so the compiler calls
    ``x*x`` through the PLT instead of inlining it, and spills every live value around each call.
    ``static`` changes the linkage only: each helper is used in its own file alone (the header
    declares none of them; a declaration there would make the build fail), and the arithmetic is
    the same expression.

    Raises
    ------
    RuntimeError
        If the text defines no helper as CasADi writes them (CasADi changed its output).
    """
    names = _HELPER_DEF.findall(c_text)
    if not names:
        raise RuntimeError("static_helpers: no CasADi helper definition in the C text")
    return _HELPER_DEF.sub(r"static casadi_real \1(", c_text)


#: CasADi's body of its fmax / fmin helpers (after the precision-generic rewrite): a libm call.
_MINMAX_BODY = (
    "casadi_real casadi_f{op}(casadi_real x, casadi_real y) {{\n"
    "/* Pre-c99 compatibility */\n"
    "#if __STDC_VERSION__ < 199901L\n"
    "  return x{cmp}y ? x : y;\n"
    "#else\n"
    "  return WB_MATH(f{op})(x, y);\n"
    "#endif\n"
    "}}\n"
)


def inline_fmin_fmax(c_text: str) -> str:
    """CasADi's ``casadi_fmax`` / ``casadi_fmin`` helpers without the libm call.

    C99's fmax(x, y) is y if x is NaN, x if y is NaN, else the larger of the two; glibc's x86-64
    fmax returns y when they compare equal (±0). ``(x > y || y != y) ? x : y`` is that, bit for bit
    (both NaN: x, a NaN), and likewise fmin with ``<``; the tests compare the generated helpers with
    the platform's libm and with CasADi's VM on ±0, subnormals, ±inf and NaN, in both precisions.
    The call of libm's fmax through the PLT is what it saves (one per call of law (22) with no
    obstacle near, three with one).

    Raises
    ------
    RuntimeError
        If the text defines a helper in a form other than CasADi's known one.
    """
    for op, cmp in (("max", ">"), ("min", "<")):
        known = _MINMAX_BODY.format(op=op, cmp=cmp)
        defined = re.search(rf"^(static )?casadi_real casadi_f{op}\(", c_text, re.MULTILINE)
        if defined is None:
            continue
        if known not in c_text:
            raise RuntimeError(f"inline_fmin_fmax: casadi_f{op} is not written as CasADi's known helper")
        lean = (
            f"casadi_real casadi_f{op}(casadi_real x, casadi_real y) {{\n"
            f"/* f{op} without libm: x if x {cmp} y or y is NaN, else y (C99's f{op}; glibc's bit for bit) */\n"
            f"  return (x {cmp} y || y != y) ? x : y;\n"
            "}\n"
        )
        c_text = c_text.replace(known, lean)
    return c_text


#: A null-checked read of CasADi's C (``arg[i]? arg[i][j] : 0``) and write (``if (res[i]!=0) ``).
_NULL_READ = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_NULL_WRITE = re.compile(r"if \(res\[\d+\]!=0\) ")
_ENTRY = (
    "int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem){{\n"
    "  return {body}(arg, res, iw, w, mem);\n"
    "}}\n"
)
_DECL = "int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);\n"
#: Suffix of the entry that takes every pointer non-NULL (:func:`direct_entries`).
DIRECT = "_direct"
#: The one static helper through which every public entry keeps CasADi's NULL convention.
_NULL_HELPER = "wb_null_convention"
_NULL_HELPER_C = (
    "/* CasADi's convention of the public entries: a NULL input reads as zeros, a NULL output is not\n"
    "   written (the body gets the caller's pointers, an all-zero array and a scratch for NULL) */\n"
    "typedef struct {{\n"
    "  const casadi_real* a[{sz_arg}];\n"
    "  casadi_real* r[{sz_res}];\n"
    "  casadi_real skip[{n_out}];\n"
    "}} {helper}_ptrs;\n"
    "static void {helper}(const casadi_real** arg, casadi_real** res, {helper}_ptrs* p,\n"
    "    casadi_int n_arg, casadi_int n_res){{\n"
    "  static const casadi_real zeros[{n_in}] = {{0}};\n"
    "  casadi_int i;\n"
    "  for (i = 0; i < n_arg; ++i) p->a[i] = arg[i] ? arg[i] : zeros;\n"
    "  for (i = 0; i < n_res; ++i) p->r[i] = res[i] ? res[i] : p->skip;\n"
    "}}\n"
)


def direct_entries(c_text: str, h_text: str, fns: list[ca.Function]) -> tuple[str, str]:
    """CasADi's C and header of ``fns`` with an entry ``<name>_direct`` whose pointers are all non-NULL.

    CasADi's body reads each input as ``arg[i]? arg[i][j] : 0`` and writes each output under
    ``if (res[i]!=0)`` (its convention: a NULL input reads as zeros, a NULL output is not written).
    The wrapper never passes NULL, so those tests are pure cost on every call (a load, a test and a
    branch per read: 2–3 % of the instructions of a call of law (22)). The body loses them, the
    public ``<name>`` keeps the convention through one static helper shared by every entry (written
    once, before the first entry), which passes the body its own pointers (an all-zero array for a
    NULL input, a scratch for a NULL output), and ``<name>_direct`` calls the body with the caller's.
    Same arithmetic, same bits; only the pointers' handling moves.

    Raises
    ------
    RuntimeError
        If a Function's entry or body is not in CasADi's known form.
    """
    for f in fns:
        name = f.name()
        m = re.search(
            rf"int {re.escape(name)}\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, "
            r"casadi_real\* w, int mem\)\{\n  return (casadi_f\d+)\(arg, res, iw, w, mem\);\n\}\n",
            c_text,
        )
        if m is None:
            raise RuntimeError(f"direct_entries: {name} is not CasADi's known entry")
        body = m.group(1)
        start = c_text.index(f"static int {body}(const casadi_real** arg, casadi_real** res,")
        end = c_text.index("\n}\n", start)
        code = c_text[start:end]
        if not _NULL_READ.search(code):
            raise RuntimeError(f"direct_entries: no null-checked read in {name}'s body")
        code = _NULL_WRITE.sub("", _NULL_READ.sub(r"arg[\1][\2]", code))
        c_text = c_text[:start] + code + c_text[end:]
        public = (
            f"int {name}(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem){{\n"
            f"  {_NULL_HELPER}_ptrs p;\n"
            f"  {_NULL_HELPER}(arg, res, &p, {f.sz_arg()}, {f.sz_res()});\n"
            f"  return {body}(p.a, p.r, iw, w, mem);\n"
            "}\n"
            "\n"
            "/* every pointer of arg and res non-NULL (the wrapper's call) */\n"
            + _ENTRY.format(name=name + DIRECT, body=body)
        )
        c_text = c_text.replace(m.group(0), public)
        decl = _DECL.format(name=name)
        if decl not in h_text:
            raise RuntimeError(f"direct_entries: the header does not declare {name} in CasADi's form")
        h_text = h_text.replace(
            decl,
            decl
            + "/* the same with every pointer of arg and res non-NULL (no NULL tests) */\n"
            + _DECL.format(name=name + DIRECT),
        )
    first = c_text.index(f"\nint {fns[0].name()}(const casadi_real** arg,") + 1
    helper = _NULL_HELPER_C.format(
        helper=_NULL_HELPER,
        n_in=max([f.nnz_in(i) for f in fns for i in range(f.n_in())] + [1]),
        n_out=max([f.nnz_out(i) for f in fns for i in range(f.n_out())] + [1]),
        sz_arg=max(f.sz_arg() for f in fns),
        sz_res=max(f.sz_res() for f in fns),
    )
    return c_text[:first] + helper + "\n" + c_text[first:], h_text


def _check_input_order(fn: ca.Function, expected: list[str]) -> None:
    if fn.name_in() != expected:
        raise RuntimeError(f"{fn.name()}: inputs {fn.name_in()} changed; the wrapper expects {expected}")


def controller_files(spec: ControllerSpec = DEFAULT_SPEC) -> dict[str, str]:
    """Every C file of the two controllers, ``{file name: text}`` (deterministic)."""
    from wheelbot_cas.build import csource

    pos = positioning_function()
    avo = [avoidance_function(spec, k) for k in range(spec.max_obstacles + 1)]
    _check_input_order(pos, ["q", "z", "target", "K1", "Kp", "Ki", "u_max"])
    for f in avo:
        _check_input_order(f, ["q", "target", "obstacles", "beta", "delta", "chi_a", "chi_b", "K1", "Ks", "u_max"])
    files = {
        "wheelbot_real.h": csource.REAL_HEADER,
        "wheelbot_status.h": template("wheelbot_status.h"),
        "wheelbot_positioning.h": template("wheelbot_positioning.h"),
        "wheelbot_positioning.c": template("wheelbot_positioning.c"),
        "wheelbot_avoidance.h": template("wheelbot_avoidance.h.in").format(m=spec.max_obstacles, n=spec.n),
        "wheelbot_avoidance.c": template("wheelbot_avoidance.c.in").format(
            table="\n".join(f"    {f.name()}{DIRECT}," for f in avo),
            sz_arg=max(f.sz_arg() for f in avo),
            sz_res=max(f.sz_res() for f in avo),
        ),
    }
    files.update(csource.generate(pos))
    files.update(csource.generate(avo, "wheelbot_avoidance_graph"))
    for name, fns in (("wheelbot_positioning_graph.c", [pos]), ("wheelbot_avoidance_graph.c", avo)):
        files[name] = static_helpers(inline_fmin_fmax(wrap_fast_path(files[name], fns)))
    files["wheelbot_avoidance_graph.c"], files["wheelbot_avoidance_graph.h"] = direct_entries(
        files["wheelbot_avoidance_graph.c"], files["wheelbot_avoidance_graph.h"], avo
    )
    return files


#: The C sources of the controller library (what a firmware project compiles).
LIBRARY_SOURCES = (
    "wheelbot_positioning.c",
    "wheelbot_positioning_graph.c",
    "wheelbot_avoidance.c",
    "wheelbot_avoidance_graph.c",
)
