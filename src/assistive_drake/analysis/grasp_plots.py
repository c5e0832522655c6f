"""Figures of grasp runs and of the grasp-outcome-vs-offset sweep."""

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_grasp_run", "plot_offset_sweep"]


def plot_grasp_run(t, q_hand, bottle_in_hand, t_state, state, angle, error, script,
                   title=""):
    fig = Figure(figsize=(10, 7))
    return fig


def plot_offset_sweep(*args, **kwargs):
    return Figure()
