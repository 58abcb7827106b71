"""Theorem 1's sampled family: each unit-cube coordinate drives the value it is named after (verify/search.py).

Issue 17 item 5 (a survivor of the session-8 sample: ω_max drawn from the Ki coordinate, so ω_max and Ki were
one random number and the ω_max coordinate did nothing; every marginal range still held). The family's
``coordinates`` name the columns of U and its ``ranges`` say "omega_max": "Kp·(1.02 … 4), uniform".
"""

import numpy as np
import pytest

from wheelbot_cas.verify import search

COORD = search.THM1.coordinates


def _values(**cols):
    """The family's values at U = 1/2 in every coordinate except those given (by coordinate name)."""
    U = np.full((1, search.THM1.dim), 0.5)
    for name, u in cols.items():
        U[:, COORD.index(name)] = u
    return {k: float(v[0]) for k, v in search.theorem1_runs(U).values.items()}


@pytest.mark.parametrize(("u", "ratio"), [(0.0, 1.02), (0.25, 1.765), (1.0, 4.0)])
def test_omega_max_is_its_own_coordinate_over_kp_times_1_02_to_4(u, ratio):
    assert search.THM1.ranges["omega_max"] == "Kp·(1.02 … 4), uniform"
    v = _values(omega_max=u)
    assert v["omega_max"] / v["Kp"] == pytest.approx(ratio, rel=1e-14)  # 1.02 + u·(4 − 1.02)


def test_each_coordinate_moves_only_the_values_that_depend_on_it():
    """Moving one coordinate of U changes the values its range names, and no other: ω_max (and Ki, whose upper
    end is 0.98·((ω_max − Kp)/π)²) for the ω_max coordinate, Ki alone for the Ki coordinate."""
    base = _values()
    depends = {"omega_max": {"omega_max", "Ki"}, "Ki": {"Ki"}, "u_max": {"u_max", "K1"}, "f": {"K1"}}
    for coord, names in depends.items():
        moved = _values(**{coord: 0.9})
        changed = {k for k in base if moved[k] != base[k]}
        assert changed == names, coord


def test_a_theorem1_failure_with_z0_is_confirmed_from_that_z0():
    """A start with z(0) ≠ 0 (not a scenario key) is confirmed by the vm integrator from (x, y, ψ, z0): the
    confirmation states that z0 and the final distance of that run (issue 17 item 5: ``_confirm_z``'s evidence
    had no test; a mutant writing z0 = None survived)."""
    U = np.full((1, search.THM1.dim), 0.5)
    U[:, COORD.index("z0_kind")] = 0.9  # ≥ 0.25: z(0) ≠ 0
    U[:, COORD.index("z0")] = 0.8
    run = search.theorem1_runs(U)
    z0 = run.starts[0, 3]
    assert z0 != 0.0
    o = search.SearchOutcome(
        status=np.array([4]), min_clearance=np.array([np.nan]), final_distance=np.array([1.0]),
        t_reach=np.array([np.nan]), steps=np.array([20]),
    )  # fmt: skip
    s, conf = search._confirm(run, 0, o, "z0-run")
    assert s is None  # no scenario can hold z(0)
    assert conf["z0"] == search.checkers.num(z0)
    t_final = (20 + 1) * search.THM1.dt
    samples = search.integrate_from(search.run_scenario(run, 0, "again", t_final=t_final), run.starts[0])
    d = float(np.hypot(samples[0, -1], samples[1, -1]))
    assert conf["vm_final_distance"] == search.checkers.num(d)
    assert conf["confirmed"] is (d > search.THM1.tol)
