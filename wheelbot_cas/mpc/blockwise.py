"""A Function of the RTI split into per-block Functions, the blocks with one tape evaluated by one ``map``.

The RTI's preparation (:func:`wheelbot_cas.mpc.rti.condensed_preparation`) is one SX graph of ≈ 30 000
instructions at N = 40: generated as C it is ≈ 530 KB of straight-line code, run once per update and
compiled in ≈ 13 s. Yet most of it is the same computation on other numbers: every condensing block but the first (whose
stage holds the initial-state rows) and the terminal stage builds its part of the QP by the same
operations. :func:`blockwise` finds that out from the graph itself — no assumption about the layout's
periodicity:

1. every output entry is given the block that owns it (:func:`preparation_owners`: the block of its stage,
   row or, for a Jacobian entry, column — so that each output's entries come block after block);
2. per block, the owned entries as an SX Function of exactly the input entries they read (sorted by their
   place in the inputs);
3. blocks whose Functions have the same tape (every instruction's operation, operands, result and
   constant's bits equal) are one Function evaluated by ``Function.map`` on a matrix of their inputs;
4. an MX Function gathers each group's inputs, calls it, and concatenates the groups' outputs (gathering
   them only where an output's owners do not come block after block).

Each output entry is computed by the very instructions that computed it in the original graph (the
block's sub-graph of it), on the same numbers: the values are bit-identical (tested on closed loops, in
the VM and compiled). At N = 40 in blocks of 5: three distinct tapes (first block, the seven others,
the terminal stage) of 3 759, 3 802 and 166 instructions, against 30 046 for the whole graph: a 152 KB
library compiled in 1.8 s. In the closed loop it is not measurably faster (docs/rti-history.md, session 16).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

import casadi as ca
import numpy as np

from wheelbot_cas.mpc.condensing import QP_NAMES, Condensing, blocks_of
from wheelbot_cas.mpc.ocp import Layout


def tape(fn: ca.Function) -> tuple:
    """``fn``'s algorithm (SX): per instruction its operation, operands, result and constant (its bits: −0.0 and
    0.0, or two NaNs, are told apart as the arithmetic would)."""
    return tuple(
        (
            fn.instruction_id(k),
            tuple(fn.instruction_input(k)),
            tuple(fn.instruction_output(k)),
            struct.pack("<d", fn.instruction_constant(k)),
        )
        for k in range(fn.n_instructions())
    )


def _stage_blocks(lay: Layout, cond: Condensing | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The block of each shooting stage (B: the terminal stage; without ``cond`` each stage its own), the
    stage of each entry of w and of each row."""
    blocks = blocks_of(lay.N, cond.M if cond is not None else 1)
    block_of_stage = np.array([j for j, b in enumerate(blocks) for _ in b] + [len(blocks)])
    stage_of_w = np.minimum(np.arange(lay.n_w) // lay.stage, lay.N)
    stage_of_row = np.empty(lay.n_g, int)
    for k in range(lay.N + 1):
        if k < lay.N:
            stage_of_row[lay.gap(k)] = k
        stage_of_row[lay.path(k)] = k
    return block_of_stage, stage_of_w, stage_of_row


def _rows(sp: ca.Sparsity) -> np.ndarray:
    """The row of each nonzero of ``sp`` (column-major, CasADi's nonzero order)."""
    return np.array(sp.get_triplet()[0], int)


def _cols(sp: ca.Sparsity) -> np.ndarray:
    """The column of each nonzero of ``sp`` (column-major: ascending)."""
    return np.array(sp.get_triplet()[1], int)


def _check(fn: ca.Function, owners: dict[str, np.ndarray], expected: list[str]) -> dict[str, np.ndarray]:
    if fn.name_out() != expected:
        raise ValueError(f"blockwise: the outputs of {fn.name()} must be {expected}, got {fn.name_out()}")
    for i, name in enumerate(expected):
        if owners[name].size != fn.nnz_out(i):
            raise ValueError(f"blockwise: {owners[name].size} owners for the {fn.nnz_out(i)} entries of {name!r}")
    return owners


def preparation_owners(
    lay: Layout, cond: Condensing, fn: ca.Function, h_full: ca.Sparsity, a_full: ca.Sparsity
) -> dict[str, np.ndarray]:
    """The block (0 … B − 1 of :func:`~wheelbot_cas.mpc.condensing.blocks_of`; B: the terminal stage) owning
    each output entry of the condensed preparation ``fn`` (:func:`~wheelbot_cas.mpc.rti.condensed_preparation`).

    A condensed variable, row or Hessian entry belongs to its QP stage, a constraint matrix entry to its column's;
    an uncondensed entry (``*_full``) to the block of its shooting stage (a variable's stage, a row's: gap k and the
    constraints at node k are stage k's; a Jacobian entry its column's), so that each output's entries come block
    after block (the blocks' outputs are then concatenated, not gathered);
    ``raised`` (one number for the whole QP) to the terminal stage. ``h_full``, ``a_full``: the uncondensed
    Hessian's and constraint matrix' patterns (whose nonzeros ``h_full`` and ``a_full`` are).
    """
    block_of_stage, stage_of_w, stage_of_row = _stage_blocks(lay, cond)
    z_block = block_of_stage[stage_of_w[cond.z_index]]
    row_block = block_of_stage[stage_of_row[cond.rows]]
    sizes = [nx + nu for nx, nu in zip(cond.structure.nx, cond.structure.nu, strict=True)]
    owners = {
        "h": np.repeat(np.arange(len(sizes)), np.square(sizes)),
        "g": z_block,
        "a": z_block[_cols(cond.a_sparsity)],
        "lba": row_block,
        "uba": row_block,
        "lbx": z_block,
        "ubx": z_block,
        "h_full": block_of_stage[stage_of_w[_rows(h_full)]],
        "g_full": block_of_stage[stage_of_w],
        "a_full": block_of_stage[stage_of_w[_cols(a_full)]],
        "lba_full": block_of_stage[stage_of_row],
        "raised": np.array([len(sizes) - 1]),
    }
    return _check(fn, owners, [*QP_NAMES, *(f"{n}_full" for n in QP_NAMES[:4]), "raised"])


def expansion_owners(lay: Layout, cond: Condensing) -> dict[str, np.ndarray]:
    """The block owning each output entry of the expansion :attr:`~wheelbot_cas.mpc.condensing.Condensing.expand`:
    a step entry its variable's, a multiplier its row's (as :func:`preparation_owners`)."""
    block_of_stage, stage_of_w, stage_of_row = _stage_blocks(lay, cond)
    owners = {"dw": block_of_stage[stage_of_w], "lam_g": block_of_stage[stage_of_row]}
    return _check(cond.expand, owners, ["dw", "lam_g"])


def candidate_owners(lay: Layout) -> dict[str, np.ndarray]:
    """The shooting stage (0 … N) owning each output entry of the per-stage candidate Function
    (:func:`~wheelbot_cas.mpc.rti.candidate_function` with ``per_stage``): a multiplier its row's stage, a
    residual part its own."""
    _, _, stage_of_row = _stage_blocks(lay, None)
    return {"lam_tail": stage_of_row, "residual_parts": np.arange(lay.N + 1)}


def blockwise(fn: ca.Function, owners: dict[str, Sequence[int]]) -> ca.Function:
    """``fn`` (SX) as an MX Function of per-block SX Functions, blocks of equal tape under one ``map`` (module
    docstring); same name, inputs and outputs, the same values bit for bit.

    ``owners[name][e]`` is the block of output ``name``'s entry e (any integers). The result's attribute
    ``groups`` lists each tape's blocks and its Function (mapped where it has more than one block). Raises
    ValueError where ``fn`` is not an SX Function (an MX one evaluated as SX need not give its numbers), calls
    other Functions (a call's tape does not say which Function it calls) or has free variables, where an output
    has no owner list or one of the wrong length or shape, or an input is not dense (an entry's place in the
    inputs is its index).
    """
    if not fn.is_a("SXFunction"):
        raise ValueError(f"blockwise: {fn.name()} must be an SX Function, not {fn.class_name()}")
    if any(fn.instruction_id(k) == ca.OP_CALL for k in range(fn.n_instructions())):
        raise ValueError(f"blockwise: {fn.name()} calls other Functions; expand them first")
    if fn.has_free():
        raise ValueError(f"blockwise: {fn.name()} has free variables {fn.get_free()}")
    dense = [fn.sparsity_in(i).is_dense() for i in range(fn.n_in())]
    if not all(dense):
        sparse = fn.name_in(dense.index(False))
        raise ValueError(f"blockwise: the inputs of {fn.name()} must be dense, {sparse!r} is not")
    x = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    outs = [ca.SX(o) for o in fn.call(x)]  # SX even without inputs (fn.call([]) evaluates numerically, as DM)
    flat = ca.vertcat(ca.SX(0, 1), *[ca.vec(v) for v in x])
    place = {str(flat[i]): i for i in range(flat.numel())}
    if len(place) != flat.numel():
        raise ValueError(f"blockwise: the input entries of {fn.name()} need distinct names, {fn.name_in()}")
    owner = []
    for i, name in enumerate(fn.name_out()):
        given = np.asarray(owners[name], int) if name in owners else None
        if given is None or given.shape != (fn.nnz_out(i),):
            raise ValueError(f"blockwise: output {name!r} of {fn.name()} needs one owner per entry ({fn.nnz_out(i)})")
        owner.append(given)
    labels = list(dict.fromkeys(np.concatenate([np.zeros(0, int), *owner]).tolist()))  # in order of first appearance
    parts = {}  # block -> (input places, its Function: one output per output of fn, its owned entries in order)
    for j, b in enumerate(labels):  # named by position (a label may be negative) and valid if fn's name ends in _
        owned = [ca.vertcat(*[outs[i].nz[e] for e in np.flatnonzero(owner[i] == b)]) for i in range(fn.n_out())]
        owned = [o if o.numel() else ca.SX(0, 1) for o in owned]
        reads = sorted(place[str(v)] for v in ca.symvar(ca.vertcat(*owned)))
        parts[b] = (np.array(reads, int), ca.Function(f"{fn.name().rstrip('_')}_b{j}", [flat[reads]], owned))
    groups: dict[tuple, list] = {}
    for b in labels:
        groups.setdefault(tape(parts[b][1]), []).append(b)
    X = [ca.MX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    flat_mx = ca.vertcat(ca.MX(0, 1), *[ca.vec(v) for v in X])
    pieces = [[] for _ in range(fn.n_out())]  # per output: each group's entries (its blocks' in member order)
    start = [{} for _ in range(fn.n_out())]  # per output: where each block's entries begin in the pieces
    at = [0] * fn.n_out()
    for members in groups.values():
        f = parts[members[0]][1]
        reads = np.concatenate([parts[b][0] for b in members])
        if len(members) == 1:
            ys = f.call([flat_mx[reads.tolist()]])
        else:
            ys = f.map(len(members)).call([ca.reshape(flat_mx[reads.tolist()], f.nnz_in(0), len(members))])
        for i, y in enumerate(ys):
            pieces[i].append(ca.vec(y))
            for c, b in enumerate(members):
                start[i][b] = at[i] + c * f.nnz_out(i)
            at[i] += f.nnz_out(i) * len(members)
    results = []
    for i in range(fn.n_out()):
        taken = dict.fromkeys(labels, 0)
        where = []
        for b in owner[i]:
            where.append(start[i][b] + taken[b])
            taken[b] += 1
        every = ca.vertcat(*pieces[i])
        if where != list(range(len(where))):  # the entries not in the pieces' order: gathered
            every = every[where]
        # densified: a call reading no input whose entries are all 0 comes back as a structural zero, which would
        # drop those entries from the output's sparsity (their value, the constant 0, is +0.0 either way)
        results.append(ca.MX(fn.sparsity_out(i), ca.densify(every)))
    out = ca.Function(fn.name(), X, results, fn.name_in(), fn.name_out())
    out.groups = [(members, parts[members[0]][1]) for members in groups.values()]  # for checks
    return out
