"""Ensembles on the batch engine: basin maps, parameter sweeps, chunked runs that survive a kill, Dask.

* :mod:`.runner` — blocks of runs cut into chunks, a chunk store keyed by a hash of the
  settings, local or ``dask.distributed`` execution, progress;
* :mod:`.basin` — outcome per start of a grid × K headings;
* :mod:`.sweep` — metrics per point of a grid over gains and field parameters;
* :mod:`.critical` — critical points of the field (∇V = 0) by Newton on the graph.
"""
