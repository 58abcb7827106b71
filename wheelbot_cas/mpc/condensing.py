"""Partial condensing of the RTI's QP: consecutive intervals merged into one QP stage, in the graph.

The QP of :func:`wheelbot_cas.mpc.rti.preparation_function` has one stage per shooting interval
(x̃_k, v_k). Merging ``M`` consecutive intervals into one stage eliminates the states inside the
block through the linearised gaps, Δx̃_{k+1} = A_k Δx̃_k + B_k Δv_k + c_k: the step is
Δw = T z + t, with z the block's first state and all its inputs. The condensed QP in z::

    min ½ zᵀ (Tᵀ H T) z + (Tᵀ (H t + ∇f))ᵀ z
    s.t. lba − A t ≤ A T z ≤ uba − A t   (the rows left: block-end gaps, every stage constraint),
         lbx ≤ z ≤ ubx,

has N/M stages of 5 states and 2M inputs (HPIPM's Riccati recursion then runs over fewer,
larger blocks: acados gains 1.7× from it on this OCP's size). Its solution gives the step of the
uncondensed QP exactly (Δw = T z + t), and the multipliers of the eliminated gaps follow from
stationarity in the eliminated states, by a backward recursion (:attr:`Condensing.expand`).
Everything is SX expressions of the uncondensed QP's arrays, so it compiles into the RTI's
preparation Function with the rest. ``M = 1`` is the identity (no state eliminated).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from wheelbot_cas.config.mpc_solvers import StageStructure
from wheelbot_cas.mpc.ocp import Layout

#: Inputs of :attr:`Condensing.condense` (the uncondensed QP's arrays, nonzeros of their patterns).
QP_NAMES = ("h", "g", "a", "lba", "uba", "lbx", "ubx")


def blocks_of(N: int, M: int) -> list[list[int]]:
    """The intervals 0 … N−1 in consecutive blocks of ``M`` (the last may be shorter)."""
    return [list(range(j, min(j + M, N))) for j in range(0, N, M)]


def _nonzeros(x: ca.SX) -> ca.SX:
    """The structural nonzeros of ``x`` as a column (the QP solver's input layout)."""
    return ca.vertcat(*x.nonzeros())


def _diagonal_inverse(block: ca.SX, what: str) -> ca.SX:
    """Inverse of a structurally diagonal block (the gaps' −I in the next state)."""
    if not block.sparsity().is_diag():
        raise ValueError(f"condensing: the gap's block in {what} must be diagonal")
    return ca.diag(1 / ca.diag(block))


@dataclass(frozen=True, eq=False)
class Condensing:
    """The condensed QP of one layout, block size ``M``.

    Attributes
    ----------
    z_index : ndarray
        Index in w of every condensed variable (block-start states and inputs, stage by stage).
    rows : ndarray
        Row of the uncondensed QP of every condensed row (block-end gaps and stage constraints,
        in HPIPM's order: per stage its gap, then its own constraints).
    eliminated : ndarray
        Indices in w of the eliminated states (they must be unbounded).
    structure : StageStructure
        The condensed QP's stages (HPIPM's ``N``, ``nx``, ``nu``, ``ng``).
    h_sparsity, a_sparsity : casadi.Sparsity
        Patterns of the condensed Hessian (a dense block per stage) and constraint matrix.
    condense : casadi.Function
        ``(h, g, a, lba, uba, lbx, ubx) -> (h_c, g_c, a_c, lba_c, uba_c, lbx_c, ubx_c)``, uncondensed
        to condensed.
    expand : casadi.Function
        ``(h, g, a, lba, z, lam_a) -> (dw, lam_g)``: the uncondensed step and the multipliers of
        every uncondensed row from the condensed solution.
    """

    M: int
    z_index: np.ndarray
    rows: np.ndarray
    eliminated: np.ndarray
    structure: StageStructure
    h_sparsity: ca.Sparsity
    a_sparsity: ca.Sparsity
    condense: ca.Function
    expand: ca.Function


def condensing(lay: Layout, M: int, h_sp: ca.Sparsity, a_sp: ca.Sparsity) -> Condensing:
    """The condensing of the RTI's QP on ``lay`` into blocks of ``M`` intervals (module docstring).

    ``h_sp`` and ``a_sp`` are the uncondensed Hessian's and constraint matrix' patterns; the QP's
    gap rows must read A x̃_k + B v_k − x̃_{k+1} (HPIPM's sign, :func:`~wheelbot_cas.mpc.rti.gap_signs`).
    """
    if not 1 <= M <= lay.N:
        raise ValueError(f"condensing: block size must be within [1, N = {lay.N}], got {M}")
    blocks = blocks_of(lay.N, M)
    stage_cols = [np.r_[lay.x(k), lay.v(k), lay.s(k)] for k in range(lay.N)] + [np.r_[lay.x(lay.N), lay.s(lay.N)]]
    z_index = np.concatenate(
        [np.r_[lay.x(b[0]), np.concatenate([np.r_[lay.v(k), lay.s(k)] for k in b])] for b in blocks]
        + [stage_cols[lay.N]]
    ).astype(int)
    rows = np.concatenate(
        [np.r_[lay.gap(b[-1]), np.concatenate([lay.path(k) for k in b])] for b in blocks] + [lay.path(lay.N)]
    ).astype(int)
    eliminated = np.concatenate([lay.x(k) for b in blocks for k in b[1:]] or [np.zeros(0)]).astype(int)
    nu = tuple(len(b) * (2 + lay.ns) for b in blocks) + (lay.ns,)
    ng = tuple(sum(len(lay.path(k)) for k in b) for b in blocks) + (len(lay.path(lay.N)),)
    structure = StageStructure(N=len(blocks), nx=(5,) * (len(blocks) + 1), nu=nu, ng=ng, equality=())

    n_g = a_sp.size1()
    sizes = {"h": h_sp.nnz(), "g": lay.n_w, "a": a_sp.nnz(), "lba": n_g, "uba": n_g, "lbx": lay.n_w, "ubx": lay.n_w}
    sym = {n: ca.SX.sym(n, size) for n, size in sizes.items()}
    H, A = ca.SX(h_sp, sym["h"]), ca.SX(a_sp, sym["a"])
    nz = z_index.size
    pos = {int(c): i for i, c in enumerate(z_index)}
    T = [None] * lay.n_w  # row i of T (1 × nz)
    t = [ca.SX(0)] * lay.n_w
    for c, i in pos.items():
        T[c] = ca.SX(ca.DM.eye(nz)[i, :])
    for b in blocks:
        for k in b[:-1]:
            r, nxt = lay.gap(k).tolist(), lay.x(k + 1).tolist()
            cols = np.r_[lay.x(k), lay.v(k), lay.s(k)].tolist()
            inv = _diagonal_inverse(A[r, nxt], f"gap {k}")
            Ak = A[r, cols]
            Tk = ca.vertcat(*[T[c] for c in cols])
            tk = ca.vertcat(*[t[c] for c in cols])
            Tn = -ca.mtimes(inv, ca.mtimes(Ak, Tk))
            tn = -ca.mtimes(inv, ca.mtimes(Ak, tk) - sym["lba"][r])
            for j, c in enumerate(nxt):
                T[c], t[c] = Tn[j, :], tn[j]
    Tm, tv = ca.vertcat(*T), ca.vertcat(*t)
    h_c_sp = ca.diagcat(*[ca.Sparsity.dense(5 + n, 5 + n) for n in nu])
    Hc = ca.project(ca.mtimes([Tm.T, H, Tm]), h_c_sp)
    gc = ca.mtimes(Tm.T, ca.mtimes(H, tv) + sym["g"])
    Ar = A[rows.tolist(), :]
    Ac = ca.mtimes(Ar, Tm)
    off = ca.mtimes(Ar, tv)
    a_c_sp = Ac.sparsity()
    condense = ca.Function(
        "rti_condense",
        [sym[n] for n in QP_NAMES],
        [
            _nonzeros(Hc),
            gc,
            _nonzeros(Ac),
            sym["lba"][rows.tolist()] - off,
            sym["uba"][rows.tolist()] - off,
            sym["lbx"][z_index.tolist()],
            sym["ubx"][z_index.tolist()],
        ],
        list(QP_NAMES),
        [f"{n}_c" for n in QP_NAMES],
    )

    z, lam_c = ca.SX.sym("z", nz), ca.SX.sym("lam_a", rows.size)
    dw = ca.mtimes(Tm, z) + tv
    r_full = ca.mtimes(H, dw) + sym["g"]
    lam = [ca.SX(0)] * n_g
    for i, row in enumerate(rows):
        lam[row] = lam_c[i]
    for b in blocks:  # stationarity in the eliminated states x̃_k, k = b[-1] … b[1]: the gap k−1's multipliers
        for k in reversed(b[1:]):
            col = lay.x(k).tolist()
            known = np.r_[lay.gap(k), lay.path(k)].tolist()
            rhs = r_full[col] + ca.mtimes(A[known, col].T, ca.vertcat(*[lam[i] for i in known]))
            sol = -ca.mtimes(_diagonal_inverse(A[lay.gap(k - 1).tolist(), col].T, f"gap {k - 1}"), rhs)
            for j, row in enumerate(lay.gap(k - 1)):
                lam[row] = sol[j]
    expand = ca.Function(
        "rti_expand",
        [sym["h"], sym["g"], sym["a"], sym["lba"], z, lam_c],
        [dw, ca.vertcat(*lam)],
        ["h", "g", "a", "lba", "z", "lam_a"],
        ["dw", "lam_g"],
    )
    return Condensing(M, z_index, rows, eliminated, structure, h_c_sp, a_c_sp, condense, expand)
