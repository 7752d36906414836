"""2-D plots of a plan: each stance's support region with the CM track over it (PNG)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from equilibrium import Contact, RegionStatus, Stance, project, support_polygon
from planner import Plan

from .paper.plotting import closed, pyplot, save


def cm_tracks(plan: Plan) -> list[np.ndarray]:
    """The CM (m) of every configuration, one array per step."""
    model = pin.buildModelsFromUrdf(plan.urdf, package_dirs=plan.package_dirs,
                                    root_joint=pin.JointModelFreeFlyer())[0]
    # The CM does not depend on extra (massless) contact frames: none are needed here.
    data = model.createData()
    return [np.array([pin.centerOfMass(model, data, q) for q in step.path]) for step in plan.steps]


def plot_cm_track(plan: Plan, path: str | Path, max_panels: int = 24) -> Path:
    """One panel per step: the stance's exact region (PROJECT), its support polygon, the
    contacts, and the CM's track during the step (green start, red end)."""
    tracks = cm_tracks(plan)
    steps = plan.steps[:max_panels]
    cols = min(4, len(steps))
    rows = math.ceil(len(steps) / cols)
    plt = pyplot()
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.6 * rows), squeeze=False)
    for k, (ax, step) in enumerate(zip(axes.ravel(), steps, strict=False)):
        contacts = plan.stances[step.stance]
        holds = [plan.holds[c["hold"]] for c in contacts]
        stance = Stance.make([Contact.make(h["position"], h["normal"], h["friction"],
                                           h.get("max_normal_force")) for h in holds],
                             plan.mass, plan.gravity)
        region = project(stance, 1e-5)
        if region.status is not RegionStatus.EMPTY and len(region.inner) >= 3:
            r = closed(region.inner)
            ax.fill(r[:, 0], r[:, 1], color="tab:green", alpha=0.3, label="support region")
        sp = closed(support_polygon(stance))
        if len(sp) >= 2:
            ax.plot(sp[:, 0], sp[:, 1], "--", color="0.5", lw=1, label="support polygon")
        pos = np.array([h["position"] for h in holds])
        ax.plot(pos[:, 0], pos[:, 1], "k^", ms=6, label="contacts")
        t = tracks[k]
        ax.plot(t[:, 0], t[:, 1], "-", color="tab:blue", lw=1.5, label="CM track")
        ax.plot(t[0, 0], t[0, 1], "o", color="tab:green", ms=5)
        ax.plot(t[-1, 0], t[-1, 1], "o", color="tab:red", ms=5)
        limbs = ", ".join(c["limb"] for c in contacts)
        ax.set_title(f"step {k}: {len(contacts)} contacts ({limbs})", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(steps):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{plan.robot}: CM track over each stance's support region")
    return save(fig, Path(path))
