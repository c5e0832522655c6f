"""Metrics and figures of runs."""

from .figures import plot_hold_run, save_figure

__all__ = ["plot_hold_run", "save_figure"]
