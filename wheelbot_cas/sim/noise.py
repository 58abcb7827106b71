"""The measurement noise of a plant: one seeded sequence, drawn in numpy, handed to every backend.

The noise is drawn here, outside the graph and the C code, and passed to each backend as an input
of the step (the ``noise`` input of :func:`wheelbot_cas.sim.plant_graph.plant_step`), so the vm, c
and batch backends and the MPC see the same numbers whatever the CPU. Seed scheme: the noise at
sample k (t_k = k·dt, k = 0 … N) is row k of ``numpy.random.default_rng(seed).standard_normal((N + 1, 3))``
times (σ_x, σ_y, σ_ψ) — numpy's PCG64 and its ziggurat normals, which do not depend on the CPU (they
may change between numpy versions; numpy's stream-compatibility policy).
"""

from __future__ import annotations

import numpy as np

from wheelbot_cas.config.plant import PlantSettings


def measurement_noise(plant: PlantSettings, steps: int, seed: int | None = None) -> np.ndarray:
    """The noise added to the measured (x, y, ψ) at the samples k = 0 … ``steps``, shape (steps + 1, 3).

    Parameters
    ----------
    plant : PlantSettings
        Its σ per axis; its ``seed`` unless ``seed`` is given.
    steps : int
        N, the run's steps.
    seed : int, optional
        Another seed (the spread over seeds, :func:`wheelbot_cas.sim.robustness.seed_spread`).

    Returns
    -------
    numpy.ndarray
        Zeros where σ = 0 (all of it for a noiseless plant).
    """
    sigma = np.asarray(plant.sigma, dtype=float)
    if not np.any(sigma > 0):
        return np.zeros((steps + 1, 3))
    rng = np.random.default_rng(plant.seed if seed is None else seed)
    return rng.standard_normal((steps + 1, 3)) * sigma
