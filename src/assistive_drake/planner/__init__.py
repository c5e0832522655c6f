"""Planners: the assistive planner over a skill library (the drinking and pick-and-place
tasks), the simulated participant's task sub-goals, and the fetch's sequencer (over the
``fetch`` library)."""

from .assistive_planner import (FREE_MODES, SAFE_STOP, AssistivePlanner, PlannerEvent,
                                PlannerParams, PlannerTransition)
from .fetch_sequencer import FetchParams, FetchSequencer, Transition
from .participant_task import (DRINKING_SUBGOALS, MANUAL_DRINKING_SUBGOALS,
                               MANUAL_PICK_PLACE_SUBGOALS, PICK_PLACE_SUBGOALS, ParticipantTask,
                               SubGoal)
from .skills import FREE, Skill, SkillExit, SkillLibrary, SkillWhen, load_library

__all__ = ["AssistivePlanner", "DRINKING_SUBGOALS", "FREE", "FREE_MODES", "FetchParams",
           "FetchSequencer", "MANUAL_DRINKING_SUBGOALS", "MANUAL_PICK_PLACE_SUBGOALS",
           "PICK_PLACE_SUBGOALS", "ParticipantTask", "PlannerEvent", "PlannerParams",
           "PlannerTransition", "SAFE_STOP", "Skill", "SkillExit", "SkillLibrary", "SkillWhen",
           "SubGoal", "Transition", "load_library"]
