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
"""

from __future__ import annotations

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
            table="\n".join(f"    {f.name()}," for f in avo),
            sz_arg=max(f.sz_arg() for f in avo),
            sz_res=max(f.sz_res() for f in avo),
        ),
    }
    files.update(csource.generate(pos))
    files.update(csource.generate(avo, "wheelbot_avoidance_graph"))
    return files


#: The C sources of the controller library (what a firmware project compiles).
LIBRARY_SOURCES = (
    "wheelbot_positioning.c",
    "wheelbot_positioning_graph.c",
    "wheelbot_avoidance.c",
    "wheelbot_avoidance_graph.c",
)
