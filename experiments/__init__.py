"""Experiments, benchmarks and the ``stanceplan`` command line.

Top of the dependency chain (equilibrium ← robots ← planner ← experiments): the paper's
figures, the peer benchmarks, and the command-line entry point :func:`experiments.cli.main`.
"""

__all__: list[str] = []
