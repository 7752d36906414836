"""Where robot description files live: example-robot-data's share folder, and ours."""

from __future__ import annotations

import functools
import sysconfig
from importlib import metadata
from pathlib import Path

from .exceptions import ModelDataError

OWN_DATA = Path(__file__).resolve().parent / "data"
"""The URDF/SRDF files shipped with stanceplan (the climber)."""

ROBOT_FILES = Path(__file__).resolve().parent / "robot_files"
"""The shipped robot files (``robots/robot_files/``), loadable by their names."""


@functools.cache
def example_robot_data_share() -> Path:
    """``<prefix>/share`` of the installed example-robot-data wheel (it ships data only).

    Found from the installed distribution's file list, falling back to the interpreter's
    ``purelib`` folder; never a hard-coded path.
    """
    candidates = []
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        for f in dist.files or ():
            parts = Path(str(f)).parts
            if "example-robot-data" in parts and "share" in parts:
                share_index = parts.index("share")
                candidates.append(Path(str(dist.locate_file(Path(*parts[:share_index + 1])))))
                break
        candidates.append(Path(str(dist.locate_file("cmeel.prefix/share"))))
    candidates.append(Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share")
    for c in candidates:
        if (c / "example-robot-data" / "robots").is_dir():
            return c
    raise ModelDataError("example-robot-data is not installed (pip install example-robot-data)")


def example_robot_data_robots() -> Path:
    """The ``robots`` folder of example-robot-data."""
    return example_robot_data_share() / "example-robot-data" / "robots"
