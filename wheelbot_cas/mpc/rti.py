"""Real-time iteration (RTI) of the MPC: one SQP iteration per update, split in two phases.

The OCP is the NLP of :func:`wheelbot_cas.mpc.ocp.build_ocp` (the same graph IPOPT and fatrop
solve). Around a linearisation point w̄ (the previous plan shifted by one interval) and its
shifted constraint multipliers λ̄, one SQP step solves the QP in Δw::

    min ½ Δwᵀ H̃ Δw + ∇f(w̄)ᵀ Δw
    s.t. lbg − g(w̄) ≤ J_g(w̄) Δw ≤ ubg − g(w̄),   lbw − w̄ ≤ Δw ≤ ubw − w̄,

with H̃ the exact Hessian of the Lagrangian f + λ̄ᵀg, made positive definite stage by stage
(:func:`modified_cholesky`: the Gill–Murray modified Cholesky of each stage's diagonal block,
inside the compiled graph, so it costs no Python), and the new plan w̄ + Δw with the QP's
multipliers. With ``[mpc] convexify = "reduced"`` the stage blocks stay exact and the condensed
QP's Hessian is made positive definite along its Riccati recursion instead
(:func:`project_reduced_hessian`); with ``rti_iterations > 1`` the preparation then solves its QP
at the predicted state and prepares again where that projection had to raise a pivot
(:meth:`~wheelbot_cas.mpc.controller.MPCController._rti_prepare`; the feedback stays one QP). With
``[mpc] linearisation = "residual"`` the next linearisation point is the shifted plan (its appended
stage's multipliers made stationary) or the unshifted one, whichever has the smaller KKT residual of
the next OCP (:func:`candidate_function`): at rest after arrival, where the plan postpones its motion
to the horizon's end, the unshifted plan is the next solution (preparation only); ``"spliced"`` compares the
shifted plan with the unshifted one spliced at its slowest node instead (head shifted on, tail kept at the
horizon's end: :func:`~wheelbot_cas.mpc.ocp.splice_indices`) and takes a splice that the residual prefers only
where its QP step is the shorter one (two trial QPs in that preparation:
:meth:`~wheelbot_cas.mpc.controller.MPCController._splice_step_shorter`). With ``[mpc]
saddle_escape`` > 0 (the default 1) a QP prepared at a straight plan against an active obstacle constraint — the
head-on stop, a saddle that the stage-wise convexification turns into a minimum of every QP — gets a linear cost
on the turning inputs towards a side chosen by a geometric rule (:meth:`RTI.saddle_tilt`), so the RTI turns by
an amount of its own instead of amplifying round-off asymmetry (which it does not, from a stage-convexified QP).
The QP goes to HPIPM (``ca.conic(..., "hpipm")``, a structure-exploiting interior point method
bundled with CasADi), condensed into blocks of consecutive intervals
(:mod:`wheelbot_cas.mpc.condensing`: fewer, larger stages for HPIPM's Riccati recursion).

* **Preparation** (:meth:`RTI.prepare`, before the new state is known): one call of one
  Function of the graph evaluates the Hessian, its regularisation, the gradient, the
  constraint Jacobian and every bound of the QP, at the *predicted* state (the shifted plan's
  first node), and condenses it, straight into the QP's input arrays.
* **Feedback** (:meth:`RTI.feedback`, with the measured state): only the bounds of the initial
  state depend on it (x̃₀ = (q(t), v_prev) is linear, posed as bounds of Δx̃₀), so the feedback
  writes those three numbers, solves the QP and reads the first input off the condensed solution —
  the latency a robot sees. The expansion to every stage's step and multiplier follows.

The first linearisation point comes from one cold IPOPT solve; it need not converge (as acados'
RTI starts from a guess): a failed cold solve's last iterate — or the state held over the horizon
when it has none — is linearised at instead (:class:`~wheelbot_cas.mpc.controller.MPCController`).
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from wheelbot_cas.build import compiler as cbuild
from wheelbot_cas.config.mpc_settings import CONVEXIFY, LINEARISATION, PIVOTS, QP_INTERFACE
from wheelbot_cas.config.mpc_solvers import StageStructure
from wheelbot_cas.mpc.blockwise import blockwise, candidate_owners, expansion_owners, preparation_owners
from wheelbot_cas.mpc.condensing import QP_NAMES, Condensing, condensing
from wheelbot_cas.mpc.generated import compile_generated
from wheelbot_cas.mpc.hpipm_direct import STATUS as HPIPM_STATUS
from wheelbot_cas.mpc.hpipm_direct import DirectHPIPM, DirectOptions
from wheelbot_cas.mpc.hpipm_direct import library as hpipm_library
from wheelbot_cas.mpc.ocp import OCP, Layout, as_slice, param_layout, param_offsets

#: Smallest pivot of the modified Cholesky (the smallest curvature the QP sees in a direction
#: the exact Hessian has none, e.g. the heading in the terminal stage).
REGULARISATION = 1e-6
#: Compiler flags of the RTI's preparation Function (as for the NLP functions: ``-O1``).
RTI_FLAGS = ("-O1", "-ffp-contract=off")  # no FMA contraction: the rounding of the VM


def _modified_ldl(H: ca.SX, delta: float, reflect: bool = True) -> tuple[list[list], list, list]:
    """The factors (L as nested lists, the pivots d) of :func:`modified_cholesky`, and the pivots
    before their modification (d − c is how much each was raised; 0 where H needed none).

    ``reflect``: a negative pivot c becomes |c| (Gill–Murray); otherwise it is clipped (to the
    larger of ``delta`` and the bound θ²/β² that keeps L bounded).
    """
    n = H.size1()
    gamma = ca.mmax(ca.fabs(ca.diag(H)))
    xi = ca.mmax(ca.fabs(H - ca.diag(ca.diag(H)))) if n > 1 else ca.SX(0)
    beta2 = ca.fmax(ca.fmax(gamma, xi / np.sqrt(max(n * n - 1, 1))), 1e-12)
    C = [[H[i, j] for j in range(n)] for i in range(n)]
    L = [[ca.SX(0) for _ in range(n)] for _ in range(n)]
    d = [None] * n
    c = [None] * n
    for j in range(n):
        c[j] = cjj = H[j, j] - sum((L[j][k] ** 2 * d[k] for k in range(j)), ca.SX(0))
        for i in range(j + 1, n):
            C[i][j] = H[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))
        theta = ca.mmax(ca.vertcat(*[ca.fabs(C[i][j]) for i in range(j + 1, n)])) if j + 1 < n else ca.SX(0)
        d[j] = ca.fmax(ca.fmax(ca.fabs(cjj) if reflect else cjj, theta**2 / beta2), delta)
        L[j][j] = ca.SX(1)
        for i in range(j + 1, n):
            L[i][j] = C[i][j] / d[j]
    return L, d, c


def _ldl_product(L: list[list], d: list, rows: range) -> ca.SX:
    """L D Lᵀ restricted to ``rows`` (and the same columns) of the factors of :func:`_modified_ldl`."""
    n = len(rows)
    Lm = ca.SX(n, len(d))
    for a, i in enumerate(rows):
        for j in range(i + 1):
            if not (isinstance(L[i][j], ca.SX) and L[i][j].is_zero()):
                Lm[a, j] = L[i][j]
    return ca.mtimes([Lm, ca.diag(ca.vertcat(*d)), Lm.T])


def modified_cholesky(H: ca.SX, delta: float = REGULARISATION, reflect: bool = True) -> ca.SX:
    """Positive definite L·D·Lᵀ ≈ H (Gill–Murray–Wright modified Cholesky), as an expression.

    H itself (up to round-off) when H is positive definite enough; otherwise the diagonal is
    raised just as much as keeps every pivot ≥ ``delta`` and the factor bounded (β, as in
    Gill, Murray & Wright, *Practical Optimization*, 4.4.2.2). Only ``fmax``/``fabs``: no branch,
    so it compiles into the preparation Function. ``reflect`` (``[mpc] pivots = "reflect"``): a negative pivot c
    becomes |c| (Gill–Murray); otherwise (``"clip"``) it is raised only to max(θ²/β², ``delta``).
    """
    L, d, _ = _modified_ldl(H, delta, reflect)
    return ca.densify(_ldl_product(L, d, range(H.size1())))


def project_reduced_hessian(
    H: ca.SX, A: ca.SX, structure: StageStructure, delta: float = REGULARISATION, reflect: bool = True
) -> tuple[ca.SX, ca.SX]:
    """The QP Hessian ``H`` (stage-block diagonal) made positive definite on the dynamics, stage by stage.

    Returns the modified Hessian and the largest raise of a pivot (0 where the reduced Hessian was
    positive definite enough: no pivot below ``delta`` and none raised by the bound on L).

    The projection of the reduced Hessian (as acados' ``PROJECT_REDUC_HESS``), with the modified
    Cholesky in place of an eigenvalue clip: backwards over the stages of ``structure``
    (HPIPM's; the gap of stage j is the row block A x_j + B u_j − x_{j+1} at the start of its rows
    in ``A``), stage j's block plus the cost-to-go of the stages after it,
    M_j = H_j + F_jᵀ P_{j+1} F_j (x_{j+1} = F_j (x_j, u_j) + c_j), is factored by
    :func:`_modified_ldl` in the order (u_j, x_j); its modification M̃_j − M_j is added to H_j,
    and P_j is the Schur complement of M̃_j onto x_j (L_xx D_x L_xxᵀ, positive definite).
    Where every M_j is positive definite enough the Hessian is left exact (up to round-off), so
    unlike a per-stage modification (:func:`modified_cholesky` of each H_j) the negative
    curvature of one stage that the stages after it compensate stays in the QP; and the QP
    (x_0 fixed) is strictly convex in the inputs: every pivot of its Riccati recursion is ≥ ``delta``.
    """
    nx, nu, ng = structure.nx, structure.nu, structure.ng
    n_st = structure.N + 1
    z_off = np.cumsum([0, *(nx[j] + nu[j] for j in range(n_st))])
    r_off = np.cumsum([0, *((nx[j + 1] if j < structure.N else 0) + ng[j] for j in range(n_st))])
    blocks: list = [None] * n_st
    raised: list = []
    P = None
    for j in reversed(range(n_st)):
        idx = list(range(int(z_off[j]), int(z_off[j + 1])))
        Hj = ca.densify(H[idx, idx])
        Mj = Hj
        if j < structure.N:
            gap = list(range(int(r_off[j]), int(r_off[j]) + nx[j + 1]))
            nxt = list(range(int(z_off[j + 1]), int(z_off[j + 1]) + nx[j + 1]))
            D = A[gap, nxt]
            if not D.sparsity().is_diag():
                raise ValueError(f"reduced Hessian projection: the gap of stage {j} must be diagonal in x_{j + 1}")
            F = -ca.mtimes(ca.diag(1 / ca.diag(D)), ca.densify(A[gap, idx]))
            Mj = Mj + ca.mtimes([F.T, P, F])
        n_x, n = nx[j], len(idx)
        perm = [*range(n_x, n), *range(n_x)]  # (u, x): the Schur complement onto x is the factor's last block
        Mp = Mj[perm, perm]
        L, d, c = _modified_ldl(Mp, delta, reflect)
        raised.append(ca.mmax(ca.vertcat(*d) - ca.vertcat(*c)))
        Ep = _ldl_product(L, d, range(n)) - Mp
        inv = np.argsort(perm).tolist()
        blocks[j] = Hj + Ep[inv, inv]
        n_u = n - n_x
        P = _ldl_product([row[n_u:] for row in L[n_u:]], d[n_u:], range(n_x))
    return ca.diagcat(*blocks), ca.mmax(ca.vertcat(*raised))


def stage_blocks(lay: Layout) -> list[np.ndarray]:
    """Indices of w per stage block of the Hessian (x̃_k, v_k, s_k; the last: x̃_N, s_N)."""
    return [np.arange(k * lay.stage, min((k + 1) * lay.stage, lay.n_w)) for k in range(lay.N + 1)]


def hessian_sparsity(lay: Layout) -> ca.Sparsity:
    """The QP Hessian's pattern: a dense block per stage (block diagonal)."""
    return ca.diagcat(*[ca.Sparsity.dense(len(b), len(b)) for b in stage_blocks(lay)])


def gap_signs(lay: Layout) -> np.ndarray:
    """±1 per constraint row: the QP's rows are ``sign·g``, the gaps negated.

    HPIPM's CasADi interface reads a gap as A x_k + B u_k − x_{k+1} (the −I block); the NLP's
    gap is x̃_{k+1} − RK4(…). Passed as they are, its steps were off by 1e-2 at a converged
    IPOPT point (0 to 1e-5 once negated, as with DAQP).
    """
    sign = np.ones(lay.n_g)
    for k in range(lay.N):
        sign[lay.gap(k)] = -1.0
    return sign


#: A reduced-Hessian pivot raised by more than this (:func:`project_reduced_hessian`) marks the
#: linearisation point as not near a local minimum: the update iterates again (``[mpc]
#: rti_iterations``). 100× the pivot floor, so the floor itself (the terminal heading, which no cost
#: curves) does not count.
NONCONVEX = 100 * REGULARISATION

#: ``[mpc] saddle_escape``: a plan counts as straight when every planned |ω_k| is below this fraction of
#: ω_max (on the compare suite the trigger acted on one update of each head-on run, where the plan first met the
#: obstacle straight; a plan that passes an obstacle turns by more).
STRAIGHT = 1e-3
#: ... and an obstacle constraint counts as active in the plan when one of its multipliers exceeds this.
ACTIVE = 1e-6
#: ... and the obstacle counts as straight ahead (on the line from the predicted position to the target)
#: when the sine of the angle between the two directions is at most this (1e-9 m off the line at 5 m: 2e-10).
AHEAD = 1e-6


def preparation_function(ocp: OCP, convexify: str = "stage", pivots: str = "reflect") -> ca.Function:
    """``(w, p, lam_g, lbw, ubw) -> (h, g, a, lba, uba, lbx, ubx)``: the RTI's QP at w (SX, expanded).

    ``h`` holds the nonzeros of :func:`hessian_sparsity` (each stage's block of the Lagrangian's
    Hessian, modified by :func:`modified_cholesky` when ``convexify`` is ``"stage"``, exact when it is
    ``"reduced"``: :func:`condensed_preparation` projects it then; ``pivots``: its negative pivots reflected or
    clipped), ``g`` = ∇f(w), ``a`` = J(w) of the rows
    ``sign·g`` (:func:`gap_signs`; ``lam_g`` are their multipliers), and the bounds are those of
    the step Δw.
    """
    lay = ocp.layout
    sign = gap_signs(lay)
    if not np.all(ocp.lbg[sign < 0] == ocp.ubg[sign < 0]):
        raise ValueError("the gap rows of the OCP must be equalities")
    nlp = ca.Function("nlp", [ocp.nlp["x"], ocp.nlp["p"]], [ocp.nlp["f"], ocp.nlp["g"]]).expand()
    w, p = ca.SX.sym("w", lay.n_w), ca.SX.sym("p", nlp.size1_in(1))
    lam, lbw, ubw = ca.SX.sym("lam_g", lay.n_g), ca.SX.sym("lbw", lay.n_w), ca.SX.sym("ubw", lay.n_w)
    f, g = nlp(w, p)
    g = g * ca.DM(sign)
    lbg, ubg = sign * ocp.lbg, sign * ocp.ubg  # equal on the negated rows
    lagrangian = f + ca.dot(lam, g)
    blocks, reflect = [], pivots == "reflect"
    for idx in stage_blocks(lay):
        wk = w[idx.tolist()]
        Hk = ca.hessian(lagrangian, wk)[0]
        Hk = ca.densify(Hk)
        blocks.append(ca.vec(modified_cholesky(Hk, reflect=reflect) if convexify == "stage" else Hk))
    a = ca.jacobian(g, w)
    # x̃₀ = (q0, v_prev) as bounds of stage 0 (HPIPM's own way of fixing the initial state; as
    # general rows the QP steps missed it by up to 1e-2): those rows are left free in the QP.
    lba, uba = lbg - g, ubg - g
    free = lay.path(0).tolist()
    lba[free], uba[free] = -np.inf, np.inf
    at, sizes = param_offsets(lay.m), param_layout(lay.m)
    q0 = p[at["q0"] : at["q0"] + sizes["q0"]]
    v_prev = p[at["v_prev"] : at["v_prev"] + sizes["v_prev"]]
    lbx, ubx = lbw - w, ubw - w
    x0 = lay.x(0).tolist()
    lbx[x0] = ca.vertcat(q0, v_prev) - w[x0]
    ubx[x0] = ca.vertcat(q0, v_prev) - w[x0]
    out = [ca.vertcat(*blocks), ca.gradient(f, w), a.nonzeros(), lba, uba, lbx, ubx]
    a_sp = a.sparsity()
    fn = ca.Function(
        "rti_prep",
        [w, p, lam, lbw, ubw],
        [ca.vertcat(*o) if isinstance(o, list) else o for o in out],
        ["w", "p", "lam_g", "lbw", "ubw"],
        ["h", "g", "a", "lba", "uba", "lbx", "ubx"],
    )
    fn.a_sparsity = a_sp  # the Jacobian's pattern, for the QP solver
    return fn


def candidate_function(ocp: OCP, per_stage: bool = False) -> ca.Function:
    """``(w, p, lam_g, lbw, ubw, tail) -> (lam_tail, residual)``: a linearisation point's KKT residual (SX, expanded).

    ``lam_g`` are the NLP's constraint multipliers (its signs, not the QP's). With ``tail`` = 1 the
    multipliers of the last gap (x̃_N − RK4(q_{N−1}, v_{N−1})) are first replaced by the ones that
    make the last stage stationary, ∂L/∂x̃_N = 0 (the costate at the horizon's end from the terminal
    cost's gradient at x̃_N and the obstacle rows' multipliers at q_N): a shifted plan's appended
    stage has only the multipliers of the stage before it repeated, off by the terminal cost's
    gradient change. ``residual`` = max(‖w − Π_[lbw, ubw](w − ∇_w L)‖∞, ‖violation of lbg ≤ g ≤ ubg‖∞)
    with the returned multipliers (projected stationarity: no bound multipliers needed) — the
    measure :class:`~wheelbot_cas.mpc.controller.MPCController` compares candidates by
    (``[mpc] linearisation = "residual"``). It is the largest of N + 1 stage parts (stage k's variables and
    rows: gap k and the constraints at node k); with ``per_stage`` the Function returns those parts
    (``residual_parts``) instead, for :func:`blockwise_candidate` (max is exact: the same number either way).
    """
    lay = ocp.layout
    nlp = ca.Function("nlp", [ocp.nlp["x"], ocp.nlp["p"]], [ocp.nlp["f"], ocp.nlp["g"]]).expand()
    w, p = ca.SX.sym("w", lay.n_w), ca.SX.sym("p", nlp.size1_in(1))
    lam, lbw, ubw = ca.SX.sym("lam_g", lay.n_g), ca.SX.sym("lbw", lay.n_w), ca.SX.sym("ubw", lay.n_w)
    tail = ca.SX.sym("tail")
    f, g = nlp(w, p)
    grad_f, jac_g = ca.gradient(f, w), ca.jacobian(g, w)
    grad_l = grad_f + ca.mtimes(jac_g.T, lam)
    last, x_n = lay.gap(lay.N - 1).tolist(), lay.x(lay.N).tolist()
    # ∂g_gap/∂x̃_N = I: the stationarity of x̃_N is linear in the last gap's multipliers with coefficient I
    fixed = ca.vertcat(*[lam[i] for i in range(lay.n_g)])
    for row, col in zip(last, x_n, strict=True):
        fixed[row] = lam[row] - tail * grad_l[col]
    grad_fixed = grad_f + ca.mtimes(jac_g.T, fixed)
    stationarity = ca.fabs(w - ca.fmin(ca.fmax(w - grad_fixed, lbw), ubw))
    violation = ca.fmax(ca.fmax(ca.DM(ocp.lbg) - g, g - ca.DM(ocp.ubg)), 0)
    parts = []
    for k, cols in enumerate(stage_blocks(lay)):
        rows = np.r_[lay.gap(k) if k < lay.N else [], lay.path(k)].astype(int).tolist()
        parts.append(ca.mmax(ca.vertcat(stationarity[cols.tolist()], violation[rows])))
    out = ca.vertcat(*parts) if per_stage else ca.mmax(ca.vertcat(*parts))
    return ca.Function(
        "rti_candidate",
        [w, p, lam, lbw, ubw, tail],
        [fixed, out],
        ["w", "p", "lam_g", "lbw", "ubw", "tail"],
        ["lam_tail", "residual_parts" if per_stage else "residual"],
    )


def blockwise_candidate(ocp: OCP) -> ca.Function:
    """:func:`candidate_function` (merged by :func:`merge_common`) computed stage by stage by
    :func:`~wheelbot_cas.mpc.blockwise.blockwise` (the stages of equal tape under one ``map``), its residual the
    largest stage part: the same inputs, outputs and numbers as the whole graph's (max and |·| exact; tested)."""
    parts = merge_common(candidate_function(ocp, per_stage=True))
    staged = blockwise(parts, candidate_owners(ocp.layout))
    x = [ca.MX.sym(parts.name_in(i), parts.sparsity_in(i)) for i in range(parts.n_in())]
    lam_tail, by_stage = staged.call(x)
    fn = ca.Function("rti_candidate", x, [lam_tail, ca.mmax(by_stage)], parts.name_in(), ["lam_tail", "residual"])
    fn.groups = staged.groups
    return fn


def candidate_pair(candidate: ca.Function) -> ca.Function:
    """``candidate`` (:func:`candidate_function`) mapped over two linearisation points in one call: ``w``,
    ``lam_g`` and ``tail`` get one column per point, ``p``, ``lbw`` and ``ubw`` are shared; ``lam_tail`` and
    ``residual`` come back with one column each.

    One call and one copy of the generated code, looped over the two (``Function.map``): 0.64× two calls of
    the single Function, where one Function with both points inlined takes 1.46× (measured, session 15: the
    inlined code is twice as long and runs slower per instruction; the same holds for the preparation).
    """
    shared = [n in ("p", "lbw", "ubw") for n in candidate.name_in()]
    return candidate.map(2, shared, [False] * candidate.n_out())


def motion_function(lay: Layout) -> ca.Function:
    """``(w) -> (motion)``: a plan's motion over each interval, motion_j = ‖x̃_{j+1} − x̃_j‖∞ for j = 0 … N − 1 (SX).

    ``linearisation = "spliced"`` splices the plan at its first node of least motion
    (:meth:`~wheelbot_cas.mpc.controller.MPCController._spliced`). The differences are correctly rounded, |·| and
    max exact and order-free, so the values (and the node) are the same in C, in the VM and in numpy, on every CPU;
    compiled with the preparation it costs one call instead of numpy's five array operations (≈ 10 µs).
    """
    w = ca.SX.sym("w", lay.n_w)
    nodes = [w[lay.x(k).tolist()] for k in range(lay.N + 1)]
    motion = [ca.mmax(ca.fabs(nodes[j + 1] - nodes[j])) for j in range(lay.N)]
    return ca.Function("rti_motion", [w], [ca.vertcat(*motion)], ["w"], ["motion"])


def merge_common(fn: ca.Function) -> ca.Function:
    """``fn`` (SX) with its common subexpressions merged (``ca.cse``), same inputs and outputs.

    The preparation's graph is built block by block (each stage's Hessian, the condensing's products),
    so equal subexpressions are built more than once: merged, the preparation Function has 0.82× the
    instructions (36 789 → 30 046 at N = 40, two obstacles; the candidate Function 0.84×; the expansion
    has none to merge) and the whole RTI update ≈ 0.93× the CPU time. Its values stay bit-identical on a
    closed loop's preparations (tested): cse only merges equal expressions, which can change a value only
    where one of them is not finite (e.g. t/t′ with t = t′ = 0 read as 1; the QP then fails either way).
    """
    ins = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    return ca.Function(fn.name(), ins, ca.cse(fn.call(ins)), fn.name_in(), fn.name_out())


def compile_functions(fns: list[ca.Function], name: str) -> list[ca.Function] | None:
    """``fns`` as CasADi-generated C in the build cache, loaded back (``None`` after a warning)."""
    lib = compile_generated(fns, name, RTI_FLAGS, "the RTI's preparation runs")
    return None if lib is None else [ca.external(fn.name(), str(lib)) for fn in fns]


def condensed_preparation(
    prep: ca.Function, cond: Condensing, convexify: str = "stage", pivots: str = "reflect"
) -> ca.Function:
    """``prep`` followed by the condensing: the condensed QP (named as the QP solver's inputs) and,
    for the expansion, the uncondensed ``h_full``, ``g_full``, ``a_full``, ``lba_full``.

    With ``convexify = "reduced"`` the condensed Hessian is :func:`project_reduced_hessian`'s. Its
    modification lives on the condensed variables only (block-start states and inputs), so the
    expansion's stationarity in the eliminated states holds with the uncondensed exact ``h_full``.
    """
    ins = [ca.SX.sym(prep.name_in(i), prep.sparsity_in(i)) for i in range(prep.n_in())]
    full = prep(*ins)
    condensed = list(cond.condense(*full))
    if convexify == "reduced":
        Hc, raised = project_reduced_hessian(
            ca.SX(cond.h_sparsity, condensed[0]),
            ca.SX(cond.a_sparsity, condensed[2]),
            cond.structure,
            reflect=pivots == "reflect",
        )
        condensed[0] = ca.vertcat(*ca.project(Hc, cond.h_sparsity).nonzeros())
    else:
        raised = ca.SX(0)
    return ca.Function(
        "rti_prep",
        ins,
        [*condensed, *full[:4], raised],
        prep.name_in(),
        [*QP_NAMES, *(f"{n}_full" for n in QP_NAMES[:4]), "raised"],
    )


class _Buffered:
    """A Function evaluated in place on numpy arrays (``Function.buffer``), some shared with others."""

    def __init__(self, fn: ca.Function, args: dict[str, np.ndarray], res: dict[str, np.ndarray]):
        self._fn = fn
        self.args = {fn.name_in(i): args.get(fn.name_in(i), np.zeros(fn.nnz_in(i))) for i in range(fn.n_in())}
        self.res = {fn.name_out(i): res.get(fn.name_out(i), np.zeros(fn.nnz_out(i))) for i in range(fn.n_out())}
        # the arrays' views, made once: a renewal binds them again (the QP's 16 per preparation)
        self._views = [memoryview(a) for a in self.args.values()], [memoryview(r) for r in self.res.values()]
        self.renew()

    def renew(self) -> None:
        """A fresh buffer (its own memory) on the same arrays."""
        self._buffer, self.eval = self._fn.buffer()
        args, res = self._views
        for i, view in enumerate(args):
            self._buffer.set_arg(i, view)
        for i, view in enumerate(res):
            self._buffer.set_res(i, view)

    def stats(self) -> dict:
        return self._buffer.stats()


#: :meth:`DirectHPIPM.solve`'s return codes as statuses (HPIPM's, and −1 of the bound check).
DIRECT_STATUS = {
    -1: "a bound undeclared to HPIPM became finite",
    **{k: f"hpipm {v}" for k, v in HPIPM_STATUS.items() if k},
    0: "Solve_Succeeded",
}


def direct_options(qp_options: dict) -> DirectOptions:
    """:class:`DirectOptions` of the ``ca.conic`` options of plugin ``hpipm`` (the solver record's):
    the same mode, iteration limit, the four residual tolerances and the replacement of infinite bounds."""
    own = dict(qp_options.get("hpipm", {}))
    known = {"mode", "iter_max", "res_g_max", "res_b_max", "res_d_max", "res_m_max", "warm_start"}
    unknown = sorted(set(own) - known)
    if unknown:
        raise ValueError(f'RTI qp_interface = "direct" does not pass the hpipm options {unknown}')
    return DirectOptions(**own, inf=float(qp_options.get("inf", 1e8)))


@dataclass
class RTIStep:
    """One feedback phase: the new plan (not yet shifted), its multipliers, status and timing."""

    w: np.ndarray
    lam_g: np.ndarray
    success: bool
    status: str
    iterations: int  # HPIPM's interior-point iterations
    time_feedback: float  # [s] from the state to the first input
    time_expand: float  # [s] after it: the uncondensed step and multipliers (before the next preparation)


class RTI:
    """The two phases of a real-time iteration on one OCP (module docstring).

    ``conic_options`` gives the ``ca.conic`` options of the QP solver for the condensed QP's stage
    structure (the solver record's); ``block`` intervals are merged into one QP stage
    (:mod:`wheelbot_cas.mpc.condensing`; at most N); ``codegen`` ``"c"`` compiles the preparation and
    expansion Functions (the VM after a warning when that fails). ``qp_interface = "direct"`` (``"auto"``: where
    its C builds, else ``"casadi"`` after a warning) solves the
    QP by :class:`~wheelbot_cas.mpc.hpipm_direct.DirectHPIPM` (plugin ``hpipm`` only; its structures made at
    the first preparation, from that QP's finite bounds) instead of the ``ca.conic`` Function, with
    ``eliminate_x0`` x̃₀ taken out of HPIPM's first stage (the conic ignores it: it fixes x̃₀ by bounds).
    The defaults are the ``[mpc]`` table's: ``"auto"``, x̃₀ eliminated. ``saddle_escape`` > 0 tilts a QP
    prepared at a straight plan against an obstacle straight ahead (:meth:`saddle_tilt`; 0: off). ``pivots``
    (``[mpc] pivots``): the modified Cholesky's negative pivots reflected (``"reflect"``) or clipped (``"clip"``).
    """

    def __init__(
        self,
        ocp: OCP,
        plugin: str,
        conic_options: Callable[[StageStructure], dict],
        codegen: str,
        block: int = 1,
        convexify: str = "stage",
        linearisation: str = "spliced",
        qp_interface: str = "auto",
        eliminate_x0: bool = True,
        saddle_escape: float = 0.0,
        pivots: str = "reflect",
    ):
        if convexify not in CONVEXIFY:
            raise ValueError(f"RTI convexify must be one of {CONVEXIFY}, got {convexify!r}")
        if pivots not in PIVOTS:
            raise ValueError(f"RTI pivots must be one of {PIVOTS}, got {pivots!r}")
        if linearisation not in LINEARISATION:
            raise ValueError(f"RTI linearisation must be one of {LINEARISATION}, got {linearisation!r}")
        if qp_interface not in QP_INTERFACE:
            raise ValueError(f"RTI qp_interface must be one of {QP_INTERFACE}, got {qp_interface!r}")
        if qp_interface == "direct" and plugin != "hpipm":
            raise ValueError(f'RTI qp_interface = "direct" calls HPIPM, not the QP solver {plugin!r}')
        lay = self.layout = ocp.layout
        self.convexify, self.linearisation, self.pivots = convexify, linearisation, pivots
        full = preparation_function(ocp, convexify, pivots)
        h_sp = hessian_sparsity(lay)
        self.condensing = cond = condensing(lay, min(block, lay.N), h_sp, full.a_sparsity)
        prep = merge_common(condensed_preparation(full, cond, convexify, pivots))
        if convexify == "stage":  # the reduced projection's recursion couples every block: one graph then
            prep = blockwise(prep, preparation_owners(lay, cond, prep, h_sp, full.a_sparsity))
        fns = [prep, blockwise(cond.expand, expansion_owners(lay, cond))]
        if linearisation != "shifted":  # only then: the shifted default compiles the library it had
            fns.append(candidate_pair(blockwise_candidate(ocp)))
            if linearisation == "spliced":
                fns.append(motion_function(lay))
        compiled = compile_functions(fns, "wb_mpc_rti_prep") if codegen == "c" else None
        self.functions = "vm" if compiled is None else "c"
        prep, expand, *extra = compiled or fns
        self._candidate = _Buffered(extra[0], {}, {}) if extra else None
        self._motion = _Buffered(extra[1], {}, {}) if len(extra) > 1 else None
        self.qp_options = qp_options = conic_options(cond.structure)
        self.qp = ca.conic("mpc_rti_qp", plugin, {"h": cond.h_sparsity, "a": cond.a_sparsity}, qp_options)
        self._direct: DirectHPIPM | None = None
        self._direct_options = None
        if qp_interface == "auto" and plugin != "hpipm":  # the direct call is HPIPM's
            qp_interface = "casadi"
        if qp_interface != "casadi":  # compiled (or found in the build cache) now, before any update
            try:
                hpipm_library()
            except (cbuild.CompilerNotFoundError, cbuild.CompileError) as err:
                if qp_interface == "direct":  # asked for: an error; "auto": the conic after a warning
                    if isinstance(err, cbuild.CompilerNotFoundError):  # its hint (the VM) is not this key's way out
                        said = str(err).split(";")[0]
                        raise RuntimeError(
                            f'[mpc] qp_interface = "direct" compiles its HPIPM call: {said}; install gcc or clang, '
                            'set CC, or use qp_interface = "casadi" (or "auto": the conic after a warning)'
                        ) from None
                    raise RuntimeError(f'[mpc] qp_interface = "direct": {err}; use qp_interface = "casadi"') from None
                warnings.warn(
                    f"mpc rti: {err}; the QP goes to HPIPM through ca.conic instead (the same QP and tolerances, "
                    'x̃₀ fixed by bounds, slower; set [mpc] qp_interface = "casadi" to silence this)',
                    RuntimeWarning,
                    stacklevel=2,
                )
                qp_interface = "casadi"
            else:
                qp_interface = "direct"
        #: the interface that runs ("auto" resolved)
        self.qp_interface = qp_interface
        if qp_interface == "direct":
            self._direct_options = dataclasses.replace(direct_options(qp_options), eliminate_x0=eliminate_x0)
        qp_in = {self.qp.name_in(i): np.zeros(self.qp.nnz_in(i)) for i in range(self.qp.n_in())}
        self.w_bar = np.zeros(lay.n_w)
        self.p = np.zeros(full.nnz_in(1))
        self.lam_bar = np.zeros(lay.n_g)
        self.lbw, self.ubw = np.zeros(lay.n_w), np.zeros(lay.n_w)
        full_qp = {f"{n}_full": np.zeros(full.nnz_out(i)) for i, n in enumerate(QP_NAMES[:4])}
        #: the last prepared uncondensed QP's h, g, a, lba (nonzeros of ``full_sparsity``), for checks
        self.full = {n: full_qp[f"{n}_full"] for n in QP_NAMES[:4]}
        self.full_sparsity = {"h": h_sp, "a": full.a_sparsity}
        #: the largest pivot raise of the last preparation's reduced-Hessian projection (0: convex there)
        self.raised = np.zeros(1)
        self._prep = _Buffered(
            prep,
            {"w": self.w_bar, "p": self.p, "lam_g": self.lam_bar, "lbw": self.lbw, "ubw": self.ubw},
            {**{k: qp_in[k] for k in QP_NAMES}, **full_qp, "raised": self.raised},
        )
        self._qp = _Buffered(self.qp, qp_in, {})
        self._expand = _Buffered(expand, {n: full_qp[f"{n}_full"] for n in QP_NAMES[:4]}, {})
        self.sign = gap_signs(lay)  # multipliers: QP rows = sign * NLP rows
        # where x̃_0's position and v_0 sit in the condensed variables (the block-0 start and first inputs),
        # as slices where contiguous (they are: the feedback then writes and reads views, no index arrays)
        z_pos = {int(c): i for i, c in enumerate(cond.z_index)}
        self._z_q0 = as_slice(np.array([z_pos[int(c)] for c in lay.q(0)]))
        self._z_v0 = as_slice(np.array([z_pos[int(c)] for c in lay.v(0)]))
        self._q0, self._v0 = as_slice(lay.q(0)), as_slice(lay.v(0))
        if not all(isinstance(s, slice) for s in (self._z_q0, self._z_v0, self._q0, self._v0)):
            raise ValueError("RTI: x̃₀'s position and v₀ must be contiguous in w and in the condensed variables")
        # the feedback's views, made once (the arrays stay: a QP buffer's renewal rebinds the same ones): x̃₀'s
        # position in the plan and in the QP's bounds, v₀ in the plan (≈ 0.7 µs of each feedback, measured)
        w, z0 = self.w_bar, self._z_q0
        self._fb_views = (w[self._q0], qp_in["lbx"][z0], qp_in["ubx"][z0], w[self._v0])
        if saddle_escape < 0 or not np.isfinite(saddle_escape):
            raise ValueError(f"RTI saddle_escape must be finite and >= 0, got {saddle_escape!r}")
        self.saddle_escape = float(saddle_escape)
        #: the side (+1 left, −1 right) the last preparation's QP was tilted to; 0: not tilted
        self.escaped = 0.0
        self._w_omega = np.array([lay.v(k)[1] for k in range(lay.N)])
        self._z_omega = np.array([z_pos[int(c)] for c in self._w_omega])
        self._obstacle_rows = np.array([[lay.path(k)[i] for k in range(1, lay.N + 1)] for i in range(lay.m)])
        self._w_xy = np.array([lay.q(k)[:2] for k in range(1, lay.N + 1)])  # the nodes of those rows
        self._p_at = param_offsets(lay.m)

    def candidate(
        self, w: np.ndarray, lam_g: np.ndarray, p: np.ndarray, lbw: np.ndarray, ubw: np.ndarray, *, tail: bool
    ) -> tuple[np.ndarray, float]:
        """The multipliers (NLP signs; the last gap's made stationary with ``tail``) and the KKT residual
        of the linearisation point ``w`` (:func:`candidate_function`); ``linearisation = "residual"`` or
        ``"spliced"`` only."""
        lam, residual, _ = self.candidates((w, lam_g, tail), (w, lam_g, False), p, lbw, ubw)
        return lam, residual

    def candidates(
        self,
        first: tuple[np.ndarray, np.ndarray, bool],
        second: tuple[np.ndarray, np.ndarray, bool],
        p: np.ndarray,
        lbw: np.ndarray,
        ubw: np.ndarray,
    ) -> tuple[np.ndarray, float, float]:
        """Two linearisation points (w, multipliers in the NLP's signs, ``tail``: see :meth:`candidate`) in one
        call (:func:`candidate_pair`): the first's multipliers as returned and both KKT residuals (the second's
        multipliers are its own where its ``tail`` is false)."""
        if self._candidate is None:
            raise RuntimeError('RTI.candidate needs linearisation = "residual" or "spliced"')
        c, n_w, n_g = self._candidate, self.layout.n_w, self.layout.n_g
        w, lam, tail = c.args["w"], c.args["lam_g"], c.args["tail"]
        for i, (w_i, lam_i, tail_i) in enumerate((first, second)):
            w[i * n_w : (i + 1) * n_w] = w_i
            lam[i * n_g : (i + 1) * n_g] = lam_i
            tail[i] = 1.0 if tail_i else 0.0
        c.args["p"][:] = p
        c.args["lbw"][:] = lbw
        c.args["ubw"][:] = ubw
        c.eval()
        r = c.res["residual"]
        return c.res["lam_tail"][:n_g].copy(), float(r[0]), float(r[1])

    def motion(self, w: np.ndarray) -> np.ndarray:
        """The plan ``w``'s motion over each interval (:func:`motion_function`; ``linearisation = "spliced"``
        only): a view of the result, valid until the next call."""
        if self._motion is None:
            raise RuntimeError('RTI.motion needs linearisation = "spliced"')
        self._motion.args["w"][:] = w
        self._motion.eval()
        return self._motion.res["motion"]

    def prepare(self, w_bar: np.ndarray, lam_g: np.ndarray, p: np.ndarray, lbw: np.ndarray, ubw: np.ndarray) -> float:
        """Linearise at ``w_bar`` with multipliers ``lam_g`` and parameters ``p``; returns its wall time [s]."""
        t0 = time.perf_counter()
        self.w_bar[:] = w_bar
        self.lam_bar[:] = lam_g
        self.p[:] = p
        self.lbw[:] = lbw
        self.ubw[:] = ubw
        if not np.all(np.isinf(lbw[self.condensing.eliminated]) & np.isinf(ubw[self.condensing.eliminated])):
            raise ValueError("RTI condensing: the eliminated states must be unbounded")
        self._prep.eval()
        self.escaped = self.saddle_tilt() if self.saddle_escape > 0 else 0.0
        if self.qp_interface == "direct":
            if self._direct is None:  # HPIPM's structures, once: the bounds finite on this first QP are declared
                c = self.condensing
                self._direct = DirectHPIPM(c.h_sparsity, c.a_sparsity, c.structure, self._qp.args, self._direct_options)
                self._direct.bind(self._qp.args)
            # everything but x̃₀'s bounds goes into HPIPM's QP now, before the state is known (the feedback then
            # only reads x̃₀ and solves: the same arithmetic as gathering it all there, ≈ 0.9× its instructions)
            self._direct.load()
            return time.perf_counter() - t0
        # A fresh buffer per QP: a reused buffer of CasADi 3.8.2's HPIPM conic (also as generated C)
        # returned its second solution on every later call, whatever the inputs (measured; ~25 µs).
        self._qp.renew()
        return time.perf_counter() - t0

    def saddle_side(self) -> float:
        """The side to turn to at the prepared linearisation point: +1 (left, ω > 0), −1 (right), 0 (no tilt).

        Not 0 only when the plan is straight (every |ω_k| < :data:`STRAIGHT`·ω_max) and an obstacle
        constraint is active in it (a multiplier above :data:`ACTIVE`) for an obstacle that lies *between* the
        predicted position and the target (its centre projects onto that segment's interior): the head-on stop
        in front of an obstacle, a KKT point where the turn has no first-order effect (u = 0) and the
        stage-wise convexification makes the saddle a minimum of every QP. An active obstacle beyond the target
        (the target inside its constraint circle, the robot resting on the circle's point nearest to it) or
        behind the robot is a minimum, not that saddle: a tilt there only turned the robot on the spot, again
        at every later rest (review, target (0, 0) inside the circle of an obstacle at (0.5, 0.5): 6 tilts,
        TV ω 8.8 rad/s; converged IPOPT 0.78). Nor is a plan that passes *beside* an obstacle: the obstacle must
        lie within 45° of the way to the target from the plan's node where its constraint pushes most (its
        largest multiplier; the push then more along that way than across it). A straight plan grazing an
        obstacle (its constraint active, or inactive by 1e-4 m with an interior-point multiplier above
        :data:`ACTIVE`) is the solution, and tilting it made the trigger fire again on every 4th update while the
        robot passed (review: 12 tilts, TV ω 100× converged IPOPT's); in a closed gap between two obstacles
        0.8 m either side of the line, it turned the robot in place.

        The side: away from those obstacles, seen from the predicted position towards the target — the sign
        of −Σᵢ λᵢ·sin φᵢ (λᵢ obstacle i's largest multiplier in the plan, φᵢ the angle from the target
        direction to obstacle i; > 0: the obstacles lie left, turn right); where that sum is at most
        :data:`AHEAD`·Σᵢ λᵢ in size (one obstacle straight ahead, or two placed symmetrically about the line,
        whose multipliers then differ by round-off only) always left — a documented rule, not a tie broken by
        the last bit of the multipliers (the ``argmax`` over them before the review was). Only correctly
        rounded operations (products, quotients, ``sqrt``, ``math.fsum`` in a fixed order):
        the same on every CPU.
        """
        if self.layout.m == 0:
            return 0.0
        p, at = self.p, self._p_at
        omega_max = float(p[at["omega_max"]])
        if float(np.max(np.abs(self.w_bar[self._w_omega]))) >= STRAIGHT * omega_max:
            return 0.0
        rows = np.abs(self.lam_bar[self._obstacle_rows])
        lam = np.max(rows, axis=1)
        active = [i for i in range(self.layout.m) if lam[i] > ACTIVE]
        if not active:
            return 0.0
        x, y = float(p[at["q0"]]), float(p[at["q0"] + 1])
        tx, ty = float(p[at["target"]]), float(p[at["target"] + 1])
        ax, ay = tx - x, ty - y
        norm_a = math.sqrt(ax * ax + ay * ay)
        weighted, total = [], []
        for i in active:
            ox, oy = float(p[at["obstacles"] + 2 * i]), float(p[at["obstacles"] + 2 * i + 1])
            bx, by = ox - x, oy - y
            if not 0 < ax * bx + ay * by < ax * ax + ay * ay:  # not between the robot and the target
                continue
            # head-on at the node where the constraint pushes most: the obstacle within 45° of that node's way to
            # the target (the push more along it than across it); a plan passing beside it is not the saddle
            k = int(np.argmax(rows[i]))
            nx, ny = (float(c) for c in self.w_bar[self._w_xy[k]])
            cx, cy = tx - nx, ty - ny
            dx, dy = ox - nx, oy - ny
            along = cx * dx + cy * dy
            if not abs(cx * dy - cy * dx) <= along:
                continue
            weighted.append(float(lam[i]) * ((ax * by - ay * bx) / (norm_a * math.sqrt(bx * bx + by * by))))
            total.append(float(lam[i]))  # λᵢ sin φᵢ above: > 0 where obstacle i lies left of the line
        if not total:
            return 0.0
        s = math.fsum(weighted)
        if abs(s) <= AHEAD * math.fsum(total):
            return 1.0
        return -1.0 if s > 0 else 1.0

    def saddle_tilt(self) -> float:
        """``[mpc] saddle_escape`` = ε: where :meth:`saddle_side` gives a side, the prepared QP's gradient of
        every input ω_k gets −side·ε/ω_max (the linear cost −side·ε·Σ ω_k/ω_max for this one QP), so its step
        turns to that side by an amount set by ε and the QP's curvature — not by the size of the asymmetry
        round-off or the geometry left (the escape the RTI otherwise lacks, README "Real-time iteration").
        Returns the side (0: the QP is unchanged)."""
        side = self.saddle_side()
        if side:
            self._qp.args["g"][self._z_omega] -= side * self.saddle_escape / float(self.p[self._p_at["omega_max"]])
        return side

    def feedback(self, q: np.ndarray) -> RTIStep:
        """Solve the prepared QP with the measured state ``q``; the new plan w̄ + Δw.

        The feedback time ends with the first input (w̄'s v_0 + its step, read from the condensed
        solution); the expansion to every stage's step and multiplier is timed apart.
        """
        t0 = time.perf_counter()
        w_q0, lbx_q0, ubx_q0, w_v0 = self._fb_views
        np.subtract(q, w_q0, out=lbx_q0)  # Δx̃₀'s position, fixed by its bounds
        ubx_q0[:] = lbx_q0
        direct = self._direct
        if direct is not None:
            code = direct.feedback()  # on the QP :meth:`prepare` loaded (everything but x̃₀'s bounds)
            z, lam_a = direct.z, direct.lam_a
        else:
            self._qp.eval()
            z, lam_a = self._qp.res["x"], self._qp.res["lam_a"]
        self.v0 = np.add(w_v0, z[self._z_v0])  # the input to send (w's v_0 after the expansion)
        elapsed = time.perf_counter() - t0
        t1 = time.perf_counter()
        ex = self._expand
        ex.args["z"][:] = z
        ex.args["lam_a"][:] = lam_a
        ex.eval()
        w = self.w_bar + ex.res["dw"]
        if direct is not None:
            finite = bool(np.all(np.isfinite(w)))
            success = code == 0 and finite
            iters = int(direct.stats[1])
            raw = DIRECT_STATUS.get(code, f"hpipm return code {code}")
        else:
            st = self._qp.stats()
            success = bool(st.get("success", False)) and bool(np.all(np.isfinite(w)))
            iters = int(st.get("iter_count", -1))
            raw = st.get("return_status", "unknown")
        status = "Solve_Succeeded" if success else (raw if isinstance(raw, str) else f"hpipm return code {raw}")
        return RTIStep(w, ex.res["lam_g"].copy(), success, status, iters, elapsed, time.perf_counter() - t1)
