"""The spread of a noisy plant's outcomes over noise seeds, run in the batch C engine.

One run per seed from the scenario's start (:func:`wheelbot_cas.sim.batch.simulate_batch` with
``noise_seeds``); run ``i`` is exactly ``simulate`` of the scenario with ``plant.seed = seeds[i]``
(same samples, so the same metrics), all of them in one OpenMP batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelbot_cas.config.scenario import Scenario
from wheelbot_cas.sim.batch import simulate_batch

#: The outcomes :func:`seed_spread` summarises.
SPREAD_METRICS = ("t_reach", "min_clearance", "final_distance", "max_abs_omega", "max_abs_omega_applied")


@dataclass(frozen=True)
class SeedSpread:
    """Per-seed outcomes of a noisy plant and their spread.

    Attributes
    ----------
    seeds : ndarray of int (S,)
    metrics : dict of ndarray (S,)
        The batch metrics per seed (``t_reach`` NaN where the run did not reach).
    """

    seeds: np.ndarray
    metrics: dict

    @property
    def reached_fraction(self) -> float:
        """Fraction of the seeds whose run reached the target."""
        return float(np.mean(self.metrics["reached"]))

    def summary(self) -> dict:
        """Per outcome of :data:`SPREAD_METRICS`: min, median, max over the seeds that have it (``None`` if none),
        plus ``seeds`` and ``reached_fraction`` (JSON-ready)."""
        out: dict = {"seeds": int(self.seeds.size), "reached_fraction": self.reached_fraction}
        for k in SPREAD_METRICS:
            v = np.asarray(self.metrics[k], dtype=float)
            v = v[~np.isnan(v)]
            out[k] = {
                s: (float(f(v)) if v.size else None)
                for s, f in (("min", np.min), ("median", np.median), ("max", np.max))
            }
        return out


def seed_spread(scenario: Scenario, seeds, *, threads: int | None = None) -> SeedSpread:
    """Run ``scenario`` once per noise seed (all steps, no early exit) and collect the outcomes.

    Parameters
    ----------
    scenario : Scenario
        A feedback law with a ``[plant]`` that has noise (σ > 0 on some axis).
    seeds : sequence of int
        The noise seeds (:func:`wheelbot_cas.sim.noise.measurement_noise`).
    threads : int, optional
        OpenMP threads (default: all cores).

    Raises
    ------
    ValueError
        For a plant without noise, or no seeds.
    """
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    if seeds.size == 0:
        raise ValueError("seeds must hold at least one seed")
    starts = np.repeat(np.asarray(scenario.start, dtype=float)[None], seeds.size, axis=0)
    res = simulate_batch(scenario, starts, early_exit=False, threads=threads, noise_seeds=seeds)
    return SeedSpread(seeds, res.metrics)
