"""The independent formulations the tests check against (experiments/independent_formulation.py,
shared with the benchmarks)."""

from experiments.independent_formulation import (
    PaperFeasibility,
    PaperSupport,
    independent_margin_bounds,
    lp_extremal,
    lp_feasible,
    paper_extremal,
    paper_feasible,
    skew,
)

__all__ = ["PaperFeasibility", "PaperSupport", "independent_margin_bounds", "lp_extremal",
           "lp_feasible", "paper_extremal", "paper_feasible", "skew"]
