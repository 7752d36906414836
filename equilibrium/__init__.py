"""Static equilibrium of a robot at fixed frictional point contacts (Bretl & Lall, T-RO 2008).

The support region — the horizontal CM positions at which contact forces inside the friction
cones balance gravity — is the projection of the convex set of eq. (6). This package computes
it with PROJECT (Fig. 3), tests CM positions against it with TEST-SAMPLE (Fig. 7), and offers
the baselines the paper compares with. It depends only on numpy, scipy and Clarabel.
"""

import logging

from .approximation import RegionApproximation, RegionStatus, Shape
from .baselines import PolygonLookup, SocpPerQuery, linearized_region, support_polygon
from .bounding_box import BOX_GROWTH_FACTOR, BOX_GROWTH_LIMIT, default_box_half_width
from .bounds import (
    PROJECT_BOUND_CONSTANT,
    theorem1_bound,
    theorem1_iterations,
    theorem2_bound,
    theorem2_iterations,
)
from .clarabel_solver import (
    ExtremalPoint,
    ExtremalPointSolver,
    FeasibilityResult,
    FeasibilitySolver,
    SolveStatus,
)
from .conic_form import ConicForm, build_conic_form
from .contact import Contact
from .convex_projection import ConvexProjection
from .exceptions import (
    CacheFileError,
    EquilibriumError,
    InvalidContact,
    InvalidParameter,
    InvalidQuery,
    InvalidStance,
    NotAPolygon,
    SolverError,
    StanceFileError,
)
from .friction_models import FrictionCone, FrictionModel, FrictionPyramid
from .margins import MarginBounds
from .polygons import (
    PolygonPair,
    SupportPoint,
    convex_hull,
    convex_intersection,
    points_in_convex_polygon,
    polygon_area,
)
from .project import ProjectResult, project
from .socp_data import EquilibriumSOCP
from .stance import STANDARD_GRAVITY, Stance
from .test_sample import TestSampleCache, default_margin_accuracy, default_test_eps

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "BOX_GROWTH_FACTOR",
    "BOX_GROWTH_LIMIT",
    "PROJECT_BOUND_CONSTANT",
    "STANDARD_GRAVITY",
    "CacheFileError",
    "ConicForm",
    "Contact",
    "ConvexProjection",
    "EquilibriumError",
    "EquilibriumSOCP",
    "ExtremalPoint",
    "ExtremalPointSolver",
    "FeasibilityResult",
    "FeasibilitySolver",
    "FrictionCone",
    "FrictionModel",
    "FrictionPyramid",
    "InvalidContact",
    "InvalidParameter",
    "InvalidQuery",
    "InvalidStance",
    "MarginBounds",
    "NotAPolygon",
    "PolygonLookup",
    "PolygonPair",
    "ProjectResult",
    "RegionApproximation",
    "RegionStatus",
    "Shape",
    "SocpPerQuery",
    "SolveStatus",
    "SolverError",
    "Stance",
    "StanceFileError",
    "SupportPoint",
    "TestSampleCache",
    "build_conic_form",
    "convex_hull",
    "convex_intersection",
    "default_box_half_width",
    "default_margin_accuracy",
    "default_test_eps",
    "linearized_region",
    "points_in_convex_polygon",
    "polygon_area",
    "project",
    "support_polygon",
    "theorem1_bound",
    "theorem1_iterations",
    "theorem2_bound",
    "theorem2_iterations",
]
