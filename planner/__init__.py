"""Stance-graph motion planning under exact static-equilibrium constraints (Bretl, IJRR 2006).

:func:`plan_scenario` / :class:`StancePlanner` search the stance graph best-first
(:mod:`planner.search`), plan each one-step motion with OMPL on the stance's constraint
manifold (:mod:`planner.one_step`), and validate postures with :class:`StanceValidity`
(joint limits, equilibrium through interchangeable per-stance backends, collisions). Plans are
files (:mod:`planner.plan`) that :func:`verify_plan` re-checks independently. Depends on
:mod:`equilibrium` and :mod:`robots`.
"""

import logging

from .equilibrium_backends import (
    BACKENDS,
    EquilibriumBackend,
    LinearBackend,
    PolygonBackend,
    ProjectBackend,
    SocpBackend,
    TestSampleBackend,
    make_backend,
)
from .exceptions import PlanFileError, PlannerError, RaceError, SettingsError, UnknownBackend
from .heuristic import GoalHeuristic
from .one_step import OneStepResult, plan_one_step
from .plan import Plan, PlanStep, configuration_distance
from .plan_assembly import scenario_world
from .search import PlannerSettings, PlanResult, StancePlanner, plan_scenario
from .validity import StanceValidity, ValidityStats
from .verify import VerifyReport, verify_plan

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "BACKENDS",
    "EquilibriumBackend",
    "GoalHeuristic",
    "LinearBackend",
    "OneStepResult",
    "Plan",
    "PlanFileError",
    "PlanResult",
    "PlanStep",
    "PlannerError",
    "PlannerSettings",
    "PolygonBackend",
    "ProjectBackend",
    "RaceError",
    "SettingsError",
    "SocpBackend",
    "StancePlanner",
    "StanceValidity",
    "TestSampleBackend",
    "UnknownBackend",
    "ValidityStats",
    "VerifyReport",
    "configuration_distance",
    "make_backend",
    "plan_one_step",
    "plan_scenario",
    "scenario_world",
    "verify_plan",
]
