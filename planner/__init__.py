"""Stance-graph motion planning with OMPL under exact static-equilibrium constraints.

Filled in by the planner issue; depends on :mod:`equilibrium` and :mod:`robots`.
"""

__all__: list[str] = []
