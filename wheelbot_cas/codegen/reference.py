"""Reference cases for the generated controllers: inputs, graph outputs, error measure.

Cases mix random states with the singular ones: d → 0 and d = 0, e_ψ = ±π, the robot
on an obstacle centre (χ = 0), χ at and around χ_a and χ_b, x_s = y_s = 0 (no active
obstacle, robot on the target), headings far outside [-π, π]. The graph values come
from the law Functions of :mod:`wheelbot_cas.graph.laws`, evaluated by the CasADi virtual
machine with ``Function.map`` (one call per batch).

Error measure, per output: ``|c − g| / (|g| + s)`` with ``s`` the output's natural
scale — u_max for u; K_p + K_i|z| (law (9)) or K_s (law (22)) for ω; π for ż — i.e.
relative where the value is large and absolute (in units of s) near zero.

Float operating region (where the float build is held to 1e-4): law (9) with
d ≥ 1e-3 m and e_ψ at least 1e-3 rad from ±π (ż = e_ψ jumps there); law (22) with
the robot outside χ_b(1 + 1e-3) of every active obstacle and at least 1e-3 χ_a from
its χ_a circle (ψ̇_s uses ∇²V, and for n = 1 the switch (19) is C¹ but not C² at χ_a
and χ_b, so ω jumps across those circles), d ≥ 1e-3 m, |e_ψs| at least 1e-3
from π, and |∇V| ≥ 1e-2 (ψ_s = atan2(y_s, x_s) is ill-conditioned where ∇V vanishes).
Both laws, in addition: the state is **well conditioned**, i.e. the relative condition
number of every output, ``κ = Σ_j |∂g/∂a_j|·|a_j| / (|g| + s)`` over all inputs a_j
(states and parameters, derivatives by AD on the graph), is at most :data:`KAPPA_MAX`.
Rounding each input (or an intermediate of its size) to float moves an output by up
to κ·2⁻²⁴ of its scale whatever the code does, so no float evaluation can be held to
1e-4 where κ is large — e.g. law (22) next to the χ_a circle of a tight χ_b–χ_a band,
where ω (from ∇²V) changes by 10⁵ per metre. The explicit bands above keep the
discontinuities out, where κ (a derivative) says nothing.
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np

from wheelbot_cas.base import stable
from wheelbot_cas.codegen.controllers import DEFAULT_SPEC, ControllerSpec
from wheelbot_cas.codegen.params import avoidance_dtype, positioning_dtype
from wheelbot_cas.graph import laws

PI = math.pi

#: Largest relative condition number (see the module docstring) of the float operating
#: region: input rounding alone then moves an output by at most ≈ 6e-5 of its scale.
KAPPA_MAX = 1e3


def _log_uniform(rng, lo, hi, n):
    return stable.exp(rng.uniform(float(stable.log(lo)), float(stable.log(hi)), n))


POSITIONING_OUTPUTS = ("u", "omega", "z_dot")


@functools.cache
def _condition_function(law: ca.Function, outputs: tuple[str, ...]) -> ca.Function:
    """``law``'s inputs → ``kappa``: Σ_j |∂y/∂a_j|·|a_j| for each output y in ``outputs``.

    The absolute condition numbers, from the Jacobian of the graph (AD) over every
    scalar input a_j; divide by ``|y| + s`` for the relative ones.
    """
    args = [ca.SX.sym(name, law.sparsity_in(name)) for name in law.name_in()]
    res = law.call(dict(zip(law.name_in(), args, strict=True)))
    a = ca.vertcat(*(ca.vec(v) for v in args))
    y = ca.vertcat(*(res[name] for name in outputs))
    kappa = ca.mtimes(ca.fabs(ca.jacobian(y, a)), ca.fabs(a))
    return ca.Function(f"{law.name()}_condition", args, [kappa], law.name_in(), ["kappa"])


# ----------------------------------------------------------------------------- positioning
def positioning_inputs(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` cases of law (9): states (n×4: x, y, ψ, z) and parameter records (double)."""
    p = np.zeros(n, positioning_dtype("double"))
    p["target_x"], p["target_y"] = rng.uniform(-10, 10, (2, n))
    p["K1"] = _log_uniform(rng, 0.01, 10, n)
    p["Kp"] = rng.uniform(0.1, 2, n)
    p["Ki"] = rng.uniform(0, 0.1, n) * (rng.random(n) < 0.9)
    p["u_max"] = _log_uniform(rng, 0.01, 2, n)
    family = rng.integers(0, 4, n)
    d = _log_uniform(rng, 1e-4, 30, n)
    d = np.where(family == 1, rng.choice([0.0, 1e-300, 1e-15, 1e-10, 1e-6], n), d)
    theta = rng.uniform(-PI, PI, n)
    x = p["target_x"] - d * stable.cos(theta)  # bearing from robot to target = theta
    y = p["target_y"] - d * stable.sin(theta)
    psi = rng.uniform(-PI, PI, n)
    flip = theta + rng.choice([-PI, PI], n) + rng.choice([0.0, 0.0, 1e-12, -1e-12, 1e-6, -1e-6], n)
    psi = np.where(family == 2, flip, psi)
    psi = np.where(family == 3, rng.uniform(-20, 20, n), psi)
    z = rng.uniform(-5, 5, n) * np.where(family == 3, 10, 1)
    return np.column_stack([x, y, psi, z]), p


def _positioning_args(states: np.ndarray, params: np.ndarray) -> dict:
    return {
        "q": states[:, :3].T,
        "z": states[:, 3][None],
        "target": np.vstack([params["target_x"], params["target_y"]]),
        **{k: params[k][None].astype(float) for k in ("K1", "Kp", "Ki", "u_max")},
    }


def positioning_graph(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Law (9) of the graph (``laws.positioning()``), n×3 (u, ω, ż), in one mapped call."""
    res = laws.positioning().map(states.shape[0]).call(_positioning_args(states, params))
    return np.column_stack([res[k].full().ravel() for k in POSITIONING_OUTPUTS])


def positioning_scale(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Natural scales (u_max, K_p + K_i|z|, π) of the three outputs, n×3."""
    n = states.shape[0]
    return np.column_stack([params["u_max"], params["Kp"] + params["Ki"] * np.abs(states[:, 3]), np.full(n, PI)])


def positioning_condition(states: np.ndarray, params: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Relative condition numbers κ of (u, ω, ż) of law (9), n×3 (see the module docstring)."""
    F = _condition_function(laws.positioning(), POSITIONING_OUTPUTS)
    kappa = F.map(states.shape[0]).call(_positioning_args(states, params))["kappa"].full().T
    return kappa / (np.abs(ref) + positioning_scale(states, params))


def positioning_region(states: np.ndarray, params: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Mask of the float operating region of law (9) (see the module docstring)."""
    d = stable.hypot(params["target_x"] - states[:, 0], params["target_y"] - states[:, 1])
    ok = (d >= 1e-3) & (np.abs(np.abs(ref[:, 2]) - PI) >= 1e-3)
    return ok & (positioning_condition(states, params, ref).max(axis=1) <= KAPPA_MAX)


# ----------------------------------------------------------------------------- avoidance
def avoidance_inputs(rng: np.random.Generator, n: int, spec: ControllerSpec = DEFAULT_SPEC):
    """``n`` cases of law (22): states (n×3) and parameter records (double), ψ random.

    Use :func:`avoidance_flip_headings` afterwards to put some headings at ψ_s ± π.
    """
    M = spec.max_obstacles
    p = np.zeros(n, avoidance_dtype("double", M))
    p["target_x"], p["target_y"] = rng.uniform(-10, 10, (2, n))
    p["u_max"] = _log_uniform(rng, 0.01, 2, n)
    p["K1"] = _log_uniform(rng, 0.01, 2, n)
    p["Ks"] = rng.uniform(0.1, 3, n)
    p["chi_b"] = rng.uniform(0.2, 2, n)
    p["chi_a"] = p["chi_b"] * rng.uniform(1.1, 3, n)
    k = rng.integers(0, M + 1, n)
    family = rng.integers(0, 8, n)
    k = np.where(np.isin(family, (1, 2, 4)), np.maximum(k, 1), k)
    k = np.where(family == 5, 0, k)
    p["n_obstacles"] = k
    obs = p["obstacles"]
    obs["x"] = rng.uniform(-12, 12, (n, M))
    obs["y"] = rng.uniform(-12, 12, (n, M))
    obs["beta"] = _log_uniform(rng, 1, 200, (n, M))
    obs["delta"] = rng.uniform(0.2, 3, (n, M))
    # family 0 (and default): anywhere in the box
    x, y = rng.uniform(-14, 14, (2, n))
    # families 1, 2, 4: relative to the first active obstacle
    ang = rng.uniform(-PI, PI, n)
    chi = np.where(rng.random(n) < 0.5, p["chi_a"], p["chi_b"])
    chi = chi * (1 + rng.choice([0.0, 1e-12, -1e-12, 1e-6, -1e-6], n))
    chi = np.where(family == 2, rng.uniform(0, 1.2, n) * p["chi_a"], chi)
    chi = np.where(family == 4, 0.0, chi)
    near = np.isin(family, (1, 2, 4))
    x = np.where(near, obs["x"][:, 0] + chi * stable.cos(ang), x)
    y = np.where(near, obs["y"][:, 0] + chi * stable.sin(ang), y)
    # families 3, 5: on or next to the target
    dd = rng.choice([0.0, 1e-300, 1e-12, 1e-6], n)
    at_target = np.isin(family, (3, 5))
    x = np.where(at_target, p["target_x"] + dd * stable.cos(ang), x)
    y = np.where(at_target, p["target_y"] + dd * stable.sin(ang), y)
    psi = rng.uniform(-PI, PI, n)
    psi = np.where(family == 7, rng.uniform(-20, 20, n), psi)
    return np.column_stack([x, y, psi]), p


def _avoidance_law(n: int, m: int):
    return laws.avoidance(n, m)


def _avoidance_calls(fun_of_k, states: np.ndarray, params: np.ndarray):
    """``(rows, result dict)`` of one mapped call of ``fun_of_k(k)`` per active count k present."""
    for k in np.unique(params["n_obstacles"]):
        idx = np.flatnonzero(params["n_obstacles"] == k)
        P = params[idx]
        obs = P["obstacles"][:, : int(k)]
        args = {
            "q": states[idx].T,
            "target": np.vstack([P["target_x"], P["target_y"]]),
            "obstacles": np.stack([obs["x"], obs["y"]]).reshape(2, idx.size * int(k)),
            "beta": obs["beta"].T,
            "delta": obs["delta"].T,
            **{c: P[c][None].astype(float) for c in ("chi_a", "chi_b", "K1", "Ks", "u_max")},
        }
        yield idx, fun_of_k(int(k)).map(idx.size).call(args)


def avoidance_graph(states: np.ndarray, params: np.ndarray, spec: ControllerSpec = DEFAULT_SPEC) -> np.ndarray:
    """Law (22) of the graph with exactly ``n_obstacles`` obstacles per case: n×4 (u, ω, ψ_s, |∇V|).

    One mapped call of ``laws.avoidance(n, k)`` per active count k present.
    """
    out = np.full((states.shape[0], 4), np.nan)
    for idx, res in _avoidance_calls(lambda k: _avoidance_law(spec.n, k), states, params):
        g = res["grad_V"].full()
        out[idx] = np.column_stack(
            [
                res["u"].full().ravel(),
                res["omega"].full().ravel(),
                res["psi_s"].full().ravel(),
                stable.hypot(g[0], g[1]),
            ]
        )
    return out


def avoidance_condition(
    states: np.ndarray, params: np.ndarray, ref: np.ndarray, spec: ControllerSpec = DEFAULT_SPEC
) -> np.ndarray:
    """Relative condition numbers κ of (u, ω) of law (22), n×2 (see the module docstring)."""
    kappa = np.full((states.shape[0], 2), np.nan)

    def fun(k):
        return _condition_function(_avoidance_law(spec.n, k), ("u", "omega"))

    for idx, res in _avoidance_calls(fun, states, params):
        kappa[idx] = res["kappa"].full().T
    return kappa / (np.abs(ref[:, :2]) + avoidance_scale(states, params))


def avoidance_flip_headings(rng, states: np.ndarray, ref: np.ndarray, fraction: float = 0.15) -> np.ndarray:
    """Copy of ``states`` with a ``fraction`` of headings set to ψ_s ± π (e_ψs = ∓π), ± tiny offsets."""
    states = states.copy()
    n = states.shape[0]
    pick = rng.random(n) < fraction
    off = rng.choice([0.0, 1e-12, -1e-12, 1e-6, -1e-6], n)
    states[pick, 2] = ref[pick, 2] + rng.choice([-PI, PI], n)[pick] + off[pick]
    return states


def avoidance_scale(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Natural scales (u_max, K_s) of the two outputs, n×2."""
    return np.column_stack([params["u_max"], params["Ks"]])


def avoidance_region(
    states: np.ndarray, params: np.ndarray, ref: np.ndarray, spec: ControllerSpec = DEFAULT_SPEC
) -> np.ndarray:
    """Mask of the float operating region of law (22) with switch order ``spec.n`` (see the module docstring)."""
    d = stable.hypot(params["target_x"] - states[:, 0], params["target_y"] - states[:, 1])
    ok = (d >= 1e-3) & (ref[:, 3] >= 1e-2)
    e = stable.wrap_angle(ref[:, 2] - states[:, 2])
    ok &= np.abs(np.abs(e) - PI) >= 1e-3
    obs = params["obstacles"]
    M = obs.shape[1]
    for i in range(M):
        active = params["n_obstacles"] > i
        chi = stable.hypot(states[:, 0] - obs["x"][:, i], states[:, 1] - obs["y"][:, i])
        a, b = params["chi_a"], params["chi_b"]
        ok &= ~active | ((chi >= b * (1 + 1e-3)) & (np.abs(chi - a) >= 1e-3 * a))
    return ok & (avoidance_condition(states, params, ref, spec).max(axis=1) <= KAPPA_MAX)


def rel_error(c: np.ndarray, g: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``|c − g| / (|g| + scale)`` elementwise (see the module docstring)."""
    return np.abs(c - g) / (np.abs(g) + scale)


def round_to(precision: str, states: np.ndarray, params: np.ndarray, dtype_of) -> tuple[np.ndarray, np.ndarray]:
    """Inputs rounded to ``precision`` and back to double, so the graph sees what the C sees."""
    if precision == "double":
        return states, params
    s = states.astype(np.float32).astype(np.float64)
    p = params.astype(dtype_of("float")).astype(dtype_of("double"))
    return s, p
