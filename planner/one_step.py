"""One-step planning: a path within one stance, on its constraint manifold, with OMPL.

The closure constraint of the stance (:class:`robots.StanceKinematics`) becomes an
``ompl.base.Constraint`` on the planner coordinates x = (p, r, joints); OMPL's
``ProjectedStateSpace`` keeps every sample and every interpolated state on the manifold, and the
state-validity checker is :class:`planner.validity.StanceValidity` (joint limits, equilibrium
through the stance's cached tester, collisions). The manifold is OMPL's ``AtlasStateSpace``
(charts anchored at start and goal): with the ``ProjectedStateSpace`` OMPL's undamped Newton
projection fails from most samples of this 18-D space (RRTConnect solved 0 of 5 stance
problems, the atlas 5 of 5 in 14 ms). The default planner is a portfolio (:data:`PORTFOLIO`):
RRTConnect for a third of the budget, then KPIECE1. A direct on-manifold interpolation is tried
first. The solution is simplified,
densified at the resolution the user sets, and every state re-checked (closure and validity).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robots import StanceKinematics, independent_rows

from .plan import configuration_distance
from .profile import Stage, StageProfile
from .validity import StanceValidity

log = logging.getLogger(__name__)

DEFAULT_RESOLUTION: float = 0.05
"""Largest step (any coordinate, m or rad) between consecutive configurations of a path."""

CONSTRAINT_TOLERANCE: float = 1e-5
"""Closure tolerance (m) OMPL's projection must reach."""

DENSIFY_CONTRACTION: float = 0.75
"""In :func:`densify`, each half of a split segment must be at most this fraction
(dimensionless) of the segment (0.5 on a flat manifold): the splits then shrink geometrically,
and a segment whose midpoint projects far away fails instead of splitting without end."""

PORTFOLIO = "RRTConnect+KPIECE1"
"""The default one-step planner: RRTConnect for :data:`FIRST_PLANNER_SHARE` of the budget, then,
if it found nothing, KPIECE1 on the same atlas with the whole budget (so a motion KPIECE1
would solve alone is not lost; a failure costs a third more). Paired on the same one-step
problems (each solved both ways inside real searches, session 9): RRTConnect alone solved
more of the climber's (97 against 81 of 120, 20 s against 38 s in all; median success 0.05 s
against 0.16 s) but fewer of TALOS's on stairs (10 against 16 of 42). With KPIECE1 given only
the rest of the budget TALOS matched per call (25 against 24 of 66) but one talos-stairs seed
of the suite was not found in 60 s (KPIECE1 alone: 9.3 s)."""

PLANNERS = (PORTFOLIO, "KPIECE1", "RRTConnect", "PRM", "RRT", "BKPIECE1", "LBKPIECE1")
"""OMPL geometric planners one-step planning may use ("A+B": A, then B; see
:data:`PORTFOLIO`)."""

FIRST_PLANNER_SHARE: float = 1 / 3
"""Time of each planner of a portfolio but the last, as a fraction (dimensionless) of the
one-step budget; the last gets the whole budget."""

RRT_CONNECT_RANGE: float = 1.0
"""RRTConnect's largest extension (planner-coordinate distance: m and rad). OMPL's default
(a fifth of the space's extent, which the ±π rotation bounds dominate) solved 3 of 5 climber
transitions where 1.0 solved 13 of 15; 2.0 solved half as many of TALOS's on stairs."""


@dataclass
class OneStepResult:
    """A path (planner coordinates) or ``None``, with timings and counts."""

    path: list[np.ndarray] | None
    time: float
    checks: int
    reason: str = ""
    planners_run: int = 0
    """OMPL planners of the portfolio that ran (0: the direct path, or none ran)."""
    solved_by: int | None = None
    """Index in the portfolio of the planner that found the path (``None``: no OMPL path)."""


def _ompl():
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    return ob, og, ou


def seed_ompl(seed: int) -> None:
    """Seed OMPL's random generator (before any planner or sampler exists)."""
    _, _, ou = _ompl()
    ou.RNG.setSeed(int(seed))


def _interpolate_on_manifold(kin: StanceKinematics, a: np.ndarray, b: np.ndarray,
                             resolution: float) -> list[np.ndarray] | None:
    """States from a to b at most ``resolution`` apart, each projected on the manifold."""
    from robots import project_to_manifold

    n = max(1, math.ceil(float(np.max(np.abs(b - a))) / resolution))
    out = [a]
    for k in range(1, n + 1):
        x = a + (b - a) * (k / n)
        res = project_to_manifold(kin, x, tolerance=CONSTRAINT_TOLERANCE)
        if not res.success or float(np.max(np.abs(res.x - out[-1]))) > 2 * resolution:
            return None
        out.append(res.x)
    dense = densify(kin, out, resolution)
    return None if dense is None else dense[1:]


def _distance(kin: StanceKinematics, a: np.ndarray, b: np.ndarray) -> float:
    robot = kin.robot
    return configuration_distance(robot.to_q(a), robot.to_q(b))


def densify(kin: StanceKinematics, path: list[np.ndarray], resolution: float
            ) -> list[np.ndarray] | None:
    """The path with extra on-manifold states so that consecutive ones are at most
    ``resolution`` apart (:func:`planner.plan.configuration_distance`), or ``None`` when a
    midpoint does not project (or not between its ends: :data:`DENSIFY_CONTRACTION`)."""
    from robots import project_to_manifold

    out = [path[0]]
    stack = list(reversed(path[1:]))
    while stack:
        b = stack[-1]
        a = out[-1]
        d = _distance(kin, a, b)
        if d <= resolution:
            out.append(stack.pop())
            continue
        mid = project_to_manifold(kin, 0.5 * (a + b), tolerance=CONSTRAINT_TOLERANCE)
        if not mid.success or max(_distance(kin, a, mid.x),
                                  _distance(kin, mid.x, b)) > DENSIFY_CONTRACTION * d:
            # The manifold bends away between a and b (another branch of the inverse
            # kinematics, say): no short path joins them here.
            return None
        stack.append(mid.x)
    return out


def closure_constraint(kin: StanceKinematics, x: np.ndarray,
                       profile: StageProfile | None = None):
    """The stance's closure as an ``ompl.base.Constraint`` on planner coordinates: a largest
    independent set of its rows at x (:func:`robots.independent_rows`; all of them unless the
    stance constrains the robot redundantly, which OMPL's atlas cannot chart; then its
    ``reduced`` is true, and the path's states are projected back onto every row). Calls are
    charged to ``profile``'s ``ompl_closure`` stage."""
    ob, _, _ = _ompl()
    rows = independent_rows(kin.jacobian(x))
    whole = len(rows) == kin.codimension
    n = kin.robot.n_coordinates
    stage = profile if profile is not None else StageProfile()

    class Closure(ob.Constraint):  # type: ignore[name-defined]
        reduced = not whole
        """Rows were dropped: OMPL's states may leave the full closure (the rank need not
        be constant), so :func:`plan_one_step` projects them back onto it."""

        def __init__(self) -> None:
            super().__init__(n, len(rows), CONSTRAINT_TOLERANCE)

        def function(self, x, out) -> None:
            with Stage(stage, "ompl_closure"):
                e = kin.residual(np.asarray(x))
                out[:] = e if whole else e[rows]

        def jacobian(self, x, out) -> None:
            with Stage(stage, "ompl_closure"):
                J = kin.jacobian(np.asarray(x))
                out[:] = J if whole else J[rows]

    return Closure()


def plan_one_step(kin: StanceKinematics, validity: StanceValidity, x_start: np.ndarray,
                  x_goal: np.ndarray, *, time_limit: float = 2.0,
                  resolution: float = DEFAULT_RESOLUTION, planner: str = PORTFOLIO,
                  manifold: str = "atlas", base_range: float = 1.0,
                  use_ompl: bool = True,
                  continue_portfolio: Callable[[], bool] | None = None) -> OneStepResult:
    """Plan from ``x_start`` to ``x_goal`` within one stance (both on its manifold, valid).

    A direct on-manifold interpolation is tried first (what RRTConnect's first connection
    attempt would do); if any of its states is invalid, OMPL plans (unless ``use_ompl`` is
    false). When a planner of a portfolio finds nothing, ``continue_portfolio`` (if given)
    says whether the next one runs; without it, it always does.
    """
    start = time.perf_counter()
    checks0 = validity.stats.checks
    robot = kin.robot
    profile = validity.profile
    with Stage(profile, "projection"):
        direct = _interpolate_on_manifold(kin, x_start, x_goal, resolution)
    if direct is not None and all(validity(x) for x in direct):
        return OneStepResult([x_start, *direct], time.perf_counter() - start,
                             validity.stats.checks - checks0)
    if not use_ompl:
        return OneStepResult(None, time.perf_counter() - start,
                             validity.stats.checks - checks0, "direct path blocked")
    if planner not in PLANNERS:
        raise ValueError(f"unknown planner {planner!r}; available: {', '.join(PLANNERS)}")
    with Stage(profile, "ompl"):
        ob, og, _ = _ompl()
        n = robot.n_coordinates

        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        centre = 0.5 * (x_start[:3] + x_goal[:3])
        for i in range(3):
            bounds.setLow(i, float(centre[i] - base_range))
            bounds.setHigh(i, float(centre[i] + base_range))
        for i in range(3, 6):
            bounds.setLow(i, -math.pi)
            bounds.setHigh(i, math.pi)
        for i in range(6, n):
            bounds.setLow(i, float(robot.lower[i - 6]))
            bounds.setHigh(i, float(robot.upper[i - 6]))
        space.setBounds(bounds)
        constraint = closure_constraint(kin, x_start, profile)
        atlas = manifold == "atlas"
        css = ob.AtlasStateSpace(space, constraint) if atlas else ob.ProjectedStateSpace(
            space, constraint)
        csi = ob.ConstrainedSpaceInformation(css)
        ss = og.SimpleSetup(csi)
        idx = list(range(n))

        def valid(state) -> bool:
            return bool(validity(np.array([state[i] for i in idx])))

        ss.setStateValidityChecker(valid)
        s = css.allocState()
        s.copy([float(v) for v in x_start])
        g = css.allocState()
        g.copy([float(v) for v in x_goal])
        if atlas:
            try:
                css.anchorChart(s)
                css.anchorChart(g)
            except RuntimeError as exn:  # OMPL could not build a chart (a singular Jacobian)
                log.debug("one-step motion: %s", exn)
                return OneStepResult(None, time.perf_counter() - start,
                                     validity.stats.checks - checks0,
                                     "OMPL could not anchor its atlas at the start or goal")
        ss.setStartAndGoalStates(s, g)
        names = planner.split("+")
        run = 0
        skipped = False
        for i, name in enumerate(names):
            if i and continue_portfolio is not None and not continue_portfolio():
                skipped = True
                break
            run += 1
            p = getattr(og, name)(csi)
            if name == "RRTConnect":
                p.setRange(RRT_CONNECT_RANGE)
            ss.setPlanner(p)
            ss.setup()
            if i + 1 < len(names):
                remaining = FIRST_PLANNER_SHARE * time_limit
            else:  # the last planner gets the whole budget, as if it were alone
                remaining = max(0.05, time_limit - (time.perf_counter() - start)
                                + (len(names) - 1) * FIRST_PLANNER_SHARE * time_limit)
            solved = ss.solve(remaining)
            if solved and ss.haveExactSolutionPath():
                break
        if not (solved and ss.haveExactSolutionPath()):
            return OneStepResult(None, time.perf_counter() - start,
                                 validity.stats.checks - checks0,
                                 "no path in time" + (", later planner skipped" if skipped else ""),
                                 run)
        solved_by = run - 1
        path = og.PathGeometric(ss.getSolutionPath())
        ss.simplifySolution(min(0.5, remaining))
        path = og.PathGeometric(ss.getSolutionPath())
        states = [np.array([path.getState(k)[i] for i in idx])
                  for k in range(path.getStateCount())]
        states[0], states[-1] = np.asarray(x_start, dtype=float), np.asarray(x_goal, dtype=float)
        if constraint.reduced:
            from robots import project_to_manifold

            with Stage(profile, "projection"):
                for k in range(1, len(states) - 1):
                    res = project_to_manifold(kin, states[k], tolerance=CONSTRAINT_TOLERANCE)
                    if not res.success or float(np.max(np.abs(res.x - states[k]))) > resolution:
                        return OneStepResult(None, time.perf_counter() - start,
                                             validity.stats.checks - checks0,
                                             "path left the stance's full closure", run,
                                             solved_by)
                    states[k] = res.x
        with Stage(profile, "projection"):
            dense = densify(kin, states, resolution)
        if dense is None or not all(validity(x) for x in dense[1:-1]):
            return OneStepResult(None, time.perf_counter() - start,
                                 validity.stats.checks - checks0, "path failed re-checking", run,
                                 solved_by)
        return OneStepResult(dense, time.perf_counter() - start, validity.stats.checks - checks0,
                             "", run, solved_by)
