"""Planners: the skill machine's core (modes, state layout, transitions, exits), the assistive
planner over a skill library (the drinking and pick-and-place tasks) and the fetch's sequencer
(over the ``fetch`` library); shared autonomy (goal inference, policy blending, hindsight
optimisation) and the UCF-MANUS move suggestion."""

from .assistive_planner import AssistivePlanner, PlannerEvent, PlannerParams
from .fetch_sequencer import FetchParams, FetchSequencer
from .goal_inference import GoalInference, GoalInferenceParams
from .hindsight_assistance import HindsightAssistance, HindsightParams
from .move_suggestion import MoveSuggestion, MoveSuggestionParams
from .policy_blending import PolicyBlending, PolicyBlendingParams
from .skill_machine import (FREE, FREE_MODES, SAFE_STOP, WAIT, SkillModes, StateLayout,
                            Suggestion, Transition)
from .skills import Skill, SkillExit, SkillLibrary, SkillWhen, load_library

__all__ = ["AssistivePlanner", "FREE", "FREE_MODES", "FetchParams", "FetchSequencer",
           "GoalInference", "GoalInferenceParams", "HindsightAssistance", "HindsightParams",
           "MoveSuggestion", "MoveSuggestionParams", "PolicyBlending", "PolicyBlendingParams",
           "PlannerEvent", "PlannerParams", "SAFE_STOP", "Skill", "SkillExit", "SkillLibrary",
           "SkillModes", "SkillWhen", "StateLayout", "Suggestion", "Transition", "WAIT",
           "load_library"]
