"""The ensembles' settings checks and pure helpers, pinned function by function (issue 17 item 5, session 10).

Not the survivors of one mutation sample: the classes of behaviour of sim/ensembles/ no test pinned before —
each refusal's whole message (the option, the condition and the given value, as documented), the accepted
edge of every bound next to the refused one, the values the helpers return (hand-computed from the
docstrings: the default extent, the headings' wrap at π, the start order, the stall exit, the per-point
sweep metrics, the sweep's start family). Every test here runs no simulation (a few build the law's graph).
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.config.scenario import MAX_STEPS, load_scenario, resolve_scenario
from wheelbot_cas.graph.registry import LAW_SPECS
from wheelbot_cas.sim.ensembles.basin import (
    BasinSettings,
    basin_starts,
    check_basin,
    default_extent,
    grid_axes,
    headings,
    stall_settings,
)
from wheelbot_cas.sim.ensembles.runner import EnsembleError
from wheelbot_cas.sim.ensembles.sweep import (
    ParamRange,
    SweepSettings,
    _point_metrics,
    check_sweep,
    parse_param,
    sweep_starts,
    sweepable,
)


def _scenario(name: str):
    return load_scenario(resolve_scenario(name))


@pytest.fixture(scope="module")
def fig12():
    return _scenario("fig12-two-obstacles")


def _refusal(call, *args, **kwargs) -> EnsembleError:
    with pytest.raises(EnsembleError) as err:
        call(*args, **kwargs)
    return err.value


# ---------------------------------------------------------------------------------------------------------------
# parse_param: NAME=LO:HI:N

AVOIDANCE_PARAMS = "K1, Ks, beta, delta, n, chi_a, chi_b, u_max, omega_max"  # its gains, field keys, robot limits


@pytest.mark.parametrize("text", ["K1", "K1=1:2", "=1:2:2", "K1=1:2:2:2", "  =1:2:2"])
def test_parse_param_bad_syntax_names_the_form_and_the_text(text):
    e = _refusal(parse_param, text)
    assert e.key == "--param"
    assert e.condition == f"must be NAME=LO:HI:N (e.g. K1=0.05:0.2:4), got {text!r}"


def test_parse_param_unknown_name_lists_every_known_parameter():
    # known: every law's gains and field keys, and the two robot limits (the module docstring)
    known = {"u_max", "omega_max"}
    for spec in LAW_SPECS.values():
        known |= {g.name for g in spec.gains} | {k.name for k in spec.field}
    e = _refusal(parse_param, "foo=1:2:2")
    assert e.key == "--param"
    assert e.condition == f"unknown parameter 'foo' in 'foo=1:2:2'; known: {', '.join(sorted(known))}"


def test_parse_param_name_the_law_lacks_lists_the_laws_parameters():
    e = _refusal(parse_param, "Kp=1:2:2", "avoidance")
    assert e.key == "--param"
    assert e.condition == f"law 'avoidance' has no parameter 'Kp' (its parameters: {AVOIDANCE_PARAMS})"
    assert parse_param("Kp=1:2:2") == ParamRange("Kp", 1.0, 2.0, 2)  # no law: any known name


def test_sweepable_is_the_gains_the_function_field_keys_and_the_robot_limits():
    assert sweepable("avoidance") == tuple(AVOIDANCE_PARAMS.split(", "))
    assert sweepable("positioning") == ("K1", "Kp", "Ki", "u_max", "omega_max")
    assert sweepable("apf") == ("K1", "Ks", "beta", "delta0", "mu", "u_max", "omega_max")


@pytest.mark.parametrize(
    ("text", "condition"),
    [
        ("K1=a:2:2", "LO and HI must be numbers and N an integer in 'K1=a:2:2'"),
        ("K1=1:b:2", "LO and HI must be numbers and N an integer in 'K1=1:b:2'"),
        ("K1=1:2:2.5", "LO and HI must be numbers and N an integer in 'K1=1:2:2.5'"),
        ("K1=nan:2:2", "LO and HI must be finite in 'K1=nan:2:2'"),
        ("K1=1:inf:2", "LO and HI must be finite in 'K1=1:inf:2'"),
        ("K1=-inf:1:2", "LO and HI must be finite in 'K1=-inf:1:2'"),
        ("K1=1:2:0", "N must be >= 1 (an empty range) in 'K1=1:2:0'"),
        ("K1=1:2:-1", "N must be >= 1 (an empty range) in 'K1=1:2:-1'"),
        ("K1=2:1:2", "LO > HI (a reversed range) in 'K1=2:1:2'"),
        ("K1=1:1:2", "LO = HI with N = 2 > 1 (an empty range) in 'K1=1:1:2'"),
        ("n=0:2:3", "the switch order n takes integers >= 1, got 'n=0:2:3'"),
        ("n=1.5:3:2", "the switch order n takes integers >= 1, got 'n=1.5:3:2'"),
        ("n=1:2.5:2", "the switch order n takes integers >= 1, got 'n=1:2.5:2'"),
    ],
)
def test_parse_param_refusals_give_the_condition_and_the_text(text, condition):
    e = _refusal(parse_param, text, "avoidance")
    assert (e.key, e.condition) == ("--param", condition)


def test_parse_param_accepts_each_bound_at_its_edge():
    # N = 1 (the smallest), LO = HI with N = 1 (one value), names padded with blanks
    assert parse_param(" K1 =0.5:0.7:1", "avoidance") == ParamRange("K1", 0.5, 0.7, 1)
    r = parse_param("K1=0.3:0.3:1", "avoidance")
    assert r == ParamRange("K1", 0.3, 0.3, 1) and r.values.tolist() == [0.3]
    assert isinstance(r.lo, float) and isinstance(r.hi, float) and type(r.n) is int
    # the switch order: integers LO … HI whatever N says, from n = 1 (its smallest)
    n = parse_param("n=1:3:7", "avoidance")
    assert n == ParamRange("n", 1.0, 3.0, 3) and n.values.tolist() == [1.0, 2.0, 3.0]
    assert n.values.dtype == np.float64
    assert parse_param("n=2:2:1", "avoidance").values.tolist() == [2.0]


def test_param_range_values_are_linear_from_lo_to_hi_and_its_text_round_trips():
    r = parse_param("K1=0.05:0.2:4", "avoidance")
    assert r.values.tolist() == np.linspace(0.05, 0.2, 4).tolist()
    assert r.values[0] == 0.05 and r.values[-1] == 0.2 and r.values.size == 4
    assert r.text == "K1=0.05:0.2:4"
    assert parse_param(r.text, "avoidance") == r
    assert ParamRange("chi_a", 2.5, 3.0, 2).text == "chi_a=2.5:3:2"


# ---------------------------------------------------------------------------------------------------------------
# check_sweep


def _sweep(*texts, **kw) -> SweepSettings:
    return SweepSettings(params=tuple(parse_param(t) for t in texts), **kw)


def test_check_sweep_refusals_name_the_option_and_the_given_value(fig12):
    e = _refusal(check_sweep, fig12, SweepSettings(params=()))
    assert (e.key, e.condition) == ("--param", "give at least one NAME=LO:HI:N")
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", "Ks=1:2:2", "K1=3:4:2"))
    assert (e.key, e.condition) == ("--param", "'K1' is given twice")
    e = _refusal(check_sweep, fig12, _sweep("mu=1:2:2"))
    assert (e.key, e.condition) == (
        "--param",
        f"law 'avoidance' has no parameter 'mu' (its parameters: {AVOIDANCE_PARAMS})",
    )
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", starts=(5, 5)))
    assert (e.key, e.condition) == ("--starts", "must be NX NY K, got (5, 5)")
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", starts=(5, 5, 2, 1)))
    assert (e.key, e.condition) == ("--starts", "must be NX NY K, got (5, 5, 2, 1)")
    for starts in ((0, 1, 1), (1, 0, 1), (1, 1, 0), (1, 1, -2)):
        e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", starts=starts))
        assert (e.key, e.condition) == ("--starts", f"must be integers >= 1, got {starts!r}")
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", chunk_size=0))
    assert (e.key, e.condition) == ("--chunk", "must be an integer >= 1, got 0")
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", chunk_size=-5))
    assert (e.key, e.condition) == ("--chunk", "must be an integer >= 1, got -5")


def test_check_sweep_accepts_the_smallest_settings_and_returns_the_scenario_at_its_step(fig12):
    s = check_sweep(fig12, _sweep("K1=1:2:2", starts=(1, 1, 1), chunk_size=1))
    assert s == fig12  # no --dt: the scenario's own step
    s = check_sweep(fig12, _sweep("K1=1:2:2", starts=(np.int64(1), 1, 1), chunk_size=1, dt=0.25))
    assert s.sim.dt == 0.25 and s.sim.t_final == fig12.sim.t_final and s.sim.tol == fig12.sim.tol
    assert dataclasses.replace(s, sim=fig12.sim) == fig12  # only the step changed


def test_check_sweep_passes_its_extent_dt_and_stall_to_the_basin_checks(fig12):
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", extent=(1.0, 0.0, 0.0, 1.0)))
    assert e.key == "--extent"
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", dt=fig12.sim.t_final))
    assert e.key == "--dt"
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", stall_radius=-1.0))
    assert (e.key, e.condition) == ("--stall", "radius must be >= 0, got -1.0")
    e = _refusal(check_sweep, fig12, _sweep("K1=1:2:2", stall_time=-1.0))
    assert (e.key, e.condition) == ("--stall", "time must be > 0, got -1.0")


# ---------------------------------------------------------------------------------------------------------------
# check_basin


@pytest.mark.parametrize(
    ("field", "option"),
    [("nx", "--grid"), ("ny", "--grid"), ("headings", "--headings"), ("chunk_size", "--chunk"),
     ("critical_seeds", "--critical-seeds")],
)  # fmt: skip
@pytest.mark.parametrize("value", [0, -1, True, 2.0, "3", None])
def test_check_basin_integer_settings_refuse_non_integers_and_values_below_one(fig12, field, option, value):
    e = _refusal(check_basin, fig12, dataclasses.replace(BasinSettings(nx=2, ny=2, headings=1), **{field: value}))
    assert (e.key, e.condition) == (option, f"must be an integer >= 1, got {value!r}")


def test_check_basin_integer_settings_accept_one_and_numpy_integers(fig12):
    one = BasinSettings(nx=1, ny=1, headings=1, chunk_size=1, critical_seeds=1)
    settings, s = check_basin(fig12, one)
    assert s is fig12 and settings == dataclasses.replace(one, extent=(-2.0, 12.0, -2.0, 12.0))
    check_basin(fig12, BasinSettings(nx=np.int64(2), ny=np.int32(1), headings=np.int8(1), chunk_size=np.int64(1)))


@pytest.mark.parametrize(
    "extent", [(0.0, 1.0, 0.0), (0.0, 1.0, 0.0, 1.0, 2.0), (0.0, 1.0, 0.0, math.inf), (math.nan, 1.0, 0.0, 1.0),
               (0.0, "1", 0.0, 1.0), (0.0, 1.0, -math.inf, 1.0)],
)  # fmt: skip
def test_check_basin_extent_must_be_four_finite_numbers(fig12, extent):
    e = _refusal(check_basin, fig12, BasinSettings(nx=1, ny=1, headings=1, extent=extent))
    assert (e.key, e.condition) == ("--extent", f"must be four finite numbers XMIN XMAX YMIN YMAX, got {extent!r}")


@pytest.mark.parametrize("extent", [(1.0, 1.0, 0.0, 1.0), (2.0, 1.0, 0.0, 1.0), (0.0, 1.0, 1.0, 1.0), (0.0, 1.0, 3, 1)])
def test_check_basin_extent_must_be_a_nonempty_rectangle(fig12, extent):
    e = _refusal(check_basin, fig12, BasinSettings(nx=1, ny=1, headings=1, extent=extent))
    msg = f"needs XMIN < XMAX and YMIN < YMAX (an empty or reversed range), got {extent}"
    assert (e.key, e.condition) == ("--extent", msg)


def test_check_basin_returns_the_extent_as_floats(fig12):
    settings, _ = check_basin(fig12, BasinSettings(nx=1, ny=1, headings=1, extent=(0, 1, -3, np.float64(2.5))))
    assert settings.extent == (0.0, 1.0, -3.0, 2.5)
    assert all(type(v) is float for v in settings.extent)


def test_check_basin_stall_bounds_at_their_edges(fig12):
    base = BasinSettings(nx=1, ny=1, headings=1)
    check_basin(fig12, dataclasses.replace(base, stall_radius=0.0))  # radius >= 0: zero allowed
    check_basin(fig12, dataclasses.replace(base, stall_time=5e-324))  # time > 0: the smallest positive double
    for r in (-5e-324, math.nan, math.inf):
        e = _refusal(check_basin, fig12, dataclasses.replace(base, stall_radius=r))
        assert (e.key, e.condition) == ("--stall", f"radius must be >= 0, got {r!r}")
    for t in (0.0, -1.0, math.nan, math.inf):
        e = _refusal(check_basin, fig12, dataclasses.replace(base, stall_time=t))
        assert (e.key, e.condition) == ("--stall", f"time must be > 0, got {t!r}")


def test_check_basin_dt_bounds_and_messages(fig12):
    base = BasinSettings(nx=1, ny=1, headings=1)
    t_final = fig12.sim.t_final  # 400
    for dt in (0.0, -0.1, t_final, t_final + 1, math.nan, math.inf, "0.1"):
        e = _refusal(check_basin, fig12, dataclasses.replace(base, dt=dt))
        assert (e.key, e.condition) == ("--dt", f"must be in (0, sim.t_final = 400), got {dt!r}")
    e = _refusal(check_basin, fig12, dataclasses.replace(base, dt=t_final / (MAX_STEPS + 1)))
    assert (e.key, e.condition) == ("--dt", "gives more than 1e+07 steps")
    # a subnormal step: t_final / dt overflows to inf (was an OverflowError from round(inf), not the option's error)
    for tiny in (5e-324, 1e-310):
        e = _refusal(check_basin, fig12, dataclasses.replace(base, dt=tiny))
        assert (e.key, e.condition) == ("--dt", "gives more than 1e+07 steps")
    # an integer step just inside (0, t_final) is taken, as a float; the rest of the scenario unchanged
    _, s = check_basin(fig12, dataclasses.replace(base, dt=399))
    assert type(s.sim.dt) is float and s.sim.dt == 399.0 and s.sim.steps == 1
    assert (s.sim.t_final, s.sim.tol) == (fig12.sim.t_final, fig12.sim.tol)
    assert dataclasses.replace(s, sim=fig12.sim) == fig12


def test_check_basin_refuses_a_receding_horizon_law(fig12):
    mpc = SimpleNamespace(law="mpc")
    e = _refusal(check_basin, mpc, BasinSettings())
    msg = "law 'mpc' does not run in the batch engine (a Function law does)"
    assert (e.key, e.condition) == ("SCENARIO", msg)
    e = _refusal(check_sweep, mpc, _sweep("K1=1:2:2"))
    assert (e.key, e.condition) == ("SCENARIO", msg)


# ---------------------------------------------------------------------------------------------------------------
# default_extent, headings, grid, stall exit


def test_default_extent_pads_the_start_target_and_chi_a_discs(fig12):
    # fig12: start (10, 10), target (0, 0), obstacles (3, 3), (8, 8), chi_a = 2:
    # x and y in {10, 0, 3 - 2, 8 - 2, 3 + 2, 8 + 2} -> [0, 10]; span 10; pad = max(chi_a, 0.1 span) = 2
    assert default_extent(fig12) == (-2.0, 12.0, -2.0, 12.0)
    # a start far up: y spans [0, 30] and decides the span (30); pad = max(2, 3) = 3, for x and y alike
    far = dataclasses.replace(fig12, start=(0.0, 30.0, 0.0))
    assert default_extent(far) == (-3.0, 13.0, -3.0, 33.0)
    # a start far left: x spans [-40, 10]; span 50, pad 5
    left = dataclasses.replace(fig12, start=(-40.0, 1.0, 0.0))
    assert default_extent(left) == (-45.0, 15.0, -5.0, 15.0)


def test_default_extent_without_obstacles_pads_by_a_tenth_of_at_least_one_metre():
    s = _scenario("fig06-start1")  # start (-0.4, 0), target (0, 0), no field: r = 0, span max(0.4, 0, 1) = 1
    assert default_extent(s) == (-0.4 - 0.1, 0.0 + 0.1, 0.0 - 0.1, 0.0 + 0.1)


def test_headings_are_equally_spaced_and_wrapped_to_minus_pi_pi():
    step = 2.0 * math.pi / 4
    assert headings(4).tolist() == [0.0, step, 2 * step, 3 * step - 2.0 * math.pi]
    assert headings(4)[2] == math.pi  # pi itself stays (the interval is (-pi, pi])
    assert headings(2).tolist() == [0.0, math.pi]
    assert headings(1).tolist() == [0.0]
    third = 2.0 * math.pi / 3
    assert headings(3).tolist() == [0.0, third, 2 * third - 2.0 * math.pi]


def test_basin_starts_are_heading_major_then_row_major_over_the_grid():
    st = BasinSettings(nx=3, ny=2, headings=2, extent=(0.0, 2.0, 10.0, 11.0))
    x, y = grid_axes(st)
    assert x.tolist() == [0.0, 1.0, 2.0] and y.tolist() == [10.0, 11.0]
    S = basin_starts(st)
    assert S.shape == (12, 3)
    for k, psi in enumerate([0.0, math.pi]):
        for j, yy in enumerate([10.0, 11.0]):
            for i, xx in enumerate([0.0, 1.0, 2.0]):
                assert S[k * 6 + j * 3 + i].tolist() == [xx, yy, psi]


def test_stall_settings_time_is_four_time_constants_capped_at_100_s_and_t_final(fig12):
    d = lambda radius, c, t: 1.05 * radius / (1.0 - math.exp(-c * t))  # noqa: E731
    # fig12: c = K1 u_max = 0.02 -> 4 / c = 200 s, capped at 100 s
    r, t, dist = stall_settings(fig12)
    assert (r, t) == (0.01, 100.0) and dist == pytest.approx(d(0.01, 0.02, 100.0), rel=1e-15)  # exp: last bit
    # positioning fig06: c = 4 * 0.05 = 0.2 -> 20 s (under the cap and t_final = 120)
    s6 = _scenario("fig06-start1")
    r, t, dist = stall_settings(s6, 0.5)
    assert (r, t) == (0.5, 20.0) and dist == pytest.approx(d(0.5, 0.2, 20.0), rel=1e-15)
    # a given time longer than the run: t_final
    assert stall_settings(s6, 0.5, 500.0)[1] == 120.0
    assert stall_settings(s6, 0.5, 7.0)[1] == 7.0
    # a given c (an ensemble's smallest K1 u_max): 4 / 0.5 = 8 s
    assert stall_settings(s6, 0.5, c=0.5)[1] == 8.0
    # a law without K1: c = 1 / 100 -> 400 s, capped at 100 s
    vil = _scenario("extra-villela")
    r, t, dist = stall_settings(vil)
    assert (r, t) == (0.01, 100.0) and dist == pytest.approx(d(0.01, 0.01, 100.0), rel=1e-15)
    assert all(type(v) is float for v in stall_settings(s6, 1, 7))


# ---------------------------------------------------------------------------------------------------------------
# the sweep's per-point metrics and start family


def test_point_metrics_by_hand():
    scen = [SimpleNamespace(robot=SimpleNamespace(u_max=0.2, omega_max=1.0)),
            SimpleNamespace(robot=SimpleNamespace(u_max=0.5, omega_max=2.0))]  # fmt: skip
    nan, inf = math.nan, math.inf
    runs = {
        "status": np.array([[1, 1, 0, 2], [0, 4, 3, 0]]),
        # point 0: the reached runs are 0 and 1 (t 3, 5); run 2 has a t_reach but did not reach
        "t_reach": np.array([[3.0, 5.0, 1.0, nan], [2.0, nan, nan, nan]]),
        "min_clearance": np.array([[2.0, inf, nan, 0.5], [nan, nan, nan, nan]]),
        # u at the limit (0.2) is not above it; 0.3 is; omega 1.5 > 1
        "max_abs_u": np.array([[0.1, 0.2, 0.3, 0.05], [0.5, 0.5, 0.25, 0.0]]),
        "max_abs_omega": np.array([[0.5, 1.0, 0.2, 1.5], [2.0, 1.0, 0.0, 0.0]]),
    }
    m = _point_metrics(runs, scen, (1, 2))
    assert set(m) == {"success_rate", "t_reach_median", "t_reach_worst", "min_clearance", "sat_u_peak",
                      "sat_omega_peak", "sat_runs_fraction"}  # fmt: skip
    assert all(v.shape == (1, 2) for v in m.values())
    assert m["success_rate"].tolist() == [[0.5, 0.0]]
    assert m["t_reach_median"][0, 0] == 4.0 and m["t_reach_worst"][0, 0] == 5.0
    assert np.isnan(m["t_reach_median"][0, 1]) and np.isnan(m["t_reach_worst"][0, 1])
    assert m["min_clearance"][0, 0] == 0.5 and np.isnan(m["min_clearance"][0, 1])
    assert m["sat_u_peak"].tolist() == [[0.3 / 0.2, 1.0]]
    assert m["sat_omega_peak"].tolist() == [[1.5, 1.0]]
    assert m["sat_runs_fraction"].tolist() == [[0.5, 0.0]]  # point 0: runs 2 (u) and 3 (omega); point 1: none


def test_point_metrics_median_of_an_odd_count_and_worst_is_the_largest():
    scen = [SimpleNamespace(robot=SimpleNamespace(u_max=1.0, omega_max=1.0))]
    runs = {"status": np.array([[1, 1, 1]]), "t_reach": np.array([[9.0, 1.0, 2.0]]),
            "min_clearance": np.array([[3.0, 1.0, 2.0]]), "max_abs_u": np.array([[0.0, 0.0, 0.0]]),
            "max_abs_omega": np.array([[0.0, 0.0, 2.0]])}  # fmt: skip
    m = _point_metrics(runs, scen, (1,))
    assert (m["success_rate"][0], m["t_reach_median"][0], m["t_reach_worst"][0]) == (1.0, 2.0, 9.0)
    assert m["min_clearance"][0] == 1.0 and m["sat_runs_fraction"][0] == 1 / 3 and m["sat_omega_peak"][0] == 2.0


def test_sweep_starts_put_the_scenarios_start_first_and_leave_out_starts_near_obstacles(fig12):
    one = dataclasses.replace(fig12, obstacles=fig12.obstacles[:1])  # the obstacle at (3, 3)
    st = SweepSettings(params=(), starts=(3, 3, 1), extent=(2.0, 4.0, 2.0, 4.0))
    grid = [[x, y, 0.0] for y in (2.0, 3.0, 4.0) for x in (2.0, 3.0, 4.0)]
    start = [list(fig12.start)]
    # no chi_b: every grid start kept
    assert sweep_starts(one, st, math.nan).tolist() == start + grid
    # 1.05 chi_b = 1.05: the centre (distance 0) and the four edge middles (distance 1) go, the corners (sqrt 2) stay
    corners = [[2.0, 2.0, 0.0], [4.0, 2.0, 0.0], [2.0, 4.0, 0.0], [4.0, 4.0, 0.0]]
    assert sweep_starts(one, st, 1.0).tolist() == start + corners
    # 1.05 chi_b = 0.99 < 1: only the centre goes
    assert sweep_starts(one, st, 0.99 / 1.05).tolist() == start + [g for g in grid if g[:2] != [3.0, 3.0]]
    # two headings: heading-major
    st2 = dataclasses.replace(st, starts=(3, 3, 2))
    S = sweep_starts(one, st2, 1.0)
    assert S.tolist() == start + corners + [[c[0], c[1], math.pi] for c in corners]


# ---------------------------------------------------------------------------------------------------------------
# the memory estimate (BYTES_BASE + runs (BYTES_PER_RUN + per-run extra), refused above 3/4 of the machine's)


def _at_the_edge(monkeypatch, runs: int, extra: int = 0) -> int:
    """Set BYTES_BASE so that the estimate for ``runs`` is 3 · 2**28 = 3/4 of 2**30 exactly; the machine: 2**30."""
    from wheelbot_cas.sim.ensembles import runner

    need = 3 * 2**28
    monkeypatch.setattr(runner, "BYTES_BASE", need - runs * (runner.BYTES_PER_RUN + extra))
    monkeypatch.setattr(runner, "machine_memory", lambda: 2**30)
    return need


def test_check_memory_allows_exactly_three_quarters_and_refuses_above(monkeypatch):
    from wheelbot_cas.sim.ensembles import runner

    need = _at_the_edge(monkeypatch, 10, 8)
    assert runner.check_memory("--x", 10, per_run_extra=8) == need
    monkeypatch.setattr(runner, "machine_memory", lambda: 2**30 - 4)  # 3/4 of it: need - 3
    e = _refusal(runner.check_memory, "--x", 10, per_run_extra=8)
    msg = (f"asks for 10 closed-loop runs: about {need / 2**30:.3g} GiB of memory, more than 3/4 of this machine's "
           f"{(2**30 - 4) / 2**30:.3g} GiB (nothing run, nothing written)")  # fmt: skip
    assert (e.key, e.condition) == ("--x", msg)
    e = _refusal(runner.check_memory, "--y", 12_345, per_run_extra=8)
    assert e.key == "--y" and e.condition.startswith("asks for 12,345 closed-loop runs: about ")


def test_machine_memory_is_the_physical_memory():
    import os

    from wheelbot_cas.sim.ensembles import runner

    assert runner.machine_memory() == os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def test_basin_memory_estimate_counts_grid_times_headings_runs(monkeypatch, fig12):
    st = BasinSettings(nx=2, ny=3, headings=2)  # 12 runs
    _at_the_edge(monkeypatch, 12)
    check_basin(fig12, st)
    _at_the_edge(monkeypatch, 11)  # one run fewer fits exactly: 12 is above
    e = _refusal(check_basin, fig12, st)
    assert e.key == "--grid" and e.condition.startswith("asks for 12 closed-loop runs")


def test_sweep_memory_estimate_counts_each_points_starts_plus_its_own_start(monkeypatch, fig12):
    from wheelbot_cas.sim.problem import build_problem

    n_p = build_problem(fig12).param_vector().size
    st = _sweep("K1=1:2:2", "Ks=1:3:3", starts=(2, 3, 1))  # 6 points x (2 * 3 * 1 + 1) = 42 runs
    _at_the_edge(monkeypatch, 42, 8 * n_p)
    check_sweep(fig12, st)
    _at_the_edge(monkeypatch, 41, 8 * n_p)
    e = _refusal(check_sweep, fig12, st)
    assert e.key == "--param" and e.condition.startswith("asks for 42 closed-loop runs")
    _at_the_edge(monkeypatch, 42, 8 * n_p - 1)  # the per-run parameter row (8 bytes per parameter) counts
    e = _refusal(check_sweep, fig12, st)
    assert e.key == "--param"


def test_simd_is_refused_for_a_scenario_with_a_plant_and_not_checked_without_simd(fig12):
    from wheelbot_cas.config.plant import PlantSettings
    from wheelbot_cas.sim.ensembles.runner import check_simd

    plant = dataclasses.replace(fig12, plant=PlantSettings(saturate=True))
    assert check_simd([plant], False) is None
    e = _refusal(check_simd, [fig12, plant], True)
    msg = "scenario 'fig12-two-obstacles' has a [plant]: a plant runs on the scalar driver only (run without --simd)"
    assert (e.key, e.condition) == ("--simd", msg)
    e = _refusal(check_basin, plant, BasinSettings(nx=1, ny=1, headings=1, single=True))
    assert (e.key, e.condition) == ("--simd", msg)
    e = _refusal(check_sweep, plant, _sweep("K1=1:2:2", single=True))
    assert (e.key, e.condition) == ("--simd", msg)


# ---------------------------------------------------------------------------------------------------------------
# critical points on a crafted potential with hand-known critical points


def _toy_problem(V_of, centre=(0.0, 0.5)):
    """A Problem whose law outputs V(q − c) and its gradient, c a parameter input (so P reaches every seed)."""
    import casadi as ca

    from wheelbot_cas.sim.problem import Problem

    q, c = ca.SX.sym("q", 3), ca.SX.sym("c", 2)
    V = V_of(q[0] - c[0], q[1] - c[1])
    law = ca.Function("toy", [q, c], [V, ca.gradient(V, q[:2])], ["q", "c"], ["V", "grad_V"])
    return Problem(SimpleNamespace(law="toy"), law, {"c": np.array(centre)}, 0)


def _double_well(x, y):
    # (x^2 - 1)^2 + 2 y^2: minima at x = ±1 (V 0, Hessian diag(8, 4): det 32, trace 12), a saddle at x = 0
    # (V 1, Hessian diag(-4, 4): det -16, trace 0); here shifted by c = (0, 0.5)
    return (x**2 - 1) ** 2 + 2 * y**2


def test_critical_points_of_a_double_well_by_hand():
    from wheelbot_cas.sim.ensembles.critical import critical_points

    pts = critical_points(_toy_problem(_double_well), (-2.0, 2.0, -2.0, 2.0), seeds=8, iterations=60)
    # one row of merge cells (y = 0.5): ordered by x
    assert [p.kind for p in pts] == ["minimum", "saddle", "minimum"]
    want = [(-1.0, 0.0, 32.0, 12.0), (0.0, 1.0, -16.0, 0.0), (1.0, 0.0, 32.0, 12.0)]
    for p, (x, V, det, tr) in zip(pts, want, strict=True):
        assert p.x == pytest.approx(x, abs=1e-12) and p.y == pytest.approx(0.5, abs=1e-12)
        assert p.V == pytest.approx(V, abs=1e-12)
        assert p.det == pytest.approx(det, rel=1e-9) and p.trace == pytest.approx(tr, abs=1e-9)
        assert 0.0 <= p.grad_norm <= 1e-9
        assert p.as_dict() == {"x": p.x, "y": p.y, "kind": p.kind, "V": p.V, "grad_norm": p.grad_norm, "det": p.det,
                               "trace": p.trace}  # fmt: skip
        assert all(type(v) is float for k, v in p.as_dict().items() if k != "kind")


def test_critical_points_maximum_and_the_extent_edge_inclusive():
    from wheelbot_cas.sim.ensembles.critical import critical_points

    # -((x - 1)^2 + 3 (y - 0.5)^2): a maximum at c = (1, 0.5), Hessian diag(-2, -6): det 12, trace -8
    pb = _toy_problem(lambda x, y: -(x**2 + 3 * y**2), centre=(1.0, 0.5))
    (p,) = critical_points(pb, (-3.0, 3.0, -3.0, 3.0), seeds=4)
    assert (p.kind, p.x, p.y) == ("maximum", 1.0, 0.5)  # Newton on a quadratic lands on it exactly
    assert p.det == 12.0 and p.trace == -8.0 and p.V == 0.0 and p.grad_norm == 0.0
    # the extent's edges belong to it: x = 1 = xmax, y = 0.5 = ymin
    assert len(critical_points(pb, (-3.0, 1.0, 0.5, 3.0), seeds=4)) == 1
    assert len(critical_points(pb, (1.0, 3.0, -3.0, 0.5), seeds=4)) == 1
    assert critical_points(pb, (-3.0, np.nextafter(1.0, 0.0), -3.0, 3.0), seeds=4) == []
    assert critical_points(pb, (-3.0, 3.0, np.nextafter(0.5, 1.0), 3.0), seeds=4) == []
    assert critical_points(pb, (np.nextafter(1.0, 2.0), 3.0, -3.0, 3.0), seeds=4) == []
    assert critical_points(pb, (-3.0, 3.0, -3.0, np.nextafter(0.5, 0.0)), seeds=4) == []


def test_critical_points_of_a_degenerate_potential_stay_at_their_seeds():
    from wheelbot_cas.sim.ensembles.critical import critical_points, newton_step

    pb = _toy_problem(lambda x, y: x**2, centre=(0.0, 0.0))  # Hessian diag(2, 0): singular everywhere
    step = newton_step(pb.law)
    q_next, g = step(np.array([0.3, 0.7]), pb.param_vector())
    assert np.array(q_next).ravel().tolist() == [0.3, 0.7] and float(g) == 0.6  # no move; |grad| = |2 x|
    pts = critical_points(pb, (-1.0, 1.0, -1.0, 1.0), seeds=3)  # seeds on x = 0 have grad 0: three points
    assert [(p.x, p.y, p.kind, p.det) for p in pts] == [(0.0, -1.0, "degenerate", 0.0), (0.0, 0.0, "degenerate", 0.0),
                                                        (0.0, 1.0, "degenerate", 0.0)]  # fmt: skip


def test_newton_step_is_damped_to_max_step():
    from wheelbot_cas.sim.ensembles.critical import newton_step

    pb = _toy_problem(lambda x, y: x**2 + y**2, centre=(10.0, 0.0))  # the full Newton step from 0 is (10, 0)
    p = pb.param_vector()
    q, g = newton_step(pb.law)(np.array([0.0, 0.0]), p)
    assert np.array(q).ravel().tolist() == pytest.approx([0.5, 0.0], abs=1e-15) and float(g) == 20.0
    q, _ = newton_step(pb.law, 2.0)(np.array([0.0, 0.0]), p)
    assert np.array(q).ravel().tolist() == pytest.approx([2.0, 0.0], abs=1e-15)
    q, _ = newton_step(pb.law)(np.array([9.75, 0.0]), p)  # within max_step: the whole step
    assert np.array(q).ravel().tolist() == [10.0, 0.0]


def test_critical_points_need_a_potential():
    from wheelbot_cas.sim.ensembles.critical import critical_points
    from wheelbot_cas.sim.problem import build_problem

    with pytest.raises(ValueError) as err:
        critical_points(build_problem(_scenario("fig06-start1")), (0.0, 1.0, 0.0, 1.0))
    assert str(err.value) == "law 'positioning' has no potential (no grad_V output)"


# ---------------------------------------------------------------------------------------------------------------
# sweep points and their constraint margins


def test_a_sweep_point_that_is_no_scenario_names_the_point_and_the_violated_key(fig12):
    from wheelbot_cas.config.scenario import ScenarioError
    from wheelbot_cas.sim.ensembles.sweep import sweep_points

    with pytest.raises(ScenarioError) as why:  # the scenario's own error for chi_b = 3 > chi_a = 2
        dataclasses.replace(fig12.field, chi_b=3.0)
    e = _refusal(sweep_points, fig12, (parse_param("K1=0.1:0.2:2"), parse_param("chi_b=1:3:2")))
    assert e.key == "--param"
    assert (
        e.condition == f"the point K1 = 0.1, chi_b = 3 is not a valid scenario: [{why.value.key}] {why.value.condition}"
    )


def test_sweep_points_first_parameter_slowest_and_each_value_in_its_place(fig12):
    from wheelbot_cas.sim.ensembles.sweep import sweep_points

    pts, scen = sweep_points(
        fig12, (parse_param("u_max=0.1:0.2:2"), parse_param("n=1:2:2"), parse_param("beta=50:60:2"))
    )
    assert pts == [{"u_max": u, "n": n, "beta": b} for u in (0.1, 0.2) for n in (1.0, 2.0) for b in (50.0, 60.0)]
    for p, s in zip(pts, scen, strict=True):
        assert s.robot.u_max == p["u_max"] and s.robot.omega_max == fig12.robot.omega_max
        assert s.field.n == int(p["n"]) and type(s.field.n) is int and s.field.beta == p["beta"]
        assert all(o.beta == p["beta"] and o.delta == fig12.obstacles[0].delta for o in s.obstacles)
        assert s.gains == fig12.gains and s.start == fig12.start


def test_constraint_margins_are_the_registrys_margins_at_each_point():
    from wheelbot_cas.sim.ensembles.sweep import _constraint_margins, sweep_points

    s6 = _scenario("fig06-start1")  # positioning: (11) u_max K1 < Kp and Kp + sqrt(Ki) pi < omega_max
    _, scen = sweep_points(s6, (parse_param("Kp=0.5:0.75:2"),))
    m = _constraint_margins(scen)
    assert list(m) == ["(11) u_max*K1 < Kp", "(11) Kp + sqrt(Ki)*pi < omega_max"]
    # margins > 0 where the constraint holds: Kp - u_max K1 = Kp - 0.2; omega_max - Kp - sqrt(Ki) pi
    np.testing.assert_allclose(m["(11) u_max*K1 < Kp"], [0.5 - 0.2, 0.75 - 0.2], rtol=1e-14)
    r = math.sqrt(7e-5) * math.pi
    np.testing.assert_allclose(m["(11) Kp + sqrt(Ki)*pi < omega_max"], [1 - 0.5 - r, 1 - 0.75 - r], rtol=1e-14)


def test_basin_settings_count_grid_times_headings_runs():
    assert BasinSettings(nx=3, ny=5, headings=7).runs == 105
    assert BasinSettings().runs == 64 * 64 * 4
