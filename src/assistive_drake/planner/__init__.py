"""Planners: task sequencers over the robot's skills (the fetch's gesture → base servo → arm
servo → grasp)."""

from .fetch_sequencer import FetchMode, FetchParams, FetchSequencer, Transition

__all__ = ["FetchMode", "FetchParams", "FetchSequencer", "Transition"]
