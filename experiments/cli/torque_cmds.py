"""``stanceplan torques PLAN.json [--plot FILE.png]``: the joint torques a plan needs.

At every configuration of the plan, :mod:`robots.torques` solves the minimum-max-ratio SOCP
(contact forces in their friction cones balancing gravity, eqs. 1–3; the smallest achievable
largest |τ_j| / τ_max,j); per step the command prints the largest ratio over its path and the
joint attaining it. The limits are the plan's ``joint_torque_limits`` when it was made with
torque limits, else the robot's (its robot file's ``[torque_limits]``, else its URDF's effort
limits). Exit status 0 when every configuration is within the limits, 1 when some is over
them (or has no equilibrium at all), 2 on bad input, 3 on a solver failure.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .common import EXIT_NOT_FOUND, EXIT_OK, UsageError, _ensure_parent

if TYPE_CHECKING:
    from planner import Plan
    from robots.torques import TorqueLimits


@dataclass
class StepTorques:
    """The torque ratios along one step's path.

    Attributes:
        step: its index; stance: the stance's index in the plan; limbs: its contact limbs.
        ratios: per configuration, the smallest achievable largest |τ_j| / τ_max,j
            (dimensionless; ``inf`` where no forces balance gravity).
        joints: per configuration, the joint attaining it (``None`` without equilibrium).
        required, available: per configuration, that joint's |τ_j| and τ_max,j (N·m).
    """

    step: int
    stance: int
    limbs: list[str]
    ratios: list[float] = field(default_factory=list)
    joints: list[str | None] = field(default_factory=list)
    required: list[float] = field(default_factory=list)
    available: list[float] = field(default_factory=list)

    @property
    def worst(self) -> int:
        """Index of the configuration with the largest ratio."""
        return int(np.argmax(self.ratios))


def plan_torques(plan: Plan, limits: TorqueLimits | None = None
                 ) -> tuple[list[StepTorques], TorqueLimits]:
    """Torque ratios at every configuration of ``plan`` (a :class:`planner.Plan`) and the
    :class:`robots.torques.TorqueLimits` used (``limits``, else the plan's, else the robot's)."""
    import robots
    from robots.torques import (
        TorqueEquilibrium,
        TorqueLimits,
        actuated_joints,
        joint_torque_limits,
    )

    if not plan.steps:
        raise UsageError("the plan has no steps")
    robot = robots.load(plan.robot)
    n = len(plan.steps[0].path[0])
    if n != robot.model.nq:
        raise UsageError(f"the plan's configurations have {n} coordinates; robot "
                         f"{robot.name} has {robot.model.nq}")
    if limits is None:
        if plan.torque_limits:
            limits = TorqueLimits.from_mapping(plan.joint_torque_limits,
                                               [j for j, _ in actuated_joints(robot.model)],
                                               "the plan")
        else:
            limits = joint_torque_limits(robot)
    holds = tuple(robots.Hold(tuple(h["position"]), tuple(h["normal"]), h["friction"],
                              h.get("max_normal_force"), yaw=float(h.get("yaw", 0.0)))
                  for h in plan.holds)
    terrain = robots.Terrain(holds, ())
    problems: dict[int, TorqueEquilibrium] = {}
    out = []
    for i, step in enumerate(plan.steps):
        contacts = {c["limb"]: int(c["hold"]) for c in plan.stances[step.stance]}
        if step.stance not in problems:
            problems[step.stance] = TorqueEquilibrium(robot, terrain, contacts, limits)
        problem = problems[step.stance]
        st = StepTorques(i, step.stance, sorted(contacts))
        for q in step.path:
            q = np.asarray(q, dtype=float).copy()
            q[3:7] /= np.linalg.norm(q[3:7])
            result = problem.solve(q)
            st.ratios.append(result.ratio)
            st.joints.append(result.worst_joint)
            st.required.append(result.required)
            st.available.append(result.available)
        out.append(st)
    return out, limits


def plot_torques(steps: list[StepTorques], path: str | Path, title: str = "") -> Path:
    """Largest torque ratio against the configuration's index along the plan, steps shaded
    alternately, the limit (ratio 1) as a line; configurations without equilibrium on top."""
    from ..paper.plotting import pyplot, save

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 3.6))
    start = 0
    labelled = False
    finite = [r for s in steps for r in s.ratios if math.isfinite(r)]
    top = max([1.05, *finite]) * 1.05
    for s in steps:
        idx = np.arange(start, start + len(s.ratios))
        ratios = np.array(s.ratios)
        if s.step % 2:
            ax.axvspan(start - 0.5, start + len(ratios) - 0.5, color="0.92", lw=0)
        ok = np.isfinite(ratios)
        ax.plot(idx[ok], ratios[ok], ".-", ms=3, lw=1, color="tab:blue")
        over = ok & (ratios > 1.0)
        ax.plot(idx[over], ratios[over], ".", ms=4, color="tab:red",
                label="over the limits" if over.any() and not labelled else None)
        labelled = labelled or bool(over.any())
        if np.any(~ok):
            ax.plot(idx[~ok], np.full(int(np.sum(~ok)), top), "kx", ms=5)
        start += len(ratios)
    ax.axhline(1.0, color="k", ls="--", lw=1, label="limit (ratio 1)")
    ax.set_xlim(-0.5, start - 0.5)
    ax.set_ylim(0.0, top * 1.02)
    ax.set_xlabel("configuration along the plan (steps shaded alternately)")
    ax.set_ylabel("largest |τ_j| / τ_max,j")
    ax.set_title(title or "joint torque ratio along the plan", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    return save(fig, Path(path))


def add_torque_parsers(sub, epilog: str) -> None:
    """The ``torques`` subcommand's parser."""
    p = sub.add_parser("torques", help="the joint torques a plan needs, per step",
                       description="Recompute, at every configuration of a plan, the smallest "
                       "achievable largest joint-torque ratio |tau_j| / tau_max,j (an SOCP of "
                       "contact forces in their friction cones balancing gravity) and print, "
                       "per step, the largest over its path with its joint and its required "
                       "against available torque (N·m). Limits: the plan's joint_torque_limits "
                       "if it was made with torque limits, else the robot file's "
                       "[torque_limits], else the URDF's effort limits. Exits 0 when every "
                       "configuration is within its limits, 1 when some is over them (or has "
                       "no equilibrium).", epilog=epilog)
    p.add_argument("plan", help="plan file (JSON)")
    p.add_argument("--plot", metavar="FILE.png",
                   help="draw the largest ratio against the configuration's index, per step")


def cmd_torques(args: argparse.Namespace) -> int:
    """``stanceplan torques``."""
    from planner import Plan as PlanFile

    plan = PlanFile.load(args.plan)
    if args.plot:
        _ensure_parent(args.plot)
    steps, limits = plan_torques(plan)
    values = limits.values
    print(f"limits: {len(values)} joints, {min(values):g}–{max(values):g} N·m (from "
          f"{'the plan' if plan.torque_limits else limits.source})")
    over = total = 0
    worst = (-1.0, "")
    for s in steps:
        k = s.worst
        ratio = s.ratios[k]
        n_over = sum(1 for r in s.ratios if r > 1.0)
        over += n_over
        total += len(s.ratios)
        where = f"step {s.step} configuration {k}"
        if math.isfinite(ratio):
            what = (f"max ratio {ratio:.3f} at configuration {k}/{len(s.ratios)}: {s.joints[k]} "
                    f"{s.required[k]:.3g} of {s.available[k]:.3g} N·m")
        else:
            what = f"no equilibrium at configuration {k}/{len(s.ratios)}"
        print(f"step {s.step} (stance {s.stance}: {' '.join(s.limbs)}): {what}"
              + (f"; {n_over} over the limits" if n_over else ""))
        if ratio > worst[0]:
            worst = (ratio, f"{where}, {s.joints[k]}")
    if args.plot:
        plot_torques(steps, args.plot, f"{plan.robot}: joint torque ratio along the plan")
        print(f"plot: {args.plot}")
    print(f"largest ratio {worst[0]:.3f} ({worst[1]}); {over} of {total} configurations over "
          "their limits")
    return EXIT_OK if over == 0 else EXIT_NOT_FOUND
