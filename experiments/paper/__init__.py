"""Reproduction of the paper's results (Bretl & Lall 2008): one function per figure.

``run_paper`` runs them all (``stanceplan experiment paper``); each figure is also a function a
user can call on a stance of their own: :func:`compare_approximations` (Figs. 2, 6),
:func:`iterations_vs_eps` (Figs. 5, 13), :func:`amortisation` and :func:`snapshots`
(Figs. 9, 10, Theorem 2), :func:`misclassification_rates`.
"""

from .examples import TightExample, paper_tripod, slope_quadruped, tight_example, wall_climber
from .fig5_iterations import eta_of_eps, iterations_vs_eps, plot_iterations
from .fig6_approximations import compare_approximations, plot_error_vs_sides, plot_fig6
from .fig9_amortisation import amortisation, plot_fig9, plot_fig10, sampling_set, snapshots
from .misclassification import misclassification_rates
from .run import PaperSettings, run_paper

__all__ = [
    "PaperSettings",
    "TightExample",
    "amortisation",
    "compare_approximations",
    "eta_of_eps",
    "iterations_vs_eps",
    "misclassification_rates",
    "paper_tripod",
    "plot_error_vs_sides",
    "plot_fig6",
    "plot_fig9",
    "plot_fig10",
    "plot_iterations",
    "run_paper",
    "sampling_set",
    "slope_quadruped",
    "snapshots",
    "tight_example",
    "wall_climber",
]
