"""Robot models (example-robot-data on Pinocchio), terrain, holds and stance kinematics.

Filled in by the robots issue; depends on :mod:`equilibrium` only.
"""

__all__: list[str] = []
