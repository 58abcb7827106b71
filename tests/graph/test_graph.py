"""The graph: named Functions, properties of the fields and laws, finite outputs at singular points."""

import math

import casadi as ca
import numpy as np
import pytest

from wheelbot_cas.graph import fields, laws, model, registry

TABLE1 = dict(chi_a=2.0, chi_b=1.0)


def test_every_law_returns_u_and_omega_first():
    for name in registry.LAWS:
        f = registry.law_function(name, n=2, m=3)
        assert f.name_out()[:2] == ["u", "omega"]
        assert "q" in f.name_in()


def test_unknown_law_is_refused():
    with pytest.raises(ValueError, match="unknown law"):
        registry.law_function("pid")


@pytest.mark.parametrize("n", [1, 2, 3])
def test_switch_h_branches(n):
    h = fields.switch_h(n)
    chi = np.linspace(0, 3, 3001)
    v = np.ravel(h.map(chi.size)(chi.reshape(1, -1), 2.0, 1.0).full())
    assert np.all(v[chi <= 1.0] == 1.0)
    assert np.all(v[chi >= 2.0] == 0.0)
    mid = v[(chi > 1.0) & (chi < 2.0)]
    assert np.all((mid >= 0) & (mid <= 1))
    assert 0 < v[1500] < 1  # chi = 1.5 (near chi_b, cos^n rounds to 1 for large n)
    assert np.all(np.diff(v) <= 0), "h must decrease monotonically from chi_b to chi_a"


@pytest.mark.parametrize("n", [0, -1, 1.5, True])
def test_switch_order_must_be_positive_integer(n):
    with pytest.raises(ValueError, match="n must be an integer"):
        fields.switch_h(n)


def test_p_is_in_unit_interval_on_minus_pi_pi():
    x = np.linspace(-math.pi, math.pi, 1001)
    p = np.ravel(laws.p_function().map(x.size)(x.reshape(1, -1)).full())
    assert p.min() >= 0 and p.max() <= 1
    assert p[0] == pytest.approx(0, abs=1e-15) and p[500] == pytest.approx(1)


def _avoidance_args(q, m=2):
    obstacles = np.array([[3.0, 8.0], [3.0, 8.0]])[:, :m]
    return dict(
        q=q,
        target=[0.0, 0.0],
        obstacles=obstacles,
        beta=[100.0] * m,
        delta=[1.0] * m,
        K1=0.1,
        Ks=1.0,
        u_max=0.2,
        **TABLE1,
    )


def test_blf_gradient_matches_finite_differences():
    V = fields.blf(1, 2)
    args = _avoidance_args(None)
    law = laws.avoidance(1, 2)
    rng = np.random.default_rng(0)
    for q in rng.uniform(-1, 10, size=(50, 2)):
        grad = law(**{**args, "q": [*q, 0.3]})["grad_V"].full().ravel()
        fd = []
        for k in range(2):
            e = np.zeros(2)
            e[k] = 1e-6
            vp = float(V(q + e, [0, 0], args["obstacles"], args["beta"], args["delta"], 2.0, 1.0))
            vm = float(V(q - e, [0, 0], args["obstacles"], args["beta"], args["delta"], 2.0, 1.0))
            fd.append((vp - vm) / 2e-6)
        assert np.allclose(grad, fd, rtol=1e-5, atol=1e-5)


def test_avoidance_heading_error_obeys_eq30_along_the_flow():
    """(30) by construction: d/dt e_psi_s = -Ks tanh(e_psi_s) along the closed loop."""
    law = laws.avoidance(2, 2)
    args = _avoidance_args(None)
    rng = np.random.default_rng(1)
    h = 1e-6
    for x, y, psi in rng.uniform([-1, -1, -3], [10, 10, 3], size=(40, 3)):
        q = np.array([x, y, psi])
        if min(np.hypot(x - 3, y - 3), np.hypot(x - 8, y - 8)) < 1.05:
            continue
        r0 = law(**{**args, "q": q})
        qdot = np.ravel(model.unicycle()(q, ca.vertcat(r0["u"], r0["omega"])).full())
        e0 = float(r0["e_psi_s"])
        e1 = float(law(**{**args, "q": q + h * qdot})["e_psi_s"])
        if abs(e0) > 3.0:  # wrap-around
            continue
        assert (e1 - e0) / h == pytest.approx(-math.tanh(e0), rel=1e-3, abs=1e-5)


def test_positioning_law_respects_u_max_and_stops_at_target():
    f = laws.positioning()
    rng = np.random.default_rng(2)
    for x, y, psi in rng.uniform(-5, 5, size=(200, 3)):
        r = f(q=[x, y, psi], z=0.1, target=[0.3, -0.2], K1=4.0, Kp=0.75, Ki=7e-5, u_max=0.05)
        assert 0 <= float(r["u"]) <= 0.05
    r = f(q=[0.3, -0.2, 1.0], z=0.0, target=[0.3, -0.2], K1=4.0, Kp=0.75, Ki=7e-5, u_max=0.05)
    assert float(r["u"]) == 0.0


def _all_finite(res):
    return all(np.all(np.isfinite(v.full())) for v in res.values())


SINGULAR_POSITIONS = {
    "on the target (d = 0, atan2(0, 0))": ([0.0, 0.0, 0.7], [0.0, 0.0]),
    "target straight behind (e_psi = +-pi)": ([0.0, 0.0, 0.0], [-1.0, 0.0]),
    "target straight behind, -0 (e_psi = -pi)": ([0.0, -0.0, 0.0], [-1.0, -0.0]),
    "target at +90 deg (siegwart switch)": ([0.0, 0.0, 0.0], [0.0, 1.0]),
}


@pytest.mark.parametrize("case", sorted(SINGULAR_POSITIONS))
@pytest.mark.parametrize("name", ["positioning", "ipc", "villela", "siegwart"])
def test_positioning_type_laws_finite_at_singular_points(name, case):
    q, target = SINGULAR_POSITIONS[case]
    f = registry.law_function(name)
    args = {"q": q, "target": target}
    for i in range(f.n_in()):
        args.setdefault(f.name_in(i), 0.5 if f.name_in(i) != "k_beta" else -0.5)
    assert _all_finite(f.call(args))


def _field_law_args(name, q, obstacle=(3.0, 3.0)):
    base = dict(
        q=q,
        target=[0.0, 0.0],
        obstacles=np.array(obstacle, float).reshape(2, 1),
        beta=[100.0],
        delta=[1.0],
        delta0=2.0,
        mu=1.0,
        K1=0.1,
        Ks=1.0,
        u_max=0.2,
        **TABLE1,
    )
    f = registry.law_function(name, n=1, m=1)
    return f, {k: base[k] for k in f.name_in()}


@pytest.mark.parametrize("name", registry.FIELD_LAWS)
@pytest.mark.parametrize(
    "where",
    ["target (x_s = y_s = 0)", "obstacle centre (chi = 0)", "chi = chi_b", "chi = chi_a", "chi = delta0", "e = pi"],
)
def test_field_laws_finite_at_singular_points(name, where):
    q = {
        "target (x_s = y_s = 0)": [0.0, 0.0, 1.0],
        "obstacle centre (chi = 0)": [3.0, 3.0, 0.2],
        "chi = chi_b": [4.0, 3.0, 0.2],
        "chi = chi_a": [5.0, 3.0, 0.2],
        "chi = delta0": [3.0, 5.0, 0.2],
        "e = pi": [7.0, 7.0, math.pi / 4 + math.pi],
    }[where]
    f, args = _field_law_args(name, q)
    assert _all_finite(f.call(args))
    if where.startswith("target"):
        return  # psi_s = atan2(y_s, x_s) has no derivative at x_s = y_s = 0: only the values are finite
    # elsewhere the derivatives of (u, omega) are finite too (what an MPC or a verifier would use)
    qs = ca.SX.sym("q", 3)
    sym_args = {**args, "q": qs}
    out = f.call(sym_args)
    J = ca.Function("J", [qs], [ca.jacobian(ca.vertcat(out["u"], out["omega"]), qs)])
    assert np.all(np.isfinite(J(q).full()))


def test_field_laws_ignore_far_obstacles_exactly():
    """Outside chi_a the field (20) is exactly zero, so the law equals the obstacle-free law."""
    f1 = laws.avoidance(1, 1)
    f0 = laws.avoidance(1, 0)
    q = [6.0, 1.0, 0.4]
    _, a1 = _field_law_args("avoidance", q)
    a0 = {k: v for k, v in a1.items() if k not in ("obstacles", "beta", "delta")}
    a0.update(obstacles=np.zeros((2, 0)), beta=np.zeros(0), delta=np.zeros(0))
    r1, r0 = f1.call(a1), f0.call(a0)
    assert float(r1["u"]) == float(r0["u"]) and float(r1["omega"]) == float(r0["omega"])


def test_extended_system_is_eq5_plus_integrator():
    s = [2.0, 0.3, 0.1]
    v = [0.05, 0.2]
    sdot = np.ravel(model.extended_system()(s, v).full())
    d_dot, e_dot = (float(x) for x in model.polar_error()(s[0], s[1], v[0], v[1]))
    assert sdot.tolist() == [d_dot, e_dot, s[1]]


@pytest.mark.parametrize("d", [0.0, -0.0, 5e-324])
@pytest.mark.parametrize("e", [math.pi, -math.pi, 0.0])
def test_error_systems_finite_at_d_zero(d, e):
    """(5) and (12) divide u by d: with max(d, EPS) they stay finite at d = 0."""
    rates = model.polar_error()(d, e, 0.2, 0.1)
    assert all(np.isfinite(float(r)) for r in rates)
    assert np.all(np.isfinite(model.extended_system()([d, e, 0.3], [0.2, 0.1]).full()))


def test_polar_coordinates_on_the_target_and_wrapped():
    d, alpha, e = (float(v) for v in model.polar_coordinates()([1.0, 2.0, 0.5], [1.0, 2.0]))
    assert (d, alpha) == (0.0, 0.0) and e == pytest.approx(-0.5)  # atan2(0, 0) = 0
    _, _, e = (float(v) for v in model.polar_coordinates()([0.0, 0.0, 3 * math.pi], [1.0, 0.0]))
    assert -math.pi <= e <= math.pi and abs(abs(e) - math.pi) < 1e-12


def test_repulsive_fields_finite_at_the_obstacle_centre():
    assert math.isfinite(float(fields.khatib_repulsive()(0.0, 100.0, 2.0)))
    assert float(fields.gaussian_repulsive()(0.0, 100.0, 1.0, 2.0)) == 100.0
    assert float(fields.switch_h(2)(0.0, 2.0, 1.0)) == 1.0


def test_law_builders_refuse_bad_orders_and_counts():
    import numpy as np

    from wheelbot_cas.graph import laws as graph_laws

    for n, m in ((0, 2), (1.5, 2), (True, 1), (1, -1), (1, 1.5)):
        with pytest.raises(ValueError, match="switch order n|number of obstacles m"):
            graph_laws.avoidance(n, m)
    for f in (graph_laws.apf, graph_laws.gaussian):
        with pytest.raises(ValueError, match="number of obstacles m"):
            f(-1)
    assert graph_laws.avoidance(np.int64(2), np.int64(1)).n_in() == graph_laws.avoidance(2, 1).n_in()
