"""One entry point for simulating any scenario: feedback laws on sim's backends, the MPC on its loop.

This module sits above :mod:`wheelbot_cas.sim` and :mod:`wheelbot_cas.mpc` (both import
nothing from each other's closed loops but the shared RK4 building blocks of ``sim``), so the
dispatch is an import pointing down, not a cycle.
"""

from __future__ import annotations

from pathlib import Path

from wheelbot_cas.config.scenario import Scenario, ScenarioError
from wheelbot_cas.graph.registry import LAW_SPECS
from wheelbot_cas.mpc.closed_loop import simulate_mpc
from wheelbot_cas.sim.result import SimulationResult
from wheelbot_cas.sim.simulate import simulate_feedback

#: Most obstacles ``backend="c"`` compiles for. The C integrator of the avoidance law holds one RK4
#: step per obstacle count 0 … m (it skips far obstacles), so its compile time grows with m²:
#: measured (gcc -O2, 2 shared cores) 1.7 s at 5, 6.1 s at 10, 14.6 s at 15, 25.9 s at 20 obstacles,
#: 118 s at 40. The VM backend has no such cost and no limit.
MAX_C_OBSTACLES = 20


def check_backend(scenario: Scenario, backend: str) -> None:
    """Refuse, before any work, a backend the scenario cannot run on (see :func:`simulate`).

    Raises
    ------
    ScenarioError
        On key ``--backend``: the MPC with a backend other than ``"vm"``, or ``"c"`` with more than
        :data:`MAX_C_OBSTACLES` obstacles.
    """
    if LAW_SPECS[scenario.law].receding_horizon and backend != "vm":
        # the C backend integrates whole runs of a Function law, not held segments
        raise ScenarioError("--backend", f"law {scenario.law!r} runs its plant on backend 'vm' only, got {backend!r}")
    if backend == "c" and len(scenario.obstacles) > MAX_C_OBSTACLES:
        raise ScenarioError(
            "--backend",
            f"'c' takes at most {MAX_C_OBSTACLES} obstacles, the scenario has {len(scenario.obstacles)}: its "
            "compile time grows with the square of the obstacle count (measured: 26 s at 20, 118 s at 40); "
            "use backend 'vm' (nothing run)",
            scenario.source,
        )


def simulate(scenario: Scenario, backend: str = "vm") -> SimulationResult:
    """Simulate a scenario in closed loop with fixed-step RK4 at ``sim.dt``.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario (:func:`wheelbot_cas.load_scenario`).
    backend : {"vm", "c"}
        ``"vm"``: the CasADi virtual machine; ``"c"``: the same RK4 step as generated C
        (needs a C compiler; feedback laws only).

    Returns
    -------
    SimulationResult
        The trajectory and its metrics (keys :data:`wheelbot_cas.sim.result.METRIC_KEYS`).

    Raises
    ------
    TypeError
        When ``scenario`` is not a :class:`Scenario` (a file name, say).
    ScenarioError
        When the law runs on the VM only and another backend is asked for, or ``backend="c"`` gets more
        than :data:`MAX_C_OBSTACLES` obstacles (:func:`check_backend`).
    SimulationError
        When the state becomes NaN or infinite.
    """
    if not isinstance(scenario, Scenario):
        hint = f" (load it first: load_scenario({str(scenario)!r}))" if isinstance(scenario, str | Path) else ""
        raise TypeError(f"simulate() takes a Scenario, got {type(scenario).__name__}{hint}")
    check_backend(scenario, backend)
    if LAW_SPECS[scenario.law].receding_horizon:  # not a Function law; same RK4 plant (wheelbot_cas.mpc)
        return simulate_mpc(scenario)
    return simulate_feedback(scenario, backend)
