"""Theorem 2's claims (verify/claims/avoidance.py) on crafted runs and searches, and their systematic starts.

Issue 17 item 5: the Theorem 2 claims simulate 21 runs and search a family; only the byte-compared audit ran
them. Here a context hands them crafted runs and a crafted search result, and the tests assert how the claims
combine them (the paper's Theorem 2: convergence is refuted by a stall, collision-freedom by a run closer than
χ_b; each claim keeps only the search's counterexamples of its own kind). The systematic starts are checked
against the geometry their docstring states (a ring of radius 10 about the target off the obstacle's diagonal,
the line through target and obstacle, starts inside the band χ_b < χ < χ_a, Fig. 12's two obstacles).
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from wheelbot_cas.config.scenario import load_scenario
from wheelbot_cas.verify import checkers, search
from wheelbot_cas.verify.claims import avoidance, common


@pytest.fixture(scope="module")
def starts():
    return avoidance.thm2_scenarios()


def test_thm2_starts_ring_line_band_and_two_obstacles(starts):
    names = [s.name for s in starts]
    assert names == (
        ["fig10-avoidance"]
        + [f"thm2-ring{k}" for k in range(8)]
        + ["thm2-symmetric", "thm2-symmetric-far"]
        + [f"thm2-band{k}" for k in range(6)]
        + ["fig12-two-obstacles"]
        + [f"thm2-two{k}" for k in range(3)]
    )
    assert starts[0] == load_scenario("fig10-avoidance") and starts[17] == load_scenario("fig12-two-obstacles")
    for s in starts[1:17] + starts[18:]:
        assert (s.sim.t_final, s.sim.dt) == (300.0, 0.02)
    ox, oy = common.OBSTACLE
    diagonal = math.atan2(oy, ox)  # the obstacle at (4, 4): bearing π/4 from the target
    ring = starts[1:9]
    bearings = []
    for s in ring:
        x0, y0, psi0 = s.start
        assert math.hypot(x0, y0) == pytest.approx(10.0, rel=1e-14)
        b = math.atan2(y0, x0)
        assert psi0 == pytest.approx(b, abs=1e-14)  # heading away from the target, along the bearing
        off = abs((b - diagonal + math.pi) % (2 * math.pi) - math.pi)
        assert off == pytest.approx(math.pi / 8, abs=1e-12) or off > math.pi / 8  # never on the diagonal
        bearings.append(b % (2 * math.pi))
    gaps = np.diff(sorted(bearings))
    assert np.allclose(gaps, math.pi / 4, atol=1e-12)  # eight evenly spaced starts
    for s, d in zip(starts[9:11], (10.0, 7.0), strict=True):
        assert s.start == (d, d, math.pi / 4)  # on the line target–obstacle, heading along it
    chi_a, chi_b = common.TABLE1["chi_a"], common.TABLE1["chi_b"]
    band = starts[11:17]
    for k, s in enumerate(band):
        x0, y0, psi0 = s.start
        assert chi_b < math.hypot(x0 - ox, y0 - oy) < chi_a  # inside the band
        assert math.hypot(x0 - ox, y0 - oy) == pytest.approx(1.2, rel=1e-14)
        assert psi0 == pytest.approx(2 * math.pi * k / 6, abs=1e-14)
        assert math.atan2(y0 - oy, x0 - ox) % (2 * math.pi) == pytest.approx(psi0 % (2 * math.pi), abs=1e-12)
    two = load_scenario("fig12-two-obstacles")
    expect = [(11.0, 11.0, 5 * math.pi / 4), (5.5, 5.5, math.pi / 4), (9.0, 4.0, 0.0)]
    for s, st in zip(starts[18:], expect, strict=True):
        assert s.start == st and s.obstacles == two.obstacles and s.field == two.field


def _run(scenario, *, reached=True, clearance=2.5, final=(0.01, 0.0)):
    """A crafted simulation result (what run_outcome reads)."""
    tr = SimpleNamespace(
        x=np.array([scenario.start[0], final[0]]),
        y=np.array([scenario.start[1], final[1]]),
        psi=np.array([scenario.start[2], 0.0]),
        z=np.zeros((0, 2)),
        t=np.array([0.0, 12.5]),
    )
    m = {"reached": reached, "min_clearance": clearance, "final_distance": math.hypot(*final), "max_abs_omega": 0.5}
    return SimpleNamespace(scenario=scenario, trajectory=tr, metrics=m)


class Ctx:
    """Crafted runs by scenario name and a crafted search; records what the claim asks for."""

    def __init__(self, runs=None, found=()):
        self.runs, self.found, self.sims, self.searched = runs or {}, list(found), [], []

    def sim(self, s):
        self.sims.append(s.name)
        return self.runs.get(s.name) or _run(s)

    def search(self, theorem, run=None):
        self.searched.append(theorem)
        ev = {"counterexamples": self.found, "open_fraction": 0.0}
        return checkers.Result("refuted" if self.found else "holds-numerically", ev)


def test_thm2_convergence_all_reach_and_no_stall_found(starts):
    ctx = Ctx()
    r = avoidance._thm2_convergence(ctx)
    assert ctx.sims == [s.name for s in starts] and ctx.searched == ["theorem2"]
    assert r.verdict == "holds-numerically"
    hand = r.evidence["hand-picked runs"]
    assert (hand["verdict"], hand["runs"], hand["failures"]) == ("holds-numerically", 21, 0)
    assert r.evidence["search"]["counts_against_this_claim"] == list(search.STALL_KINDS)


def test_thm2_convergence_is_refuted_by_a_stall_not_by_a_collision(starts):
    collision = {"kind": "collision", "start": [1, 2, 3]}
    r = avoidance._thm2_convergence(Ctx(found=[collision]))
    assert r.evidence["search"]["verdict"] == "holds-numerically" and r.verdict == "holds-numerically"
    stall = {"kind": "stalled", "start": [4, 5, 6]}
    r = avoidance._thm2_convergence(Ctx(found=[collision, stall]))
    assert r.verdict == "refuted" and r.evidence["search"]["counterexample"] == stall
    # a hand-picked run that stops away from the target (speed of the law there is not zero: still moving)
    sym = starts[9]
    r = avoidance._thm2_convergence(Ctx(runs={sym.name: _run(sym, reached=False, final=(5.5, 5.5))}))
    assert r.evidence["hand-picked runs"]["verdict"] == "inconclusive"
    assert r.evidence["hand-picked runs"]["open_runs"][0]["run"] == "thm2-symmetric"


def test_thm2_collision_counts_clearance_below_chi_b_and_ignores_reach(starts):
    band = starts[11]
    chi_b = common.TABLE1["chi_b"]
    ctx = Ctx(runs={band.name: _run(band, reached=False, clearance=chi_b * 0.9, final=(5.5, 5.5))})
    r = avoidance._thm2_collision(ctx)
    assert ctx.searched == ["theorem2"]
    hand = r.evidence["hand-picked runs"]
    assert hand["verdict"] == "refuted" and hand["failing_runs"] == ["thm2-band0"]
    assert hand["min_clearance"] == pytest.approx(0.9)
    assert r.evidence["search"]["counts_against_this_claim"] == list(search.COLLISION_KINDS)
    # at χ_b exactly: not closer than χ_b; a run that does not reach is no collision
    ok = Ctx(runs={band.name: _run(band, reached=False, clearance=chi_b, final=(5.5, 5.5))})
    assert avoidance._thm2_collision(ok).evidence["hand-picked runs"]["verdict"] == "holds-numerically"
    # the search's collision refutes it, its stall does not
    assert avoidance._thm2_collision(Ctx(found=[{"kind": "stalled"}])).verdict == "holds-numerically"
    assert avoidance._thm2_collision(Ctx(found=[{"kind": "collision"}])).verdict == "refuted"


def test_eq25_reports_the_bundled_runs_peak_omega():
    class OmegaCtx:
        asked = []

        def sim(self, s):
            self.asked.append(s.name)
            return SimpleNamespace(metrics={"max_abs_omega": 0.123456789 * len(self.asked)})

    ctx = OmegaCtx()
    r = avoidance._eq25_omega(ctx)
    names = ["fig10-avoidance", "fig11-avoidance", "fig12-two-obstacles", "fig13-avoidance"]
    assert ctx.asked == names
    assert r.evidence["max_abs_omega_along_bundled_runs"] == {
        n: checkers.num(0.123456789 * (k + 1)) for k, n in enumerate(names)
    }
    assert r.evidence["max_abs_omega_along_bundled_runs"]["fig10-avoidance"] == 0.123457
    dom = r.evidence["domain"]["description"]
    assert "χ ∈ [χ_b, 6]" in dom and f"ω_max = {common.OMEGA_MAX:g} rad/s" in dom
