"""``stanceplan verify``: check a plan against the physical rules, independently of the planner.

Implements :mod:`robots.physical_rules` with its own code on the exact geometry, sharing with
the planner only the rules' tolerances, :func:`robots.physical_rules.hold_frame`,
:func:`robots.physical_rules.adjacent_bodies` and the plan file's reader:

* :mod:`.definition` checks the plan's URDF and SRDF paths, contact geometry, added frames
  and reference posture against the robot's own definition (its catalogue entry or robot
  file), which the plan must not redefine;
* :mod:`.model` rebuilds the robot from the URDF/SRDF (mass from the URDF's inertias; self
  pairs from the SRDF, or without one all but adjacent bodies', minus those in contact at
  the reference posture, computed here);
* :mod:`.contacts` — rule 1: point contacts (foot spheres) and surface contacts (soles:
  tilt, corners on the hold's plane, centred and headed per ``hold_frame``, inside the patch);
* :mod:`.exact_penetration` — rule 2: every collision geometry against the terrain boxes
  on the exact geometry (coal's narrow phase against boxes shrunk by the depth tolerances,
  deep parts located in cells); only active contact features may touch (self collisions with
  coal on the exact meshes); :mod:`.penetration` holds the boxes and feature distances;
* :mod:`.equilibrium_check` — rule 3: our own SOCP (Clarabel) at the CM and, for a margin, at
  the vertices of a polygon about it;
* :mod:`.torques` — rule 7, for plans made with torque limits: our own SOCP of contact forces
  and joint torques (RNEA gravity, LOCAL frame Jacobians), the worst joint reported;
* :mod:`.verifier` — rules 4–6 (joint limits, continuity, stance sequence) and the loop;
* :mod:`.report` — :class:`VerifyReport`, a counter and worst value per kind of violation.
"""

from .exact_penetration import FEATURE_LOCATION_RESOLUTION
from .report import KINDS, VerifyReport
from .verifier import verify_plan

__all__ = ["FEATURE_LOCATION_RESOLUTION", "KINDS", "VerifyReport", "verify_plan"]
