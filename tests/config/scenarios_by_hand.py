"""Scenarios written out in Python for the config tests (one copy, imported by the test files that use it).

Importable as ``tests.config.scenarios_by_hand`` because pytest puts the repository root on ``sys.path``
(``pythonpath = ["."]`` in pyproject.toml), whatever the import mode or the way pytest is started.
"""

from __future__ import annotations

from wheelbot_cas.config.scenario import Field, Obstacle, Robot, Scenario, Sim


def fig12_by_hand(**changes) -> Scenario:
    """Fig. 12 (law (22) on the field (20), two obstacles) written out in Python, with ``changes``."""
    kwargs = dict(
        name="fig12-by-hand",
        law="avoidance",
        robot=Robot(u_max=0.2, omega_max=1.0),
        start=(10.0, 10.0, 0.0),
        target=(0.0, 0.0),
        gains={"K1": 0.1, "Ks": 1.0},
        sim=Sim(t_final=400.0, dt=0.01, tol=0.05),
        field=Field(beta=100.0, delta=1.0, n=1, chi_a=2.0, chi_b=1.0),
        obstacles=(Obstacle(3.0, 3.0), Obstacle(8.0, 8.0)),
    )
    kwargs.update(changes)
    return Scenario(**kwargs)
