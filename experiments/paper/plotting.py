"""Matplotlib set-up shared by the paper's figures (Agg backend, imported lazily)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: Path) -> Path:
    """Save and close a figure."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    pyplot().close(fig)
    return path


def closed(poly: np.ndarray) -> np.ndarray:
    """The polygon with its first vertex repeated at the end (for plotting)."""
    poly = np.asarray(poly)
    return np.vstack([poly, poly[:1]]) if len(poly) else poly
