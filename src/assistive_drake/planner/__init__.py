"""Planners: the assistive planner over a skill library (the drinking and pick-and-place
tasks) and the fetch's sequencer (over the ``fetch`` library)."""

from .assistive_planner import (FREE_MODES, SAFE_STOP, AssistivePlanner, PlannerEvent,
                                PlannerParams, PlannerTransition)
from .fetch_sequencer import FetchParams, FetchSequencer, Transition
from .skills import FREE, Skill, SkillExit, SkillLibrary, SkillWhen, load_library

__all__ = ["AssistivePlanner", "FREE", "FREE_MODES", "FetchParams", "FetchSequencer",
           "PlannerEvent", "PlannerParams", "PlannerTransition", "SAFE_STOP", "Skill",
           "SkillExit", "SkillLibrary", "SkillWhen", "Transition", "load_library"]
