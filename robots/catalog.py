"""The robots stanceplan knows: where their files are and which frames are their limbs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .contact_model import ContactGeometry, rectangle
from .paths import OWN_DATA, example_robot_data_robots, example_robot_data_share


@dataclass(frozen=True)
class RobotSpec:
    """How to build one robot.

    Attributes:
        name: the name :func:`robots.load` takes.
        urdf: path of the URDF, relative to its data folder.
        srdf: path of the SRDF (reference postures, disabled collision pairs), or ``None``.
        limbs: limb name → end-effector frame (a point contact at its origin, with the foot
            sphere found in the collision model, if any) or a :class:`ContactGeometry`.
        reference: name of the SRDF posture used as reference standing configuration.
        own: whether the files are ours (robots/data) or example-robot-data's.
        description: one line for ``stanceplan robots``.
    """

    name: str
    urdf: str
    srdf: str | None
    limbs: dict[str, str | ContactGeometry]
    reference: str | None
    own: bool = False
    description: str = ""
    extra_frames: dict[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)
    """Contact frames added to the model: name → (parent frame, offset in its frame, m)."""
    extra_package_dirs: tuple[str, ...] = ()
    """Further folders ``package://`` URIs resolve against (robot files)."""
    reference_joints: dict[str, float] = field(default_factory=dict)
    """Joint values (rad or m) that override the reference posture's (robot files)."""
    source: str | None = None
    """The robot file this spec was read from, if any (what :func:`robots.load` takes back)."""

    def data_folder(self) -> Path:
        """Folder the relative paths start from."""
        return OWN_DATA if self.own else example_robot_data_robots()

    def package_dirs(self) -> list[str]:
        """Folders ``package://`` URIs resolve against."""
        base = [str(OWN_DATA)] if self.own else [str(example_robot_data_share())]
        return [*self.extra_package_dirs, *base]

    def urdf_path(self) -> Path:
        """Absolute path of the URDF."""
        return self.data_folder() / self.urdf

    def srdf_path(self) -> Path | None:
        """Absolute path of the SRDF, if any."""
        return self.data_folder() / self.srdf if self.srdf else None


_TALOS_SOLE_Z = -0.00045
"""Height (m) of TALOS's sole face in its sole frame: the ankle mesh's lowest vertex."""

_TALOS_FINGERTIPS = ((0.0475, 0.0466, -0.1516), (-0.0165, 0.0466, -0.1516),
                     (-0.0155, -0.0466, -0.1516))
"""TALOS's fingertips in its gripper frame (m), counter-clockwise about +z."""

CATALOG: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec("climber", "climber.urdf", "climber.srdf",
                  {"fl": "fl_foot", "hl": "hl_foot", "hr": "hr_foot", "fr": "fr_foot"},
                  "standing", own=True,
                  description="four-limbed free-climbing robot after JPL's LEMUR IIb (7 kg)"),
        RobotSpec("hyq", "hyq_description/robots/hyq_no_sensors.urdf",
                  "hyq_description/srdf/hyq.srdf",
                  {"lf": "lf_foot", "rf": "rf_foot", "lh": "lh_foot", "rh": "rh_foot"},
                  "standing", description="IIT HyQ hydraulic quadruped (87 kg)"),
        RobotSpec("anymal", "anymal_b_simple_description/robots/anymal.urdf",
                  "anymal_b_simple_description/srdf/anymal.srdf",
                  {"lf": "LF_FOOT", "rf": "RF_FOOT", "lh": "LH_FOOT", "rh": "RH_FOOT"},
                  "standing", description="ANYbotics ANYmal B, simple model (30 kg)"),
        RobotSpec("solo12", "solo_description/robots/solo12.urdf",
                  "solo_description/srdf/solo.srdf",
                  # Its feet are meshes: a sphere of radius 16.1 mm about the frame (the foot
                  # mesh's farthest vertex from it).
                  {limb: ContactGeometry(f"{limb.upper()}_FOOT", radius=0.0161)
                   for limb in ("fl", "fr", "hl", "hr")},
                  "standing", description="ODRI Solo-12 quadruped (2.5 kg)"),
        RobotSpec("talos", "talos_data/robots/talos_reduced.urdf", "talos_data/srdf/talos.srdf",
                  # Flat soles: the footprint of the ankle link's collision mesh (its vertices
                  # within 1 mm of its lowest one), in the sole frame, at the lowest vertex's
                  # height. Hands press with the three fingertips of the closed gripper (the
                  # lowest vertex of each fingertip's mesh, 15 cm beyond the gripper's base): a
                  # surface contact, since with a single fingertip as a point contact the two
                  # others, 6–9 cm away, would touch the wall too.
                  {"left_foot": rectangle("left_sole_link", (-0.103, 0.092), (-0.055, 0.062),
                                          _TALOS_SOLE_Z),
                   "right_foot": rectangle("right_sole_link", (-0.103, 0.092), (-0.062, 0.055),
                                           _TALOS_SOLE_Z),
                   "left_hand": ContactGeometry("gripper_left_base_link", _TALOS_FINGERTIPS),
                   "right_hand": ContactGeometry("gripper_right_base_link", _TALOS_FINGERTIPS)},
                  "half_sitting", description="PAL TALOS humanoid, hands and feet (90 kg)"),
    )
}
