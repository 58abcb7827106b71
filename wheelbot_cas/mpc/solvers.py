"""The MPC's NLP solvers: a record of :data:`~wheelbot_cas.config.mpc_solvers.SOLVER_RECORDS`
instantiated on the OCP of :mod:`wheelbot_cas.mpc.ocp` as CasADi ``nlpsol`` Functions.

:func:`build_nlp` makes two solvers of one record on one NLP — a cold one (no multipliers) and
a warm-started one (the record's warm options) — with :data:`COMMON_OPTIONS`; with
``codegen = "c"`` both load one compiled library of the NLP functions
(:func:`compile_nlp_functions`). Nothing here names a solver: that is the record's business.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.config.mpc_settings import MPCSettings
from wheelbot_cas.config.mpc_solvers import SOLVER_RECORDS, SolverRecord
from wheelbot_cas.mpc.generated import compile_generated
from wheelbot_cas.mpc.ocp import OCP, Layout, build_ocp
from wheelbot_cas.mpc.rti import RTI

#: ``nlpsol`` options of every solver: the NLP expanded to SX, no printing, per-function
#: timings in ``stats()``, a failed solve reported in the stats (not raised).
COMMON_OPTIONS = {"expand": True, "print_time": False, "record_time": True, "error_on_fail": False}
#: Optimisation flag of the compiled NLP functions (``codegen``): ``-O1`` gave the run time of
#: ``-O2`` for half its compile time (README, "MPC"). ``-ffp-contract=off``: no fused multiply-add
#: (gcc contracts by default where the target has FMA, e.g. aarch64), so the compiled functions
#: round as the CasADi VM does and the C and VM solves stay bit-identical (tested).
CODEGEN_FLAGS = ("-O1", "-ffp-contract=off")


@dataclass
class NLP:
    """The solvers of one OCP, with what the controller needs to call them."""

    solver: ca.Function  # cold start (no multipliers)
    warm_solver: ca.Function  # warm start from a shifted plan and its multipliers
    layout: Layout
    lbg: np.ndarray
    ubg: np.ndarray
    settings: MPCSettings
    functions: str  # where the NLP's functions run: "c" (compiled library) or "vm"
    record: SolverRecord
    rti: RTI | None = None  # kind "rti": the real-time iteration; solver/warm_solver then are IPOPT's (cold start)


def compile_nlp_functions(solver: ca.Function, name: str) -> str | None:
    """The NLP functions ``solver`` evaluates, as CasADi-generated C compiled into the build cache.

    The oracle ``nlp`` and the functions the solver derived from it (``nlp_f``, ``nlp_g``,
    their derivatives, ``nlp_hess_l``) are generated
    from the solver's own (expanded) graph and compiled by
    :func:`wheelbot_cas.build.compiler.build_shared` with :data:`CODEGEN_FLAGS`; the cache
    key hashes the source and the flags, so an unchanged NLP is compiled once.

    Returns
    -------
    str or None
        Path of the shared library to pass to ``nlpsol``; ``None``, after a
        :class:`RuntimeWarning` saying why, when there is no compiler or the build fails
        (the caller then keeps the CasADi virtual machine: same operations, same results).
    """
    # the oracle and what the solver derived from it: what Function.generate_dependencies writes
    functions = [solver.oracle(), *(solver.get_function(f) for f in solver.get_function())]
    lib = compile_generated(functions, name, CODEGEN_FLAGS, "the NLP functions run")
    return None if lib is None else str(lib)


def make_solvers(record: SolverRecord, ocp: OCP, settings: MPCSettings) -> tuple[ca.Function, ca.Function, str]:
    """Cold and warm ``nlpsol`` of ``record`` on ``ocp``, and where their functions run (``c`` or ``vm``).

    With ``settings.codegen == "c"`` both solvers load one compiled library of the NLP
    functions (:func:`compile_nlp_functions`; the VM when that fails, with a warning).
    """
    structure = ocp.structure
    cold_opts = {**COMMON_OPTIONS, **record.options(settings, structure, warm=False)}
    warm_opts = {**COMMON_OPTIONS, **record.options(settings, structure, warm=True)}
    name, plugin = f"mpc_{record.name}", record.plugin
    cold = ca.nlpsol(name, plugin, ocp.nlp, cold_opts)
    lib = compile_nlp_functions(cold, f"wb_{name}_nlp") if settings.codegen == "c" else None
    if lib is None:
        return cold, ca.nlpsol(f"{name}_warm", plugin, ocp.nlp, warm_opts), "vm"
    unexpanded = [{k: v for k, v in o.items() if k != "expand"} for o in (cold_opts, warm_opts)]
    return (
        ca.nlpsol(name, plugin, lib, unexpanded[0]),
        ca.nlpsol(f"{name}_warm", plugin, lib, unexpanded[1]),
        "c",
    )


@cache
def build_nlp(settings: MPCSettings, n: int, m: int) -> NLP:
    """The OCP (:func:`~wheelbot_cas.mpc.ocp.build_ocp`) with the solvers of ``settings.solver``.

    ``n`` is the switch order of (19) (the ``blf`` terminal), ``m`` the number of obstacles.
    """
    record = SOLVER_RECORDS[settings.solver]
    ocp = build_ocp(settings, n, m)
    if record.kind == "rti":  # IPOPT for the cold solves (the same NLP and compiled library as solver "ipopt")
        solver, warm, _ = make_solvers(SOLVER_RECORDS["ipopt"], ocp, settings)
        rti = RTI(
            ocp,
            record.plugin,
            lambda structure: record.options(settings, structure, warm=False),
            settings.codegen,
            settings.condensing,
            settings.convexify,
            settings.linearisation,
            settings.qp_interface,
            settings.qp_eliminate_x0,
            settings.saddle_escape,
            settings.pivots,
        )
        return NLP(solver, warm, ocp.layout, ocp.lbg, ocp.ubg, settings, rti.functions, record, rti)
    solver, warm, functions = make_solvers(record, ocp, settings)
    return NLP(solver, warm, ocp.layout, ocp.lbg, ocp.ubg, settings, functions, record)
