"""Metrics and figures of runs."""

from .figures import plot_hold_run, save_figure
from .timeline_plots import assistive_fraction, mode_intervals, plot_task_timeline

__all__ = ["plot_hold_run", "save_figure",
           "assistive_fraction", "mode_intervals", "plot_task_timeline"]
