"""Where a search's time goes: exclusive wall-clock time per planning stage.

A :class:`StageProfile` is shared by every stance of one search. Code enters a stage with
:meth:`StageProfile.enter` and leaves it with :meth:`StageProfile.exit`; time is charged to
the innermost open stage only, so the stages partition the search's time (a validity check
run inside OMPL, or inside inverse kinematics, counts as validity, not as OMPL or IK). Time
in no stage (the search loop, the heuristic, building per-stance objects, plan assembly) is
reported as ``search``.

Stages (:data:`STAGES`):

- ``sampling``: transition sampling's own work (CM targets from the guiding caches, virtual
  holds of lifted configurations);
- ``ik``: inverse kinematics with a CM target (:func:`robots.project_to_manifold` with
  secondary tasks, including its final polish of the contacts): transition samples, and
  lifted and swing waypoints (which hold the CM where it is);
- ``projection``: projections onto a stance manifold with no other task (random samples,
  on-manifold interpolation and densification);
- ``ompl_closure``: the closure function and Jacobian (Python, Pinocchio) that OMPL's own
  projections and atlas charts call;
- ``ompl``: OMPL itself (atlas charts, the planner, path simplification) and the Python glue
  around it;
- ``validity``: state-validity checks (split further by :class:`planner.validity.ValidityStats`
  into joint limits, equilibrium, collisions and torques).
"""

from __future__ import annotations

from time import perf_counter

STAGES: tuple[str, ...] = ("sampling", "ik", "projection", "ompl_closure", "ompl", "validity")
"""The stages a search charges time to (plus ``search``: time in none of them)."""


class StageProfile:
    """Exclusive time (s) per stage; stages nest (the innermost one is charged)."""

    __slots__ = ("_last", "_stack", "_started", "times")

    def __init__(self) -> None:
        self.times: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        self._stack: list[str] = []
        self._started = self._last = perf_counter()

    def enter(self, stage: str) -> float:
        """Open ``stage`` (inside whatever stage is open); returns the time it opened
        (``perf_counter``, s), for a caller that times itself too."""
        now = perf_counter()
        stack = self._stack
        if stack:
            self.times[stack[-1]] += now - self._last
        stack.append(stage)
        self._last = now
        return now

    def exit(self) -> float:
        """Close the innermost open stage; returns the time it closed (``perf_counter``, s)."""
        now = perf_counter()
        self.times[self._stack.pop()] += now - self._last
        self._last = now
        return now

    def restart(self) -> None:
        """Start counting the ``search`` remainder from now (at the start of a search)."""
        self._started = perf_counter()

    def to_dict(self, total: float | None = None) -> dict[str, float]:
        """Seconds per stage, with ``search`` = ``total`` (default: the time since
        :meth:`restart`) minus the stages."""
        total = perf_counter() - self._started if total is None else total
        out = {k: float(v) for k, v in self.times.items()}
        out["search"] = max(0.0, float(total) - sum(out.values()))
        return out


class Stage:
    """``with Stage(profile, "ik"): ...`` (a context manager over :meth:`StageProfile.enter`
    and :meth:`StageProfile.exit`)."""

    __slots__ = ("name", "profile")

    def __init__(self, profile: StageProfile, name: str) -> None:
        self.profile, self.name = profile, name

    def __enter__(self) -> None:
        self.profile.enter(self.name)

    def __exit__(self, *exc: object) -> None:
        self.profile.exit()
