"""The closed loop ẋ = f(x, p) and its fixed-step RK4 integration in the CasADi VM.

The closed loop stacks the unicycle (1) driven by the law and, for integrating laws, the
controller state ż. One RK4 step is a CasADi Function; a chunk of steps is its
``mapaccum``, evaluated by the CasADi virtual machine (backend ``"vm"``).
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.graph.model import unicycle
from wheelbot_cas.sim.problem import Problem, controller_state_size, param_names, param_size
from wheelbot_cas.sim.result import SimulationError

#: steps per mapaccum call of the VM integrator
CHUNK_STEPS = 2000


def split_params(law: ca.Function, p: ca.SX) -> dict:
    """The law's parameter inputs (name -> SX of its shape) from the stacked vector ``p``."""
    out, k = {}, 0
    for name in param_names(law):
        sp = law.sparsity_in(name)
        n = sp.numel()
        out[name] = ca.reshape(p[k : k + n], sp.size1(), sp.size2())
        k += n
    return out


@cache
def closed_loop(law: ca.Function) -> ca.Function:
    """Closed-loop right-hand side ``f(x, p) -> xdot`` of the unicycle (1) under ``law``.

    ``x = (x, y, ψ, z…)``; ``p`` stacks the law's parameter inputs in input order.
    """
    n_z, n_p = controller_state_size(law), param_size(law)
    x = ca.SX.sym("x", 3 + n_z)
    p = ca.SX.sym("p", n_p)
    args = {"q": x[:3], **split_params(law, p)}
    if n_z:
        args["z"] = x[3:]
    res = law.call(args)
    qdot = unicycle()(x[:3], ca.vertcat(res["u"], res["omega"]))
    xdot = ca.vertcat(qdot, res["z_dot"]) if n_z else qdot
    return ca.Function(f"closed_loop_{law.name()}", [x, p], [xdot], ["x", "p"], ["xdot"])


def rk4(f: ca.Function, name: str) -> ca.Function:
    """One classic RK4 step ``(x, p, dt) -> x_next`` of the right-hand side ``f(x, p) -> xdot``."""
    x = ca.SX.sym("x", f.size1_in(0))
    p = ca.SX.sym("p", f.size1_in(1))
    h = ca.SX.sym("dt")
    k1 = f(x, p)
    k2 = f(x + h / 2 * k1, p)
    k3 = f(x + h / 2 * k2, p)
    k4 = f(x + h * k3, p)
    x_next = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(name, [x, p, h], [x_next], ["x", "p", "dt"], ["x_next"])


@cache
def rk4_step(law: ca.Function) -> ca.Function:
    """One classic RK4 step ``(x, p, dt) -> x_next`` of :func:`closed_loop`."""
    return rk4(closed_loop(law), f"rk4_{law.name()}")


@cache
def chunk(law: ca.Function, n: int) -> ca.Function:
    """``n`` RK4 steps in one call: the ``mapaccum`` of :func:`rk4_step`."""
    return rk4_step(law).mapaccum(f"rk4_{law.name()}_x{n}", n)


def non_finite_error(problem: Problem, k: int, good: np.ndarray) -> SimulationError:
    """The error for a state that is finite at sample ``k`` (value ``good``) and not at k + 1."""
    dt = problem.scenario.sim.dt
    return SimulationError(
        f"{problem.scenario.name}: the state became non-finite at t = {(k + 1) * dt:.6g} s; "
        f"last finite state (x, y, psi{', z' if problem.n_z else ''}) = "
        f"{np.array2string(good[: 3 + problem.n_z], precision=6)} at t = {k * dt:.6g} s"
    )


def integrate_vm(problem: Problem, steps=None) -> np.ndarray:
    """States at t_k = k·dt, k = 0 … N (shape (3 + n_z, N + 1)), RK4 at ``sim.dt``.

    ``steps(x, k, n)``: the states after steps k … k + n − 1 from ``x`` (shape (nx, n)); default
    the :func:`chunk` of the law (the plant's chunks: :func:`wheelbot_cas.sim.plant_graph.integrate_plant_vm`).

    Raises
    ------
    SimulationError
        At the first sample where the state is NaN or infinite.
    """
    sim = problem.scenario.sim
    N, dt = sim.steps, sim.dt
    p = problem.param_vector()
    if steps is None:

        def steps(x, k, n):
            return chunk(problem.law, n)(x, p, dt)

    X = np.empty((problem.x0.size, N + 1))
    X[:, 0] = problem.x0
    k = 0
    while k < N:
        n = min(CHUNK_STEPS, N - k)
        block = steps(X[:, k], k, n).full()
        bad = ~np.all(np.isfinite(block), axis=0)
        if bad.any():
            j = int(np.argmax(bad))
            raise non_finite_error(problem, k + j, X[:, k] if j == 0 else block[:, j - 1])
        X[:, k + 1 : k + 1 + n] = block
        k += n
    return X


#: samples per mapped call of the law when its inputs are recomputed (bounds the memory of long runs)
INPUT_CHUNK = 100_000


def law_inputs(problem: Problem, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The law's (u, ω) at every sample of the states ``X``, in mapped calls of :data:`INPUT_CHUNK` samples.

    One call over 10⁷ samples held several GB of CasADi work vectors; chunks keep the memory
    at that of the result.
    """
    law = problem.law
    n = X.shape[1]
    u, omega = np.empty(n), np.empty(n)
    for k in range(0, n, INPUT_CHUNK):
        cols = slice(k, min(k + INPUT_CHUNK, n))
        m = cols.stop - cols.start
        args = {"q": X[:3, cols], **problem.params}
        if problem.n_z:
            args["z"] = X[3:, cols]
        res = _mapped(law, m).call(args)
        u[cols], omega[cols] = res["u"].full().ravel(), res["omega"].full().ravel()
    return u, omega


@cache
def _mapped(law: ca.Function, m: int) -> ca.Function:
    return law.map(m)
