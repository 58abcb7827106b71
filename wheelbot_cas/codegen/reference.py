"""Reference cases for the generated controllers: inputs, graph outputs, error measure.

Cases mix random states with the singular ones: d → 0 and d = 0, e_ψ = ±π, the robot
on an obstacle centre (χ = 0), χ at and around χ_a and χ_b, x_s = y_s = 0 (no active
obstacle, robot on the target), headings far outside [-π, π]. The graph values come
from the law Functions of :mod:`wheelbot_cas.laws`, evaluated by the CasADi virtual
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
"""

from __future__ import annotations

import math

import numpy as np

from .. import laws
from .controllers import DEFAULT_SPEC, ControllerSpec
from .params import avoidance_dtype, positioning_dtype

PI = math.pi


def _log_uniform(rng, lo, hi, n):
    return np.exp(rng.uniform(math.log(lo), math.log(hi), n))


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
    x = p["target_x"] - d * np.cos(theta)  # bearing from robot to target = theta
    y = p["target_y"] - d * np.sin(theta)
    psi = rng.uniform(-PI, PI, n)
    flip = theta + rng.choice([-PI, PI], n) + rng.choice([0.0, 0.0, 1e-12, -1e-12, 1e-6, -1e-6], n)
    psi = np.where(family == 2, flip, psi)
    psi = np.where(family == 3, rng.uniform(-20, 20, n), psi)
    z = rng.uniform(-5, 5, n) * np.where(family == 3, 10, 1)
    return np.column_stack([x, y, psi, z]), p


def positioning_graph(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Law (9) of the graph (``laws.positioning()``), n×3 (u, ω, ż), in one mapped call."""
    n = states.shape[0]
    res = (
        laws.positioning()
        .map(n)
        .call(
            {
                "q": states[:, :3].T,
                "z": states[:, 3][None],
                "target": np.vstack([params["target_x"], params["target_y"]]),
                **{k: params[k][None].astype(float) for k in ("K1", "Kp", "Ki", "u_max")},
            }
        )
    )
    return np.column_stack([res[k].full().ravel() for k in ("u", "omega", "z_dot")])


def positioning_scale(states: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Natural scales (u_max, K_p + K_i|z|, π) of the three outputs, n×3."""
    n = states.shape[0]
    return np.column_stack([params["u_max"], params["Kp"] + params["Ki"] * np.abs(states[:, 3]), np.full(n, PI)])


def positioning_region(states: np.ndarray, params: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Mask of the float operating region of law (9) (see the module docstring)."""
    d = np.hypot(params["target_x"] - states[:, 0], params["target_y"] - states[:, 1])
    return (d >= 1e-3) & (np.abs(np.abs(ref[:, 2]) - PI) >= 1e-3)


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
    x = np.where(near, obs["x"][:, 0] + chi * np.cos(ang), x)
    y = np.where(near, obs["y"][:, 0] + chi * np.sin(ang), y)
    # families 3, 5: on or next to the target
    dd = rng.choice([0.0, 1e-300, 1e-12, 1e-6], n)
    at_target = np.isin(family, (3, 5))
    x = np.where(at_target, p["target_x"] + dd * np.cos(ang), x)
    y = np.where(at_target, p["target_y"] + dd * np.sin(ang), y)
    psi = rng.uniform(-PI, PI, n)
    psi = np.where(family == 7, rng.uniform(-20, 20, n), psi)
    return np.column_stack([x, y, psi]), p


def _avoidance_law(n: int, m: int):
    return laws.avoidance(n, m)


def avoidance_graph(states: np.ndarray, params: np.ndarray, spec: ControllerSpec = DEFAULT_SPEC) -> np.ndarray:
    """Law (22) of the graph with exactly ``n_obstacles`` obstacles per case: n×4 (u, ω, ψ_s, |∇V|).

    One mapped call of ``laws.avoidance(n, k)`` per active count k present.
    """
    out = np.full((states.shape[0], 4), np.nan)
    for k in np.unique(params["n_obstacles"]):
        idx = np.flatnonzero(params["n_obstacles"] == k)
        P = params[idx]
        obs = P["obstacles"][:, :k]
        res = (
            _avoidance_law(spec.n, int(k))
            .map(idx.size)
            .call(
                {
                    "q": states[idx].T,
                    "target": np.vstack([P["target_x"], P["target_y"]]),
                    "obstacles": np.stack([obs["x"], obs["y"]]).reshape(2, idx.size * int(k)),
                    "beta": obs["beta"].T,
                    "delta": obs["delta"].T,
                    **{c: P[c][None].astype(float) for c in ("chi_a", "chi_b", "K1", "Ks", "u_max")},
                }
            )
        )
        g = res["grad_V"].full()
        out[idx] = np.column_stack(
            [res["u"].full().ravel(), res["omega"].full().ravel(), res["psi_s"].full().ravel(), np.hypot(g[0], g[1])]
        )
    return out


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


def avoidance_region(states: np.ndarray, params: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Mask of the float operating region of law (22) (see the module docstring)."""
    d = np.hypot(params["target_x"] - states[:, 0], params["target_y"] - states[:, 1])
    ok = (d >= 1e-3) & (ref[:, 3] >= 1e-2)
    e = np.angle(np.exp(1j * (ref[:, 2] - states[:, 2])))
    ok &= np.abs(np.abs(e) - PI) >= 1e-3
    obs = params["obstacles"]
    M = obs.shape[1]
    for i in range(M):
        active = params["n_obstacles"] > i
        chi = np.hypot(states[:, 0] - obs["x"][:, i], states[:, 1] - obs["y"][:, i])
        a, b = params["chi_a"], params["chi_b"]
        ok &= ~active | ((chi >= b * (1 + 1e-3)) & (np.abs(chi - a) >= 1e-3 * a))
    return ok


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
