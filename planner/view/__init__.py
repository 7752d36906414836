"""Meshcat views of scenarios, stances, support regions and plans (imports meshcat: only the
command line and user scripts import this package)."""

from .local_window import LocalWindow, LoopbackServer
from .scene import Viewer, scenario_from_plan

__all__ = ["LocalWindow", "LoopbackServer", "Viewer", "scenario_from_plan"]
