"""wheelbot-cas: the paper's unicycle model, potential fields, BLF and control laws as one CasADi graph.

The public API (everything else is internal and may move)::

    import wheelbot_cas as wb

    sc = wb.load_scenario("fig12-two-obstacles")      # a bundled name or a TOML file
    res = wb.simulate(sc)                             # RK4 closed loop; res.metrics, res.trajectory
    batch = wb.simulate_batch(sc, starts)             # many starts in the batch C engine
    law = wb.laws.avoidance(1, 2)                     # law (22)-(24), n = 1, two obstacles (casadi.Function)
    r = wb.check_inequality(g, {"x": (0, 1)})         # your own claim g <= 0 on a box

Layers, lowest first (imports point down only): ``base`` (atomic files, CPU-independent numbers),
``tape`` / ``graph`` / ``build`` (the tape interpreter and its arithmetics; model, fields, laws;
the C compiler and cache), ``config`` (scenario files, MPC settings), ``sim`` (problem,
integrators, results, backends), ``mpc`` and ``codegen``, ``simulation`` (the dispatcher),
``verify`` (checkers, claims, audit), ``reporting`` (report, figures, bench, compare), ``cli``.

Names are resolved on first use, so ``import wheelbot_cas`` stays cheap (no CasADi graph is
built, no file is read).
"""

from __future__ import annotations

import importlib

#: public name -> (module, attribute); attribute None means the module itself
_API = {
    # scenarios (config layer)
    "load_scenario": ("wheelbot_cas.config.scenario", "load_scenario"),
    "parse_scenario": ("wheelbot_cas.config.scenario", "parse_scenario"),
    "bundled_scenarios": ("wheelbot_cas.config.scenario", "bundled_scenarios"),
    "Scenario": ("wheelbot_cas.config.scenario", "Scenario"),
    "ScenarioError": ("wheelbot_cas.config.scenario", "ScenarioError"),
    "ScenarioWarning": ("wheelbot_cas.config.scenario", "ScenarioWarning"),
    "MPCSettings": ("wheelbot_cas.config.mpc_settings", "MPCSettings"),
    # the graph
    "model": ("wheelbot_cas.graph.model", None),
    "fields": ("wheelbot_cas.graph.fields", None),
    "laws": ("wheelbot_cas.graph.laws", None),
    # simulation
    "simulate": ("wheelbot_cas.simulation", "simulate"),
    "simulate_batch": ("wheelbot_cas.sim.batch", "simulate_batch"),
    "SimulationResult": ("wheelbot_cas.sim.result", "SimulationResult"),
    "SimulationError": ("wheelbot_cas.sim.result", "SimulationError"),
    "METRIC_KEYS": ("wheelbot_cas.sim.result", "METRIC_KEYS"),
    # MPC
    "MPCController": ("wheelbot_cas.mpc.controller", "MPCController"),
    # verification
    "check_identity": ("wheelbot_cas.verify", "check_identity"),
    "check_inequality": ("wheelbot_cas.verify", "check_inequality"),
    # generated folders
    "write_codegen": ("wheelbot_cas.codegen.project", "write_codegen"),
}

__all__ = sorted(_API)


def __getattr__(name: str):
    """The public name ``name``, imported on first use (PEP 562)."""
    if name not in _API:
        raise AttributeError(f"module 'wheelbot_cas' has no attribute {name!r}")
    module, attribute = _API[name]
    value = importlib.import_module(module)
    if attribute is not None:
        value = getattr(value, attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
