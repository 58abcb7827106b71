"""The search families sample the ranges they state (``Family.ranges``, shown in the evidence; verify/search.py).

Issue 17 item 5 (a survivor of the session-7 sample: δ's upper end 10 → 11 went unnoticed). The family's
``ranges`` say "per obstacle, log-uniform [1, 1000]" for β and "[0.1, 10]" for δ; a log-uniform draw maps the
unit coordinate u to lo·(hi/lo)^u, so u = 0, 1/2, 1 give lo, √(lo·hi), hi: δ = 0.1, 1, 10 and β = 1, √1000, 1000.

Session 19 (issue 17): seed 11's mutant theorem2_runs 12 drew Theorem 2's switch order n = 1 always while the family
states "n: {1, 2, 3}, uniform"; it survived the whole verify selection. Each check here reads the stated range from
the family's own words (so a changed text fails as well as a changed map) and tests the sample statistically: every
value inside the range, its ends reached, and the distribution's shape (uniform or log-uniform: a quarter of the
sample in each quarter of the range, in the log for log-uniform ones). With M = 6000 points a quarter's share has a
standard deviation of 0.0056; the tolerance 0.03 is more than 5 of them (the seed is fixed: the test is
deterministic, and a correct map passes with any seed at that margin).
"""

import math
import re

import numpy as np
import pytest

from wheelbot_cas.verify import search

M = 6000
SHARE_TOL = 0.03


@pytest.fixture(scope="module")
def thm2():
    return search.theorem2_runs(np.random.default_rng(19).random((M, search.THM2.dim)))


@pytest.fixture(scope="module")
def thm1():
    return search.theorem1_runs(np.random.default_rng(19).random((M, search.THM1.dim)))


def _stated(family, key, pattern):
    """The numbers of ``pattern`` (a regex with groups) in the family's stated range ``key``."""
    text = family.ranges[key]
    hit = re.search(pattern, text)
    assert hit, f"{family.name}: range {key!r} = {text!r} does not state {pattern!r}"
    return [float(g) for g in hit.groups()]


def _assert_spread(x, lo, hi, log, what):
    """``x`` lies in [lo, hi], comes within 2 % of both ends, and a quarter of it lies in each quarter of the range
    (of log x for a log-uniform range)."""
    x = np.asarray(x, float).ravel()
    slack = 1e-12 * max(abs(lo), abs(hi))
    assert np.all(x >= lo - slack) and np.all(x <= hi + slack), (what, x.min(), x.max(), lo, hi)
    w = (np.log(x / lo) / math.log(hi / lo)) if log else (x - lo) / (hi - lo)
    assert w.min() < 0.02 and w.max() > 0.98, (what, w.min(), w.max())
    _assert_quarters(w, what)


def _assert_quarters(w, what):
    """A quarter of ``w`` (positions in [0, 1]) lies in each quarter of [0, 1]."""
    shares = np.histogram(w, bins=4, range=(0.0, 1.0))[0] / w.size
    assert np.all(np.abs(shares - 0.25) < SHARE_TOL), (what, shares)


def _assert_uniform_choice(k, values, what):
    k = np.asarray(k)
    assert set(np.unique(k).tolist()) == set(values), (what, np.unique(k))
    shares = np.array([np.mean(k == v) for v in values])
    assert np.all(np.abs(shares - 1.0 / len(values)) < SHARE_TOL), (what, shares)


def test_theorem2_switch_order_and_obstacle_count_are_uniform_on_one_to_three(thm2):
    n_set = _stated(search.THM2, "n", r"\{(\d), (\d), (\d)\}.*uniform")
    m_set = _stated(search.THM2, "obstacles", r"(\d), (\d) or (\d), uniform")
    _assert_uniform_choice(thm2.values["n"], [int(v) for v in n_set], "n")
    _assert_uniform_choice(thm2.values["m"], [int(v) for v in m_set], "m")
    # the two are drawn from different coordinates: every pair occurs
    pairs = set(zip(thm2.values["n"].tolist(), thm2.values["m"].tolist(), strict=True))
    assert len(pairs) == 9


@pytest.mark.parametrize(
    ("key", "value", "pattern"),
    [
        ("chi_b", lambda v: v["chi_b"], r"log-uniform \[([\d.]+), ([\d.]+)\] m"),
        ("chi_a", lambda v: v["chi_a"] / v["chi_b"] - 1.0, r"r log-uniform \[([\d.]+), ([\d.]+)\]"),
        ("u_max", lambda v: v["u_max"], r"log-uniform \[([\d.]+), ([\d.]+)\] m/s"),
        ("K1", lambda v: v["K1"] * v["u_max"], r"c log-uniform \[([\d.]+), ([\d.]+)\]/s"),
        ("Ks", lambda v: v["Ks"], r"log-uniform \[([\d.]+), ([\d.]+)\]"),
    ],
)
def test_theorem2_continuous_parameters_are_log_uniform_on_their_stated_ranges(thm2, key, value, pattern):
    lo, hi = _stated(search.THM2, key, pattern)
    _assert_spread(value(thm2.values), lo, hi, log=True, what=key)


@pytest.mark.parametrize(
    ("key", "pattern"), [("beta", r"\[([\d.]+), ([\d.]+)\]"), ("delta", r"\[([\d.]+), ([\d.]+)\]")]
)
def test_theorem2_obstacle_weights_are_log_uniform_per_used_obstacle(thm2, key, pattern):
    lo, hi = _stated(search.THM2, key, pattern)
    assert "log-uniform" in search.THM2.ranges[key]
    v = thm2.values
    used = np.arange(3)[None, :] < v["m"][:, None]
    for j in range(3):  # each obstacle slot by itself: a slot copying another would still spread
        _assert_spread(v[key][used[:, j], j], lo, hi, log=True, what=f"{key}[{j}]")


def test_theorem2_omega_max_is_the_stated_bound(thm2):
    v = thm2.values
    assert "omega_max = max(1, c)" in search.THM2.ranges["K1"]
    np.testing.assert_array_equal(v["omega_max"], np.maximum(1.0, v["K1"] * v["u_max"]))


def _geometry(run):
    """Per run and used obstacle: its distance along the start–target line from the target, and its lateral
    offset from that line (signed)."""
    v = run.values
    x0, y0 = run.starts[:, 0], run.starts[:, 1]
    r0 = np.hypot(x0, y0)
    ex, ey = x0 / r0, y0 / r0
    along = v["ox"] * ex[:, None] + v["oy"] * ey[:, None]
    lateral = -v["ox"] * ey[:, None] + v["oy"] * ex[:, None]
    used = np.arange(3)[None, :] < v["m"][:, None]
    return along, lateral, used


def test_theorem2_first_obstacle_distance_and_the_others_follow_the_stated_ranges(thm2):
    lo, k, hi = _stated(search.THM2, "D", r"log-uniform \[max\((\d+), ([\d.]+)·chi_a\), (\d+)\] m")
    along, _, used = _geometry(thm2)
    d_min = np.maximum(lo, k * thm2.values["chi_a"])
    D1 = along[:, 0]
    assert np.all(D1 >= d_min * (1 - 1e-9)) and np.all(D1 <= hi * (1 + 1e-9))
    # log-uniform on [d_min, 200]: the position in the log of its own range is uniform
    _assert_quarters(np.log(D1 / d_min) / np.log(hi / d_min), "D1")
    lo_f, hi_f = _stated(search.THM2, "D", r"D1·\(([\d.]+) … ([\d.]+)\)")
    for j in (1, 2):
        u = used[:, j]
        ratio = along[u, j] / D1[u]
        free = along[u, j] > d_min[u] * (1 + 1e-9)  # not raised to the floor "at least 1.05·chi_a"
        assert np.all(along[u, j] >= d_min[u] * (1 - 1e-9))
        assert np.all(ratio[free] >= lo_f * (1 - 1e-9)) and np.all(ratio <= hi_f * (1 + 1e-9))
        assert ratio[free].min() < lo_f + 0.02 and ratio.max() > hi_f - 0.02


def test_theorem2_lateral_offsets_and_headings_follow_the_stated_kinds(thm2):
    text = search.THM2.ranges["lateral"]
    p0, p_small = (float(x) / 100 for x in re.search(r"0 for (\d+) %.*for (\d+) %", text).groups())
    small, large = (float(x) for x in re.search(r"±\(0 … ([\d.]+)·chi_b\).*±\(0 … ([\d.]+)·chi_a\)", text).groups())
    _, lateral, used = _geometry(thm2)
    v = thm2.values
    lat = np.where(used, np.abs(lateral), 0.0).max(axis=1)  # the run's largest offset
    scale = 1e-9 * (1.0 + np.abs(np.where(used, np.hypot(v["ox"], v["oy"]), 0.0)).max(axis=1))
    collinear = lat <= scale
    in_small = ~collinear & (lat <= small * v["chi_b"] * (1 + 1e-9))
    assert abs(np.mean(collinear) - p0) < SHARE_TOL, np.mean(collinear)
    # the small kind's offsets are all within 0.05·chi_b; the large kind's reach 1.5·chi_a (rarely below 0.05·chi_b)
    assert np.all(lat <= large * v["chi_a"] * (1 + 1e-9))
    assert abs(np.mean(in_small) - p_small) < 2 * SHARE_TOL, np.mean(in_small)
    assert (lat / v["chi_a"]).max() > large - 0.05
    # collinear runs head at the target; the others' headings are uniform on [−π, π)
    x0, y0, psi0 = thm2.starts[:, 0], thm2.starts[:, 1], thm2.starts[:, 2]
    assert "collinear runs: at the target" in search.THM2.ranges["start"]
    heading_error = np.angle(np.exp(1j * (psi0 - np.arctan2(-y0, -x0))))
    assert np.all(np.abs(heading_error[collinear]) < 1e-9)
    _assert_spread(psi0[~collinear], -math.pi, math.pi, log=False, what="psi0")


def test_theorem1_parameters_follow_the_stated_ranges(thm1):
    v, fam = thm1.values, search.THM1
    lo, hi = _stated(fam, "Kp", r"log-uniform \[([\d.]+), ([\d.]+)\]")
    _assert_spread(v["Kp"], lo, hi, log=True, what="Kp")
    lo, hi = _stated(fam, "u_max", r"log-uniform \[([\d.]+), ([\d.]+)\] m/s")
    _assert_spread(v["u_max"], lo, hi, log=True, what="u_max")
    lo, hi = _stated(fam, "omega_max", r"Kp·\(([\d.]+) … ([\d.]+)\), uniform")
    _assert_spread(v["omega_max"] / v["Kp"], lo, hi, log=False, what="omega_max/Kp")
    lo, hi = _stated(fam, "K1", r"f log-uniform \[max\(([\d.]+), [\d.]+/Kp\), ([\d.]+)\]")
    f = v["K1"] * v["u_max"] / v["Kp"]
    f_lo = np.maximum(lo, lo / v["Kp"])
    assert np.all(f >= f_lo * (1 - 1e-9)) and np.all(f <= hi * (1 + 1e-9))
    assert np.all(v["K1"] * v["u_max"] >= lo * (1 - 1e-9))  # "K1·u_max ≥ 0.02/s"
    k_hi = 0.98 * ((v["omega_max"] - v["Kp"]) / math.pi) ** 2
    assert np.all(v["Ki"] > 0) and np.all(v["Ki"] <= k_hi * (1 + 1e-9))
    assert np.all(v["Kp"] + np.sqrt(v["Ki"]) * math.pi < v["omega_max"])  # the stated consequence
    lo, hi = _stated(fam, "d0", r"log-uniform \[([\d.]+), ([\d.]+)\] m")
    x0, y0, psi0, z0 = thm1.starts.T
    _assert_spread(np.hypot(x0, y0), lo, hi, log=True, what="d0")
    _assert_spread(np.arctan2(y0, x0), -math.pi, math.pi, log=False, what="bearing")
    _assert_spread(psi0, -math.pi, math.pi, log=False, what="psi0")


def test_theorem1_integrator_start_is_zero_for_a_quarter_and_inside_the_stated_band(thm1):
    v = thm1.values
    text = search.THM1.ranges["z0"]
    assert "0 for a quarter of the runs" in text
    (frac,) = (float(x) for x in re.search(r"±([\d.]+)·\(Kp − K1·u_max\)", text).groups())
    z0 = thm1.starts[:, 3]
    zero = z0 == 0.0
    assert abs(np.mean(zero) - 0.25) < SHARE_TOL, np.mean(zero)
    band = frac * (v["Kp"] - v["K1"] * v["u_max"])
    s = v["Ki"][~zero] * z0[~zero] / band[~zero]  # uniform on [−1, 1]
    _assert_spread(s, -1.0, 1.0, log=False, what="Ki·z0 / band")


@pytest.mark.parametrize("u_ki", [0.0, 0.5, 1.0])
def test_theorem1_corner_of_smallest_heading_margin_stays_inside_eq11(u_ki):
    """Session 19: at Kp = 0.05 and omega_max = 1.02·Kp the Ki range's upper end 0.98·((omega_max − Kp)/π)² is
    about 2.5e-7, below the old fixed low end 1e-6: the log-uniform range was inverted and 5 of 6000 sampled runs had
    Kp + √Ki·π > omega_max, outside (11) (a "counterexample" there refutes nothing). Every Ki of that corner is inside
    now, and the map's Run refuses a run outside the hypothesis."""
    U = np.full((1, search.THM1.dim), 0.5)
    U[0, 0], U[0, 3], U[0, 4] = 0.0, 0.0, u_ki
    v = search.theorem1_runs(U).values
    assert v["Kp"][0] == pytest.approx(0.05) and v["omega_max"][0] == pytest.approx(0.051)
    assert v["Kp"][0] + math.sqrt(v["Ki"][0]) * math.pi < v["omega_max"][0]
    assert 0 < v["K1"][0] * v["u_max"][0] < v["Kp"][0]


@pytest.mark.parametrize(
    ("law", "key", "value", "constraint"),
    [
        ("positioning", "Ki", 1.0, r"\(11\) Kp \+ sqrt\(Ki\)\*pi < omega_max"),
        ("positioning", "K1", 1e6, r"\(11\) u_max\*K1 < Kp"),
        ("avoidance", "K1", 1e6, r"\(25\) K1\*u_max <= omega_max"),
    ],
)
def test_a_run_outside_its_theorems_hypothesis_is_refused(law, key, value, constraint):
    family, make = (search.THM1, search.theorem1_runs) if law == "positioning" else (search.THM2, search.theorem2_runs)
    run = make(np.random.default_rng(3).random((5, family.dim)))
    values = {k: np.array(v, copy=True) for k, v in run.values.items()}
    values[key][3] = value
    with pytest.raises(RuntimeError, match=rf"family {family.name}: 1 of 5 runs violate {constraint} .*U = \["):
        search.Run(family, run.U, values, run.starts, run.horizon)
    search.Run(family, run.U, run.values, run.starts, run.horizon)  # the map's own values pass


@pytest.mark.parametrize(("u", "delta", "beta"), [(0.0, 0.1, 1.0), (0.5, 1.0, math.sqrt(1000.0)), (1.0, 10.0, 1000.0)])
def test_obstacle_parameters_cover_their_stated_log_uniform_ranges(u, delta, beta):
    assert search.THM2.ranges["delta"] == "per obstacle, log-uniform [0.1, 10]"
    assert search.THM2.ranges["beta"] == "per obstacle, log-uniform [1, 1000]"
    v = search.theorem2_runs(np.full((2, search.THM2.dim), u)).values
    assert v["delta"].shape == (2, 3) and v["beta"].shape == (2, 3)
    assert np.allclose(v["delta"], delta, rtol=1e-12) and np.allclose(v["beta"], beta, rtol=1e-12)


def test_random_draws_stay_inside_the_ranges():
    v = search.theorem2_runs(np.random.default_rng(2).random((500, search.THM2.dim))).values
    assert v["delta"].min() >= 0.1 and v["delta"].max() <= 10.0
    assert v["beta"].min() >= 1.0 and v["beta"].max() <= 1000.0


@pytest.mark.parametrize(
    ("family", "make", "reads"),
    [
        (
            search.THM2,
            search.theorem2_runs,
            {
                "n": "n", "m": "m", "chi_b": "chi_b", "u_max": "u_max", "Ks": "Ks",
                "beta[0]": "beta1", "beta[1]": "beta2", "beta[2]": "beta3",
                "delta[0]": "delta1", "delta[1]": "delta2", "delta[2]": "delta3",
            },
        ),
        (search.THM1, search.theorem1_runs, {"Kp": "Kp", "u_max": "u_max"}),
    ],
    ids=["theorem2", "theorem1"],
)  # fmt: skip
def test_each_parameter_reads_its_own_coordinate(family, make, reads):
    """A parameter drawn by itself from one unit-cube coordinate (the family's ``coordinates`` names them) changes
    when that coordinate moves and stays when any other moves: the sample is uniform in the cube, so the stated
    ranges are drawn independently (seed 11's theorem2_runs 81 drew Ks from D1's coordinate: Ks's own range was
    still right, but Ks and the obstacle distance moved together and Ks's coordinate did nothing)."""
    U0 = np.random.default_rng(7).random((50, family.dim))

    def value(run, key):
        name, _, j = key.partition("[")
        v = run.values[name]
        return v[:, int(j[:-1])] if j else v

    base = make(U0)
    for k, coordinate in enumerate(family.coordinates):
        U = U0.copy()
        U[:, k] = (U[:, k] + 0.5) % 1.0  # another third of [0, 1) for a three-way choice
        moved = make(U)
        for key, own in reads.items():
            changed = value(moved, key) != value(base, key)
            if coordinate == own:
                assert changed.all(), (key, coordinate)
            else:
                assert not changed.any(), (key, coordinate)
