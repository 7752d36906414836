"""Stance-graph motion planning under exact static-equilibrium constraints.

This package holds the parts of the planner that are in place: interchangeable equilibrium
backends for the validity checker (:mod:`planner.equilibrium_backends`), the plan file
(:mod:`planner.plan`) and its independent verification (:mod:`planner.verify`). Depends on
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
from .exceptions import PlanFileError, PlannerError, UnknownBackend
from .plan import Plan, PlanStep
from .verify import VerifyReport, verify_plan

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "BACKENDS",
    "EquilibriumBackend",
    "LinearBackend",
    "Plan",
    "PlanFileError",
    "PlanStep",
    "PlannerError",
    "PolygonBackend",
    "ProjectBackend",
    "SocpBackend",
    "TestSampleBackend",
    "UnknownBackend",
    "VerifyReport",
    "make_backend",
    "verify_plan",
]
