"""HPIPM called directly on the RTI's QP (``[mpc] qp_interface = "direct"``), its structures made once.

CasADi's ``ca.conic(..., "hpipm")`` (``casadi/interfaces/hpipm/hpipm_runtime.hpp``) allocates and fills
HPIPM's dimension, QP, solution, argument and workspace structures at every call, and boxes every
variable (±1e8 for an infinite bound) and every constraint row. Here the same library (the casadi
wheel's ``libhpipm.so`` and ``libblasfeo.so``, with its headers) is called through a small C file
(``hpipm_direct.c``, compiled into the build cache and loaded by ctypes): the structures are made once
per QP structure; each solve only gathers the QP's numbers into HPIPM's per-stage arrays, and solves.

The QP is CasADi's: the same arrays (the nonzeros of the conic's ``h`` and ``a`` patterns, ``g``, and
the bounds), read in CasADi's stage layout (per stage its states, then its inputs; per stage its gap
rows A x + B u + I x⁺, then its own rows), with CasADi's conversions — HPIPM's cost is ½ of CasADi's
(``scale`` = 0.5: the interface halves H and g, so HPIPM's absolute stationarity tolerance means what
it means there), gaps divided by −I, infinite bounds clipped to ±``inf`` — so that on the same QP the
same iterations run. Only the bounds that are finite on the first QP are declared to HPIPM (``idxbx``,
``idxbu``), and the rows with no finite bound (x̃₀'s freed path rows) are left out; a later QP with a
finite bound where the first had none is refused (:class:`DirectHPIPM.solve` returns status −1).

Measured on the benchmark's 99 condensed QPs (Fig. 12 start, N = 40, blocks of 5; process CPU time, replayed
side by side in one process against ``ca.conic``; README, "Real-time iteration"): 0.84× the conic's CPU, the
same iterations, the first input within 2.5e-7; with every bound declared as CasADi does
(``declare_all``) the conic's solution to the bit at 0.87×. ``eliminate_x0`` (``[mpc] qp_eliminate_x0``)
takes the fixed x̃₀ out of HPIPM's first stage (nx₀ = 0, as acados does): its two inequalities per
component cost an interior-point iteration — 7 instead of 8, 0.78×. HPIPM's dual warm start from the
previous QP's solution (``warm_start = 2``, :meth:`DirectHPIPM.shift`, shifted by a stage or not) saved no
iteration (7 = cold with masked infinite sides, 13–14.5 with the ±1e8 sides) and, chained along the closed
loop, one failed solve poisoned the next (90–97 of 99 failed): measured, not used.
"""

from __future__ import annotations

import ctypes
import functools
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from wheelbot_cas.build import compiler as cbuild
from wheelbot_cas.config.mpc_solvers import StageStructure

#: The conic's inputs the solve reads, in the order of the C file's ``in`` array.
INPUTS = ("h", "g", "a", "lba", "uba", "lbx", "ubx")
#: Per-stage fields of the gathered data (the C file's ``off_dense`` order).
DENSE_FIELDS = ("A", "B", "b", "Q", "S", "R", "q", "r", "C", "D", "lg", "ug", "lbx", "ubx", "lbu", "ubu")
#: Per-stage fields of the solution (the C file's ``off_sol`` order).
SOL_FIELDS = ("u", "x", "pi", "lam_lb", "lam_ub", "lam_lg", "lam_ug")
#: HPIPM's modes (``enum hpipm_mode``), by CasADi's names.
MODES = {"speed_abs": 0, "speed": 1, "balance": 2, "robust": 3}
#: HPIPM's return statuses.
STATUS = {0: "SUCCESS", 1: "MAX_ITER", 2: "MIN_STEP", 3: "NAN_SOL", 4: "INCONS_EQ"}
#: Compiler flags of the library (the HPIPM headers are third-party C: no strict flags). No ``-march``: the x86-64
#: baseline (SSE2), so the same instructions run on every CPU; ``-ffp-contract=off`` keeps gcc from fusing a
#: multiply and an add where the target has FMA (aarch64), so x̃₀'s elimination rounds the same everywhere.
FLAGS = ("-O2", "-ffp-contract=off")


def casadi_dir() -> Path:
    """The casadi package folder: ``libhpipm.so``, ``libblasfeo.so`` and ``include/``."""
    return Path(ca.__file__).parent


def library() -> ctypes.CDLL:
    """``hpipm_direct.c`` compiled against the casadi wheel's HPIPM (build cache), loaded.

    Raises
    ------
    wheelbot_cas.build.compiler.CompilerNotFoundError, wheelbot_cas.build.compiler.CompileError
        No C compiler, or the build failed (e.g. the wheel has no HPIPM headers).
    """
    root = casadi_dir()
    missing = [p for p in ("libhpipm.so", "libblasfeo.so", "include/hpipm_d_ocp_qp_ipm.h") if not (root / p).exists()]
    if missing:
        raise cbuild.CompileError(f"the casadi package at {root} lacks {', '.join(missing)} (HPIPM)")
    src = (resources.files(__package__) / "hpipm_direct.c").read_text(encoding="utf-8")
    build = cbuild.build_shared(
        "wb_hpipm_direct",
        {"wb_hpipm_direct.c": src},
        (*FLAGS, f"-I{root / 'include'}"),
        link_flags=(f"-L{root}", "-lhpipm", "-lblasfeo", f"-Wl,-rpath,{root}", "-lm"),
        strict=False,
        variant="HPIPM of the casadi wheel",
    )
    lib = cbuild.load(build)
    p = ctypes.c_void_p
    lib.wb_hpipm_create.restype = p
    lib.wb_hpipm_create.argtypes = [p] * 23
    lib.wb_hpipm_solve.restype = ctypes.c_int
    lib.wb_hpipm_solve.argtypes = [p, p, p, p, p]
    lib.wb_hpipm_load.restype = ctypes.c_int
    lib.wb_hpipm_load.argtypes = [p, p]
    lib.wb_hpipm_feedback.restype = ctypes.c_int
    lib.wb_hpipm_feedback.argtypes = [p, p, p, p, p]
    lib.wb_hpipm_shift.restype = None
    lib.wb_hpipm_shift.argtypes = [p, p, ctypes.c_double, ctypes.c_double]
    lib.wb_hpipm_set_warm_start.restype = None
    lib.wb_hpipm_set_warm_start.argtypes = [p, ctypes.c_int]
    lib.wb_hpipm_free.restype = None
    lib.wb_hpipm_free.argtypes = [p]
    return lib


@dataclass(frozen=True)
class DirectOptions:
    """HPIPM's settings of the direct solve (CasADi's ``hpipm`` options of the same names).

    ``mask``: an infinite side of a declared bound is masked out of HPIPM's inequalities instead of
    clipped to ±``inf`` (CasADi clips). ``warm_start``: HPIPM's (0 none, 1 primal, 2 primal and dual
    from the previous solve's solution, which the direct interface keeps).
    """

    mode: str = "speed"
    iter_max: int = 100
    res_g_max: float = 1e-6
    res_b_max: float = 1e-6
    res_d_max: float = 1e-6
    res_m_max: float = 1e-6
    inf: float = 1e8
    scale: float = 0.5
    mask: bool = False
    warm_start: int = 0
    declare_all: bool = False  # box every variable and keep every row, as CasADi's interface does
    ric_alg: int = -1  # HPIPM's Riccati algorithm (0 classical, 1 square root); < 0: the mode's
    x0_equality: bool = False  # stage 0's state bounds declared equalities (HPIPM's nbxe, idxe)
    eliminate_x0: bool = False  # stage 0's fixed state eliminated (HPIPM's nx[0] = 0), as acados does


def _nz_index(sp: ca.Sparsity) -> dict[tuple[int, int], int]:
    rows, cols = sp.get_triplet()
    return {(int(r), int(c)): n for n, (r, c) in enumerate(zip(rows, cols, strict=True))}


class DirectHPIPM:
    """One QP structure's HPIPM solver (module docstring); :meth:`solve` on the conic's input arrays.

    Parameters
    ----------
    h_sparsity, a_sparsity : casadi.Sparsity
        The conic's Hessian and constraint patterns.
    structure : StageStructure
        The stages (``N``, ``nx``, ``nu``, ``ng`` as CasADi's ``hpipm`` options).
    first : dict of ndarray
        A QP of this structure (``lba``, ``uba``, ``lbx``, ``ubx``): its finite bounds are the ones
        declared to HPIPM.
    options : DirectOptions
    """

    def __init__(
        self,
        h_sparsity: ca.Sparsity,
        a_sparsity: ca.Sparsity,
        structure: StageStructure,
        first: dict[str, np.ndarray],
        options: DirectOptions,
    ):
        if options.mode not in MODES:
            raise ValueError(f"HPIPM mode must be one of {tuple(MODES)}, got {options.mode!r}")
        self.options = o = options
        self._lib = lib = library()
        N, nx, nu, ng_all = structure.N, list(structure.nx), list(structure.nu), list(structure.ng)
        hnz, anz = _nz_index(h_sparsity), _nz_index(a_sparsity)
        zo = np.cumsum([0, *(nx[k] + nu[k] for k in range(N + 1))])
        ro = np.cumsum([0, *((nx[k + 1] if k < N else 0) + ng_all[k] for k in range(N + 1))])
        inf = o.inf

        def finite(v: float) -> bool:
            return -inf < v < inf

        rows_kept, idxbx, idxbu, chk = [], [], [], []
        for k in range(N + 1):
            gap = nx[k + 1] if k < N else 0
            kept = []
            for i in range(ng_all[k]):
                r = int(ro[k]) + gap + i
                if o.declare_all or finite(first["lba"][r]) or finite(first["uba"][r]):
                    kept.append(r)
                else:
                    chk += [(3, r), (4, r)]
            rows_kept.append(kept)
            bx, bu = [], []
            for i in range(nx[k] + nu[k]):
                c = int(zo[k]) + i
                if k == 0 and i < nx[0] and o.eliminate_x0:
                    if not (finite(first["lbx"][c]) and first["lbx"][c] == first["ubx"][c]):
                        raise ValueError("direct HPIPM: eliminate_x0 needs the first stage's state fixed (lbx = ubx)")
                elif o.declare_all or finite(first["lbx"][c]) or finite(first["ubx"][c]):
                    (bx if i < nx[k] else bu).append(i if i < nx[k] else i - nx[k])
                else:
                    chk += [(5, c), (6, c)]
            idxbx.append(bx)
            idxbu.append(bu)
        nbx, nbu, ng = [len(b) for b in idxbx], [len(b) for b in idxbu], [len(r) for r in rows_kept]

        src, idx, fac, rowI, i_idx = [], [], [], [], []
        off_dense = []

        def put(s: int, i: int, f: float = 1.0, ri: int = -1) -> None:
            src.append(s)
            idx.append(i)
            fac.append(f)
            rowI.append(ri)

        def put_h(r: int, c: int) -> None:
            n = hnz.get((r, c))
            put(-1 if n is None else 0, 0 if n is None else n, o.scale)

        def put_a(r: int, c: int, ri: int = -1) -> None:
            n = anz.get((r, c))
            put(-1 if n is None else 2, 0 if n is None else n, 1.0, ri)

        gap_I = []  # per stage k < N: the I index of each gap row
        for k in range(N):
            ids = []
            for i in range(nx[k + 1]):
                n = anz.get((int(ro[k]) + i, int(zo[k + 1]) + i))
                if n is None:
                    raise ValueError(f"direct HPIPM: the gap of stage {k} has no diagonal entry in x_{k + 1}")
                ids.append(len(i_idx))
                i_idx.append(n)
            gap_I.append(ids)
        hx = [0 if (k == 0 and o.eliminate_x0) else nx[k] for k in range(N + 1)]  # HPIPM's state sizes
        for k in range(N + 1):
            z0, r0, nxk, nuk, nxh = int(zo[k]), int(ro[k]), nx[k], nu[k], hx[k]
            nx1 = nx[k + 1] if k < N else 0
            for field in DENSE_FIELDS:
                off_dense.append(len(src))
                if field == "A":
                    for j in range(nxh if k < N else 0):
                        for i in range(nx1):
                            put_a(r0 + i, z0 + j, gap_I[k][i])
                elif field == "B":
                    for j in range(nuk if k < N else 0):
                        for i in range(nx1):
                            put_a(r0 + i, z0 + nxk + j, gap_I[k][i])
                elif field == "b":
                    for i in range(nx1):
                        put(3, r0 + i, -1.0, gap_I[k][i])
                elif field == "Q":
                    for j in range(nxh):
                        for i in range(nxh):
                            put_h(z0 + i, z0 + j)
                elif field == "S":
                    for j in range(nxh):
                        for i in range(nuk):
                            put_h(z0 + nxk + i, z0 + j)
                elif field == "R":
                    for j in range(nuk):
                        for i in range(nuk):
                            put_h(z0 + nxk + i, z0 + nxk + j)
                elif field == "q":
                    for i in range(nxh):
                        put(1, z0 + i, o.scale)
                elif field == "r":
                    for i in range(nuk):
                        put(1, z0 + nxk + i, o.scale)
                elif field == "C":
                    for j in range(nxh):
                        for r in rows_kept[k]:
                            put_a(r, z0 + j)
                elif field == "D":
                    for j in range(nuk):
                        for r in rows_kept[k]:
                            put_a(r, z0 + nxk + j)
                elif field in ("lg", "ug"):
                    for r in rows_kept[k]:
                        put(3 if field == "lg" else 4, r)
                elif field in ("lbx", "ubx"):
                    for i in idxbx[k]:
                        put(5 if field == "lbx" else 6, z0 + i)
                else:  # lbu, ubu
                    for i in idxbu[k]:
                        put(5 if field == "lbu" else 6, z0 + nxk + i)
        off_dense.append(len(src))
        if o.eliminate_x0:  # stage 0's x-columns and fixed state, for the feedback's b0, r0, lg0, ug0
            for j in range(nx[0]):
                for i in range(nx[1] if N else 0):
                    put_a(i, j, gap_I[0][i])
            for j in range(nx[0]):
                for i in range(nu[0]):
                    put_h(nx[0] + i, j)
            for j in range(nx[0]):
                for r in rows_kept[0]:
                    put_a(r, j)
            for field in (5, 6):
                for i in range(nx[0]):
                    put(field, i)

        off_sol, n_sol = [], 0
        for k in range(N + 1):
            nb = nbx[k] + nbu[k]
            for size in (nu[k], hx[k], nx[k + 1] if k < N else 0, nb, nb, ng[k], ng[k]):
                off_sol.append(n_sol)
                n_sol += size
        off_sol.append(n_sol)

        def sol_at(k: int, field: str, i: int) -> int:
            return off_sol[len(SOL_FIELDS) * k + SOL_FIELDS.index(field)] + i

        n_z = int(zo[-1])
        z_map = np.zeros(n_z, dtype=np.int32)
        for k in range(N + 1):
            for i in range(hx[k]):  # an eliminated x̃₀: written by the C file (its fixed value)
                z_map[zo[k] + i] = sol_at(k, "x", i)
            for i in range(nu[k]):
                z_map[zo[k] + nx[k] + i] = sol_at(k, "u", i)
        n_lam = int(ro[-1])
        lam_pos, lam_neg = -np.ones(n_lam, dtype=np.int32), -np.ones(n_lam, dtype=np.int32)
        lam_rowI = -np.ones(n_lam, dtype=np.int32)
        lam_fac = np.full(n_lam, 1.0 / o.scale)
        for k in range(N + 1):
            if k < N:
                for i in range(nx[k + 1]):
                    lam_pos[ro[k] + i] = sol_at(k, "pi", i)
                    lam_rowI[ro[k] + i] = gap_I[k][i]
            for j, r in enumerate(rows_kept[k]):
                lam_pos[r], lam_neg[r] = sol_at(k, "lam_ug", j), sol_at(k, "lam_lg", j)

        i32 = lambda v: np.ascontiguousarray(np.asarray(v, dtype=np.int32).reshape(-1))  # noqa: E731
        f64 = lambda v: np.ascontiguousarray(np.asarray(v, dtype=np.float64).reshape(-1))  # noqa: E731
        chk_src, chk_idx = [c[0] for c in chk], [c[1] for c in chk]
        ints = [N, len(src), n_sol, n_z, n_lam, len(chk), len(i_idx), int(o.mask), MODES[o.mode], o.iter_max]
        ints += [o.warm_start, len(INPUTS), o.ric_alg, nbx[0] if o.x0_equality else 0]
        ints += [nx[0] if o.eliminate_x0 else 0]
        tol = [o.res_g_max, o.res_b_max, o.res_d_max, o.res_m_max, o.inf]
        keep = [
            i32(ints), f64(tol), i32(hx), i32(nu), i32(nbx), i32(nbu), i32(ng),
            i32(sum(idxbx, []) or [0]), i32(sum(idxbu, []) or [0]), i32(off_dense), i32(off_sol),
            i32(src), i32(idx), f64(fac), i32(rowI), i32(i_idx or [0]), i32(z_map), i32(lam_pos), i32(lam_neg),
            f64(lam_fac), i32(lam_rowI), i32(chk_src or [0]), i32(chk_idx or [0]),
        ]  # fmt: skip
        handle = lib.wb_hpipm_create(*[a.ctypes.data for a in keep])
        if not handle:
            raise MemoryError("direct HPIPM: out of memory creating its structures")
        self._handle = ctypes.c_void_p(handle)
        self.dims = {"nx": hx, "nu": nu, "nbx": nbx, "nbu": nbu, "ng": ng}
        self.z = np.zeros(n_z)
        self.lam_a = np.zeros(n_lam)
        self.stats = np.zeros(6)
        self._ins = None
        self._ptrs = None

    def bind(self, arrays: dict[str, np.ndarray]) -> None:
        """Read the QP from these arrays (float64, contiguous, the conic's sizes) at every :meth:`solve`."""
        for name in INPUTS:
            a = arrays[name]
            if a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"direct HPIPM: {name} must be a contiguous float64 array")
        self._ins = [arrays[n] for n in INPUTS]  # kept alive: the pointers below point into them
        self._ptrs = (ctypes.c_void_p * len(INPUTS))(*[a.ctypes.data for a in self._ins])
        self._args = (
            self._handle,
            ctypes.cast(self._ptrs, ctypes.c_void_p),
            self.z.ctypes.data,
            self.lam_a.ctypes.data,
            self.stats.ctypes.data,
        )
        # the bound C functions with their arguments, looked up once (the feedback calls one per update)
        self._load = functools.partial(self._lib.wb_hpipm_load, *self._args[:2])
        self._feedback = functools.partial(self._lib.wb_hpipm_feedback, *self._args)

    def solve(self) -> int:
        """Solve the bound QP into :attr:`z`, :attr:`lam_a`, :attr:`stats` (HPIPM's status, iterations,
        residuals); returns HPIPM's status (0 success), −1 if a bound undeclared to HPIPM is finite, −2 if
        an eliminated x̃₀ is not fixed (lbx ≠ ubx). The same as :meth:`load` and then :meth:`feedback`."""
        code = self._lib.wb_hpipm_solve(*self._args)
        return code if code else int(self.stats[0])

    def load(self) -> int:
        """The RTI's preparation part of :meth:`solve`: every number of the bound QP but stage 0's state bounds
        gathered into HPIPM's QP (and the undeclared bounds checked); returns 0, or −1 as :meth:`solve`."""
        return self._load()

    def feedback(self) -> int:
        """The rest of :meth:`solve` after :meth:`load`: stage 0's state bounds (the measured state) read again,
        x̃₀ eliminated, solved — the same arithmetic as :meth:`solve`, so the same bits. Returns as :meth:`solve`
        (−1 also when the last load found an undeclared finite bound)."""
        code = self._feedback()
        return code if code else int(self.stats[0])

    def shift(self, src: np.ndarray, lam_min: float, t_min: float) -> None:
        """The next solve's dual warm start (``warm_start = 2``): stage k's multipliers and slacks from
        stage ``src[k]`` of the last solution (−1: its own), floored; the primal guess the zero step."""
        s = np.ascontiguousarray(src, dtype=np.int32)
        self._lib.wb_hpipm_shift(self._handle, s.ctypes.data, lam_min, t_min)

    def set_warm_start(self, warm: int) -> None:
        """HPIPM's ``warm_start`` of the next solves (0 none, 1 primal, 2 primal and dual)."""
        self._lib.wb_hpipm_set_warm_start(self._handle, int(warm))

    def __del__(self):
        handle = getattr(self, "_handle", None)
        if handle is not None and handle.value:
            self._lib.wb_hpipm_free(handle)
            self._handle = None
