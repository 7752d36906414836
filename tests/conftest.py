"""Shared fixtures: the benchmark stances shipped in experiments/stances/."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

from equilibrium import Stance

STANCE_DIR = Path(__file__).resolve().parent.parent / "experiments" / "stances"
STANCE_NAMES = sorted(p.stem for p in STANCE_DIR.glob("*.json"))

settings.register_profile("default", deadline=None, print_blob=True)
settings.load_profile("default")


def load_stance(name: str) -> Stance:
    """A shipped benchmark stance by name."""
    return Stance.load(STANCE_DIR / f"{name}.json")


@pytest.fixture(params=STANCE_NAMES)
def shipped_stance(request) -> Stance:
    """Each shipped benchmark stance in turn."""
    return load_stance(request.param)
