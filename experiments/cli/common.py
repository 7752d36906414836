"""What every ``stanceplan`` subcommand shares: the error type, exit codes, option parsers and
file helpers."""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

import numpy as np

EXIT_OK = 0
"""Success."""
EXIT_NOT_FOUND = 1
"""The command ran but its answer is negative: no plan found, plan not verified."""
EXIT_BAD_INPUT = 2
"""Bad input: arguments, files, scenarios, stances (one ``error:`` line on stderr)."""
EXIT_INTERNAL = 3
"""An internal error or a solver failure (one ``error: internal error: ...`` line, or
``error: solver failure: ...``; the traceback with STANCEPLAN_DEBUG=1)."""
EXIT_BROKEN_PIPE = 141
"""Standard output was closed early (e.g. ``| head``): 128 + SIGPIPE, as Unix tools do."""
EXIT_INTERRUPTED = 130
"""Ctrl-C (128 + SIGINT)."""

EXIT_CODES_EPILOG = (
    "exit status: 0 success; 1 no plan found / plan not verified; 2 bad input (one 'error:' "
    "line); 3 internal or solver failure (one 'error:' line, traceback with "
    "STANCEPLAN_DEBUG=1); 130 interrupted; 141 standard output closed early (broken pipe).")


class UsageError(Exception):
    """Bad command-line input: printed as one ``error:`` line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _float_option(name: str, *, allow_zero: bool = False):
    """argparse type: a finite number > 0 (or ≥ 0 with ``allow_zero``)."""
    requirement = "non-negative and finite" if allow_zero else "positive and finite"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
            raise argparse.ArgumentTypeError(f"{name} must be {requirement}, got {text!r}")
        return value

    return parse


def _positive_float(name: str):
    return _float_option(name)


def _nonnegative_float(name: str):
    return _float_option(name, allow_zero=True)


def _int_option(name: str, *, least: int, most: int | None = None, why: str = ""):
    """argparse type: a whole number from ``least`` (to ``most``; ``why`` says why)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if value < least or (most is not None and value > most):
            bounds = f"at least {least}" if most is None else f"from {least} to {most}"
            raise argparse.ArgumentTypeError(f"{name} must be {bounds}{why}, got {text!r}")
        return value

    return parse


def _positive_int(name: str):
    return _int_option(name, least=1)


def _seed(name: str):
    """argparse type: a whole number from 0 to :data:`planner.search.MAX_SEED`."""
    from planner.search import MAX_SEED

    return _int_option(name, least=0, most=MAX_SEED, why=" (OMPL's seeds are 32-bit)")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"stanceplan {version('stanceplan')}"
    except PackageNotFoundError:  # pragma: no cover - not installed
        return "stanceplan (not installed)"


def read_points(path: str) -> np.ndarray:
    """Read a CSV of CM positions with header ``x,y``; errors name the line."""
    if path == "-":
        lines = sys.stdin.read().splitlines()
        name = "<stdin>"
    else:
        try:
            lines = Path(path).read_text().splitlines()
        except OSError as exn:
            raise UsageError(f"{path}: cannot read: {exn.strerror or exn}") from None
        except UnicodeDecodeError:
            raise UsageError(f"{path}: not a text file") from None
        name = path
    rows = list(csv.reader(lines))
    numbered = [(i + 1, r) for i, r in enumerate(rows) if any(c.strip() for c in r)]
    if not numbered:
        raise UsageError(f"{name}: empty file: expected a header 'x,y'")
    header_line, header = numbered[0]
    header = [h.strip().lower() for h in header]
    if "x" not in header or "y" not in header:
        raise UsageError(f"{name}:{header_line}: expected a header 'x,y', got "
                         f"{','.join(header)!r}")
    ix, iy = header.index("x"), header.index("y")
    out = []
    for line, row in numbered[1:]:
        if len(row) != len(header):
            raise UsageError(f"{name}:{line}: expected {len(header)} fields, got {len(row)}")
        try:
            x, y = float(row[ix]), float(row[iy])
        except ValueError:
            raise UsageError(f"{name}:{line}: not a number in {','.join(row)!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise UsageError(f"{name}:{line}: non-finite value in {','.join(row)!r}")
        out.append((x, y))
    return np.array(out, dtype=float).reshape(-1, 2)


def _ensure_parent(path: str) -> None:
    parent = Path(path).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exn:
        raise UsageError(f"{path}: cannot create folder: {exn.strerror or exn}") from None


def _write(path: str, text: str) -> None:
    _ensure_parent(path)
    try:
        Path(path).write_text(text)
    except OSError as exn:
        raise UsageError(f"{path}: cannot write: {exn.strerror or exn}") from None
