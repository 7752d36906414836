"""Robots on holds: example-robot-data models on Pinocchio, terrain, scenarios, stance kinematics.

``robots.load(name)`` builds a :class:`Robot` (hyq, anymal, solo12, talos, and our own
free-climbing ``climber``), each limb a point or surface contact (:class:`ContactGeometry`);
:mod:`robots.physical_rules` states the rules a plan obeys; :mod:`robots.terrain` makes holds
and obstacles (climbing walls with ledges, slopes, chimneys, flat ground, stairs);
:mod:`robots.scenario` reads planning problems; :class:`StanceKinematics` is the closure
constraint of a stance with its Jacobian; :func:`project_to_manifold`,
:func:`sample_on_manifold` and :func:`reachable_holds` are the planner's building blocks;
:class:`CollisionChecker` checks self- and terrain collisions under the contact-feature rule.
Depends on :mod:`equilibrium` (and Pinocchio).
"""

import logging

from .catalog import CATALOG, RobotSpec
from .collision import CollisionChecker, stance_features
from .contact_model import ContactGeometry
from .exceptions import (
    InvalidConfiguration,
    ModelDataError,
    NoFeasibleConfiguration,
    RobotError,
    RobotFileError,
    ScenarioError,
    TerrainError,
    UnknownHold,
    UnknownLimb,
    UnknownRobot,
)
from .feasibility import FeasibilityReport, check, find_start_configuration, region_target
from .kinematics import (
    ContactAssignment,
    ProjectionResult,
    StanceKinematics,
    independent_rows,
    project_to_manifold,
    sample_on_manifold,
    with_contact,
)
from .reachability import candidate_holds, reachable_holds
from .robot import Robot, available, load
from .robot_file import load_robot_file
from .scenario import (
    Goal,
    Scenario,
    available_scenarios,
    load_scenario,
    load_terrain,
    scenario_from_dict,
)
from .terrain import (
    GENERATORS,
    Box,
    Hold,
    Terrain,
    chimney,
    climbing_wall,
    flat_ground,
    generator_options,
    generator_summary,
    rough_slope,
    stairs,
    stepping_stones,
)

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "CATALOG",
    "GENERATORS",
    "Box",
    "CollisionChecker",
    "ContactAssignment",
    "ContactGeometry",
    "FeasibilityReport",
    "Goal",
    "Hold",
    "InvalidConfiguration",
    "ModelDataError",
    "NoFeasibleConfiguration",
    "ProjectionResult",
    "Robot",
    "RobotError",
    "RobotFileError",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "StanceKinematics",
    "Terrain",
    "TerrainError",
    "UnknownHold",
    "UnknownLimb",
    "UnknownRobot",
    "available",
    "available_scenarios",
    "candidate_holds",
    "check",
    "chimney",
    "climbing_wall",
    "find_start_configuration",
    "flat_ground",
    "generator_options",
    "generator_summary",
    "independent_rows",
    "load",
    "load_robot_file",
    "load_scenario",
    "load_terrain",
    "project_to_manifold",
    "reachable_holds",
    "region_target",
    "rough_slope",
    "sample_on_manifold",
    "scenario_from_dict",
    "stairs",
    "stance_features",
    "stepping_stones",
    "with_contact",
]
