"""The plant in the graph: one step ``(x, p, dt, noise) -> (x_next, u, ω, u_applied, ω_applied)``.

Every backend runs this one Function (the vm backend in the CasADi VM, the c backend and the batch
engine as generated C), so the plant's blocks have one source. In the order a command passes
through them (:mod:`wheelbot_cas.config.plant`):

* **sampled law** (noise, delay or a control period given): at the step's start the law measures
  q + noise (the axes with σ > 0) and, at every ``hold``-th step, its output (u, ω, ż…) replaces
  the held one; over the step the held output is constant (zero-order hold). Otherwise the law
  runs at every RK4 stage, as without a plant (a continuous-time controller).
* **delay** of d steps: a shift register of the commands in flight; the step applies the oldest.
* **saturation**: each input clipped to [−limit, limit] by a comparison (a NaN command stays NaN,
  so a law that fails is still reported as a non-finite state, not clipped to a bound).
* **lag**: the actuator states a integrate ȧ = (v − a)/τ with the unicycle, which is driven by a.

The outputs ``u``, ``omega`` are the law's commanded inputs at the step's start (the held ones of
a sampled law), ``u_applied``, ``omega_applied`` the inputs reaching the unicycle there.
"""

from __future__ import annotations

from functools import cache

import casadi as ca
import numpy as np

from wheelbot_cas.graph.model import unicycle
from wheelbot_cas.sim.integrator import INPUT_CHUNK, integrate_vm, rk4, split_params
from wheelbot_cas.sim.plant import PlantModel
from wheelbot_cas.sim.problem import Problem, param_size

#: Names of the plant step's outputs.
STEP_OUTPUTS = ("x_next", "u", "omega", "u_applied", "omega_applied")


def saturation(model: PlantModel, v):
    """(u, ω) clipped to the robot's limits when the model saturates (else ``v``); NaN stays NaN."""
    if not model.saturate:
        return v
    out = []
    for vi, lim in zip((v[0], v[1]), (model.u_max, model.omega_max), strict=True):
        out.append(ca.if_else(vi > lim, lim, ca.if_else(vi < -lim, -lim, vi)))
    return ca.vertcat(*out)


def _law_call(law: ca.Function, q, z, p) -> dict:
    args = {"q": q, **split_params(law, p)}
    if "z" in law.name_in():
        args["z"] = z
    return law.call(args)


def _actuated(model: PlantModel, q, a, v, zdot):
    """ẋ of (q, z, a) under the input ``v`` (after the saturation): the unicycle (1) on a (lag) or v."""
    if model.tau > 0:
        return ca.vertcat(unicycle()(q, a), zdot, (v - a) / model.tau)
    return ca.vertcat(unicycle()(q, v), zdot)


@cache
def continuous_rhs(law: ca.Function, model: PlantModel) -> ca.Function:
    """``f(x, p) -> xdot`` of (q, z, a) with the law at every RK4 stage, saturated and lagged."""
    lay = model.layout
    x = ca.SX.sym("x", lay.n_law + lay.n_act)
    p = ca.SX.sym("p", param_size(law))
    q, z, a = x[:3], x[3 : lay.n_law], x[lay.n_law :]
    res = _law_call(law, q, z, p)
    v = saturation(model, ca.vertcat(res["u"], res["omega"]))
    zdot = res["z_dot"] if model.n_z else ca.SX(0, 1)
    return ca.Function(
        f"plant_rhs_{law.name()}_{model.tag}", [x, p], [_actuated(model, q, a, v, zdot)], ["x", "p"], ["xdot"]
    )


@cache
def held_rhs(model: PlantModel) -> ca.Function:
    """``f(x, c) -> xdot`` of (q, z, a) under a held ``c = (v, ż…)`` (v after the saturation)."""
    lay = model.layout
    x = ca.SX.sym("x", lay.n_law + lay.n_act)
    c = ca.SX.sym("c", 2 + model.n_z)
    q, a = x[:3], x[lay.n_law :]
    return ca.Function(
        f"plant_held_{model.tag}_z{model.n_z}", [x, c], [_actuated(model, q, a, c[:2], c[2:])], ["x", "c"], ["xdot"]
    )


@cache
def plant_step(law: ca.Function, model: PlantModel) -> ca.Function:
    """One step of the closed loop through the plant: ``(x, p, dt, noise) -> (x_next, u, ω, u_applied, ω_applied)``.

    ``x``: the state of :class:`~wheelbot_cas.sim.plant.PlantLayout`; ``p``: the law's parameters;
    ``noise``: the measurement noise of this sample (3; used by a sampled law on the noisy axes).
    """
    lay = model.layout
    x = ca.SX.sym("x", lay.size)
    p = ca.SX.sym("p", param_size(law))
    h = ca.SX.sym("dt")
    noise = ca.SX.sym("noise", 3)
    xl, a, held, counter, flight = lay.blocks(x)
    q, z = xl[:3], xl[3:]
    xa = ca.vertcat(xl, a)
    if not model.sampled:
        res = _law_call(law, q, z, p)
        cmd = ca.vertcat(res["u"], res["omega"])
        applied = a if model.tau > 0 else saturation(model, cmd)
        x_next = rk4(continuous_rhs(law, model), "rk4")(xa, p, h)
    else:
        measured = ca.vertcat(*[q[i] + noise[i] if model.noise_axes[i] else q[i] for i in range(3)])
        res = _law_call(law, measured, z, p)
        out = ca.vertcat(res["u"], res["omega"], res["z_dot"] if model.n_z else ca.SX(0, 1))
        if lay.n_held:
            sample = counter[0] == 0
            out = ca.if_else(sample, out, held)
            nxt = counter[0] + 1
            counter_next = ca.if_else(nxt >= model.hold, 0, nxt)
        cmd = out[:2]
        if model.delay:
            v = saturation(model, flight[:2])
            flight_next = ca.vertcat(flight[2:], cmd)
        else:
            v = saturation(model, cmd)
        applied = a if model.tau > 0 else v
        x_next = rk4(held_rhs(model), "rk4")(xa, ca.vertcat(v, out[2:]), h)
        if lay.n_held:
            x_next = ca.vertcat(x_next, out, counter_next)
        if model.delay:
            x_next = ca.vertcat(x_next, flight_next)
    outs = [x_next, cmd[0], cmd[1], applied[0], applied[1]]
    name = f"plant_{law.name()}_{model.tag}"
    return ca.Function(name, [x, p, h, noise], outs, ["x", "p", "dt", "noise"], list(STEP_OUTPUTS), {"cse": True})


@cache
def plant_chunk(law: ca.Function, model: PlantModel, n: int) -> ca.Function:
    """``n`` plant steps in one call: the ``mapaccum`` of :func:`plant_step` (noise: 3 × n)."""
    return plant_step(law, model).mapaccum(f"{plant_step(law, model).name()}_x{n}", n)


def integrate_plant_vm(problem: Problem, noise: np.ndarray | None = None) -> np.ndarray:
    """States at t_k = k·dt (shape (nx, N + 1)) through the plant, in the CasADi VM.

    ``noise``: (N + 1, 3), default the scenario's (:meth:`Problem.noise`).
    """
    noise = problem.noise() if noise is None else noise
    p, dt = problem.param_vector(), problem.scenario.sim.dt

    def steps(x, k, n):
        return plant_chunk(problem.law, problem.plant, n)(x, p, dt, noise[k : k + n].T)[0]

    return integrate_vm(problem, steps)


def plant_inputs(problem: Problem, X: np.ndarray, noise: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Commanded and applied inputs at every sample of the states ``X``: keys ``u``, ``omega``,
    ``u_applied``, ``omega_applied`` (the plant step's outputs at dt = 0)."""
    noise = problem.noise() if noise is None else noise
    step = plant_step(problem.law, problem.plant)
    p = problem.param_vector()
    n = X.shape[1]
    out = {k: np.empty(n) for k in STEP_OUTPUTS[1:]}
    for k in range(0, n, INPUT_CHUNK):
        cols = slice(k, min(k + INPUT_CHUNK, n))
        res = _mapped(step, cols.stop - cols.start)(X[:, cols], p, 0.0, noise[cols].T)
        for name, r in zip(STEP_OUTPUTS[1:], res[1:], strict=True):
            out[name][cols] = r.full().ravel()
    return out


@cache
def _mapped(f: ca.Function, m: int) -> ca.Function:
    return f.map(m)
