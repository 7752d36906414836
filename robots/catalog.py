"""The robots stanceplan knows: where their files are and which frames are their limbs."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .paths import OWN_DATA, example_robot_data_robots, example_robot_data_share


@dataclass(frozen=True)
class RobotSpec:
    """How to build one robot.

    Attributes:
        name: the name :func:`robots.load` takes.
        urdf: path of the URDF, relative to its data folder.
        srdf: path of the SRDF (reference postures, disabled collision pairs), or ``None``.
        limbs: limb name → end-effector frame used as a point contact.
        reference: name of the SRDF posture used as reference standing configuration.
        own: whether the files are ours (robots/data) or example-robot-data's.
        description: one line for ``stanceplan robots``.
    """

    name: str
    urdf: str
    srdf: str | None
    limbs: dict[str, str]
    reference: str | None
    own: bool = False
    description: str = ""
    extra_frames: dict[str, tuple[str, tuple[float, float, float]]] = field(default_factory=dict)
    """Contact frames added to the model: name → (parent frame, offset in its frame, m)."""

    def data_folder(self) -> Path:
        """Folder the relative paths start from."""
        return OWN_DATA if self.own else example_robot_data_robots()

    def package_dirs(self) -> list[str]:
        """Folders ``package://`` URIs resolve against."""
        return [str(OWN_DATA)] if self.own else [str(example_robot_data_share())]

    def urdf_path(self) -> Path:
        """Absolute path of the URDF."""
        return self.data_folder() / self.urdf

    def srdf_path(self) -> Path | None:
        """Absolute path of the SRDF, if any."""
        return self.data_folder() / self.srdf if self.srdf else None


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
                  {"fl": "FL_FOOT", "fr": "FR_FOOT", "hl": "HL_FOOT", "hr": "HR_FOOT"},
                  "standing", description="ODRI Solo-12 quadruped (2.5 kg)"),
        RobotSpec("talos", "talos_data/robots/talos_reduced.urdf", "talos_data/srdf/talos.srdf",
                  {"left_foot": "left_sole_link", "right_foot": "right_sole_link",
                   "left_hand": "left_hand_contact", "right_hand": "right_hand_contact"},
                  "half_sitting", description="PAL TALOS humanoid, hands and feet (90 kg)",
                  # The hands touch with their fingertips, 12 cm beyond the gripper's base.
                  extra_frames={
                      "left_hand_contact": ("gripper_left_base_link", (0.0, 0.017, -0.122)),
                      "right_hand_contact": ("gripper_right_base_link", (0.0, 0.017, -0.122)),
                  }),
    )
}
