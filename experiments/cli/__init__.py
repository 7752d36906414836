"""The ``stanceplan`` command line.

Subcommands (``stanceplan SUBCOMMAND --help`` for each), one module per group:

* :mod:`.equilibrium_cmds`: ``region STANCE.json [--eps E] [--json OUT] [--plot OUT.png]``
  (PROJECT, Fig. 3); ``test STANCE.json POINTS.csv [--method test-sample|socp|project]
  [--eps E] [--margin R]`` (membership of CM positions, or of discs of radius R, as CSV
  ``x,y,feasible``); ``margin STANCE.json POINTS.csv [--accuracy A]`` (certified bounds on
  the distance to the region's boundary, as CSV ``x,y,lower,upper``).
* :mod:`.robot_cmds`: ``robots``; ``scenario list|show``.
* :mod:`.planning_cmds`: ``plan SCENARIO [--margin R] ...``; ``verify plan.json``; ``view``.
* :mod:`.torque_cmds`: ``torques PLAN.json [--plot FILE.png]`` (the largest joint-torque ratio
  |τ_j| / τ_max,j per step, recomputed with the minimum-max-ratio SOCP of
  :mod:`robots.torques`; exit 1 when some configuration is over its limits).
* :mod:`.experiment_cmds`: ``experiment paper|run|report``.

Exit status (:mod:`.common`): 0 success; 1 no plan found or plan not verified; 2 bad input
(one line ``error: ...`` on stderr); 3 an internal error or a solver failure (one line
``error: internal error: ...`` or ``error: solver failure: ...``; the traceback with
``STANCEPLAN_DEBUG=1``); 130 interrupted; 141 standard output closed early (broken pipe,
128 + SIGPIPE as Unix tools do, no message).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Sequence

from .common import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    EXIT_CODES_EPILOG,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_NOT_FOUND,
    EXIT_OK,
    UsageError,
    _Parser,
    _version,
    read_points,
)
from .equilibrium_cmds import add_margin, add_region, add_test, cmd_margin, cmd_region, cmd_test
from .experiment_cmds import add_experiment_parsers, cmd_experiment
from .planning_cmds import add_planning_parsers, cmd_plan, cmd_verify, cmd_view
from .robot_cmds import add_robot_parsers, cmd_robots, cmd_scenario
from .torque_cmds import add_torque_parsers, cmd_torques

__all__ = [
    "COMMANDS",
    "EXIT_BAD_INPUT",
    "EXIT_BROKEN_PIPE",
    "EXIT_INTERNAL",
    "EXIT_INTERRUPTED",
    "EXIT_NOT_FOUND",
    "EXIT_OK",
    "UsageError",
    "build_parser",
    "cmd_experiment",
    "cmd_margin",
    "cmd_plan",
    "cmd_region",
    "cmd_robots",
    "cmd_scenario",
    "cmd_test",
    "cmd_torques",
    "cmd_verify",
    "cmd_view",
    "main",
    "read_points",
]

DEBUG_VARIABLE = "STANCEPLAN_DEBUG"
"""Environment variable: when set (non-empty), internal errors also print their traceback."""


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    parser = _Parser(prog="stanceplan", description="Motion planning for legged and climbing "
                     "robots under exact static-equilibrium constraints.",
                     epilog=EXIT_CODES_EPILOG)
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    add_region(sub, EXIT_CODES_EPILOG)
    add_test(sub, EXIT_CODES_EPILOG)
    add_margin(sub, EXIT_CODES_EPILOG)
    add_robot_parsers(sub, EXIT_CODES_EPILOG)
    add_planning_parsers(sub, EXIT_CODES_EPILOG)
    add_torque_parsers(sub, EXIT_CODES_EPILOG)
    add_experiment_parsers(sub, EXIT_CODES_EPILOG)
    return parser


COMMANDS = {"region": cmd_region, "test": cmd_test, "margin": cmd_margin,
            "experiment": cmd_experiment, "robots": cmd_robots, "scenario": cmd_scenario,
            "verify": cmd_verify, "plan": cmd_plan, "view": cmd_view, "torques": cmd_torques}


def _is_bad_input(exn: BaseException) -> bool:
    """Errors that mean "fix your input": the packages' typed errors, solver failures aside."""
    from equilibrium import EquilibriumError, SolverError
    from planner.exceptions import PlannerError
    from robots.exceptions import RobotError

    from ..batch.errors import BatchError, StoreError

    if isinstance(exn, SolverError):
        return False
    return isinstance(exn, (UsageError, EquilibriumError, RobotError, PlannerError,
                            BatchError, StoreError))


def _is_solver_failure(exn: BaseException) -> bool:
    from equilibrium import SolverError

    return isinstance(exn, SolverError)


def _silence_stdout() -> None:
    """After a broken pipe: point stdout at /dev/null so that the interpreter's final flush
    does not raise again (Python's documented recipe for SIGPIPE)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout replaced (tests) or closed
        pass


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stanceplan`` console script; returns the exit status."""
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except Exception as exn:
        if _is_bad_input(exn):
            print(f"error: {exn}", file=sys.stderr)
            return EXIT_BAD_INPUT
        kind = "solver failure" if _is_solver_failure(exn) else "internal error"
        detail = f"{exn}" if _is_solver_failure(exn) else f"{type(exn).__name__}: {exn}"
        if os.environ.get(DEBUG_VARIABLE):
            traceback.print_exc(file=sys.stderr)
        else:
            detail += f" (set {DEBUG_VARIABLE}=1 for a traceback)"
        print(f"error: {kind}: {' '.join(detail.split())}", file=sys.stderr)
        return EXIT_INTERNAL
