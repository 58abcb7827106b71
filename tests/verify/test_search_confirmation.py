"""The counterexample search's confirmation step (verify.search): the collision boundary and every failure kind.

The search module states its failure definition: "A run fails by collision (χ < χ_b for some obstacle)".
A batch failure counts only once the ``vm`` backend confirms it (``_confirm``); these tests pin that the
confirmation uses that stated boundary, and that a failure of the kind "non-finite state" (the only kind whose
name has a space) is confirmed through a valid scenario (issue 17 item 5: two survivors of the session-7
mutation sample).
"""

import types

import numpy as np
import pytest

from wheelbot_cas import simulation
from wheelbot_cas.sim import batch
from wheelbot_cas.verify import search


def _one_theorem2_run():
    """One run of Theorem 2's family (the centre of the unit cube) and a batch outcome saying 'collision'."""
    run = search.theorem2_runs(np.full((1, search.THM2.dim), 0.5))
    o = search.SearchOutcome(
        status=np.array([2]),
        min_clearance=np.array([0.0]),
        final_distance=np.array([1.0]),
        t_reach=np.array([np.nan]),
        steps=np.array([5]),
    )
    return run, o


@pytest.mark.parametrize(
    ("where", "confirmed"),
    [("below", True), ("at", False), ("above", False)],
)
def test_collision_is_confirmed_only_strictly_inside_chi_b(monkeypatch, where, confirmed):
    """The vm run's minimum clearance one ulp below χ_b, exactly χ_b and one ulp above: χ < χ_b only."""
    run, o = _one_theorem2_run()
    seen = []

    def fake_simulate(s, backend):
        # the vm run's metrics, with its minimum clearance placed relative to the scenario's own χ_b
        chi_b = s.field.chi_b
        clearance = {"below": np.nextafter(chi_b, 0.0), "at": chi_b, "above": np.nextafter(chi_b, np.inf)}[where]
        seen.append((backend, s))
        return types.SimpleNamespace(
            metrics={"final_distance": 1.0, "reached": False, "min_clearance": float(clearance)}, trajectory=None
        )

    monkeypatch.setattr(simulation, "simulate", fake_simulate)
    s, conf = search._confirm(run, 0, o, "boundary")
    assert [b for b, _ in seen] == ["vm"] and seen[0][1] is s
    assert s.field.chi_b == search._num(run.values["chi_b"][0])
    assert conf["confirmed"] is confirmed


def test_a_non_finite_state_failure_is_confirmed_through_a_valid_scenario(monkeypatch):
    """The batch reports a non-finite state for the first sampled run (crafted: the outcome arrays of the real
    batch with that one status changed); the search must re-simulate it on the vm backend as a valid scenario
    (a scenario name is a file stem: no spaces) and report it with its kind."""
    real = search.simulate_runs
    calls = []

    def simulate_runs(run, threads=None):
        o = real(run, threads)
        calls.append(run)
        if len(calls) == 1:  # the sampled runs
            o.status[0] = 3
        return o

    confirmed = {}
    real_confirm = search._confirm

    def confirm(run, i, o, name):
        out = real_confirm(run, i, o, name)
        confirmed[batch.STATUS[int(o.status[i])]] = (name, *out)
        return out

    monkeypatch.setattr(search, "simulate_runs", simulate_runs)
    monkeypatch.setattr(search, "_confirm", confirm)
    r = search._search(search.THM2, search.theorem2_runs, search.MIN_BUDGET, 0, None, False, 2, "family")
    assert "non-finite state" in confirmed
    name, s, conf = confirmed["non-finite state"]
    assert " " not in name and name.startswith("family-") and s.name == name
    # the vm re-run of that (finite) run has no non-finite state: not confirmed, so it is no counterexample
    assert conf["confirmed"] is False
    assert all(e["kind"] != "non-finite state" for e in r.evidence.get("counterexamples", []))


@pytest.mark.parametrize(("status", "confirmed"), [(3, True), (2, False), (4, False)])
def test_a_vm_rerun_that_stops_on_a_non_finite_state_confirms_only_that_kind(monkeypatch, status, confirmed):
    """The vm backend raising SimulationError (a state became non-finite) confirms a batch failure of the kind
    "non-finite state" (status 3) and no other; the confirmation quotes the error."""
    from wheelbot_cas.sim.result import SimulationError

    run, o = _one_theorem2_run()
    o.status[0] = status

    def fake_simulate(s, backend):
        raise SimulationError("state x is nan at t = 1.2")

    monkeypatch.setattr(simulation, "simulate", fake_simulate)
    s, conf = search._confirm(run, 0, o, "blowup")
    assert s is not None and s.name == "blowup"
    assert conf == {"confirmed": confirmed, "vm": "non-finite state: state x is nan at t = 1.2"}


def _one_theorem1_run_from_rest():
    """One run of Theorem 1's family with z(0) = 0 (a scenario holds it): confirmed through a vm scenario run."""
    U = np.full((1, search.THM1.dim), 0.5)
    U[:, search.THM1.coordinates.index("z0_kind")] = 0.1  # < 0.25: z(0) = 0
    run = search.theorem1_runs(U)
    assert run.starts[0, 3] == 0.0
    return run


@pytest.mark.parametrize(
    ("status", "reached", "confirmed"),
    [(4, False, True), (4, True, False), (2, False, False), (0, False, False)],
)
def test_a_theorem1_failure_is_confirmed_only_as_a_vm_run_that_stalls_short_of_the_target(
    monkeypatch, status, reached, confirmed
):
    """Law (9)'s only failure is not reaching the target (status 4, "stalled"): the vm run of the scenario must
    not reach it either; its final distance and reach are stated, no clearance (no obstacles)."""
    run = _one_theorem1_run_from_rest()
    o = search.SearchOutcome(
        status=np.array([status]), min_clearance=np.array([np.nan]), final_distance=np.array([1.0]),
        t_reach=np.array([np.nan]), steps=np.array([20]),
    )  # fmt: skip
    seen = []

    def fake_simulate(s, backend):
        seen.append((backend, s.sim.t_final))
        return types.SimpleNamespace(
            metrics={"final_distance": 0.123456789012, "reached": reached, "min_clearance": np.nan}, trajectory=None
        )

    monkeypatch.setattr(simulation, "simulate", fake_simulate)
    s, conf = search._confirm(run, 0, o, "t1")
    assert s is not None and s.name == "t1" and [b for b, _ in seen] == ["vm"]
    assert conf == {
        "vm_final_distance": search.checkers.num(0.123456789012),
        "vm_reached": reached,
        "confirmed": confirmed,
    }
