"""The assistance a task runs with (``planner.assistance``): which skill library, and which
shared-autonomy policy stands between the decoded velocity and the planner (issue 28).

=================  ============  ==========================================================
``assistance``     library       the decoded velocity in free control, hand empty
=================  ============  ==========================================================
``manual``         ``manual``    passes (the trigger toggles the hand; DLR's comparison,
                                 UCF-MANUS's manual mode). ``false``/``off`` say the same.
``skills``         ``assisted``  passes (the DLR skill machine: grasp, lift, drink,
                                 release). ``true``/``on`` say the same.
``blend``          ``manual``    blended with the robot's policy toward the most likely
                                 object (:class:`~..planner.PolicyBlending`)
``hindsight``      ``manual``    plus the hindsight-optimisation action
                                 (:class:`~..planner.HindsightAssistance`)
``skills+blend``   ``assisted``  as ``blend``, then the skills: DLR §7's "supporting the
                                 alignment of the hand with the object"
``skills+hindsight`` ``assisted``  as ``hindsight``, then the skills
=================  ============  ==========================================================

Both policies read a :class:`~..planner.GoalInference` posterior over the task's candidate
objects (``task.clutter``; without clutter, the one object) and aim at their approach lines
(:class:`~..planner.ApproachGoals`). ``suggestion`` and ``one_click`` (UCF-MANUS) are not
in the task diagram yet: asked for, they are refused with the reason.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses

import numpy as np
from pydrake.systems.primitives import MatrixGain

from ..control import EventLevelGovernor, EventLevelParams
from ..planner import (GoalInference, GoalInferenceParams, HindsightAssistance, HindsightParams,
                       PolicyBlending, PolicyBlendingParams)
from ..planner.approach_goals import ApproachGoals
from ..planner.mode_gate import ModeGate
from ..validation import ScenarioError, check_number

__all__ = ["ASSISTANCE", "SharedAutonomyConfig", "add_event_levels", "add_shared_autonomy",
           "assistance_mode", "library_of", "sharing_of"]

#: Each assistance: (skill library, shared-autonomy policy or "").
ASSISTANCE = {
    "manual": ("manual", ""),
    "skills": ("assisted", ""),
    "blend": ("manual", "blend"),
    "hindsight": ("manual", "hindsight"),
    "skills+blend": ("assisted", "blend"),
    "skills+hindsight": ("assisted", "hindsight"),
}
_ALIASES = {"on": "skills", "off": "manual"}
_NOT_YET = {
    "suggestion": "the UCF move-suggestion FSM exists (planner.MoveSuggestion) but the "
                  "participant does not follow suggestions yet",
    "one_click": "the one-click approach needs the gripper camera's detection in the task "
                 "diagram, which it does not have yet",
}


def assistance_mode(value, where: str, key: str = "planner.assistance") -> str:
    """The canonical name of an ``assistance`` value (a bool, ``on``/``off`` or a name of
    :data:`ASSISTANCE`); one-line ScenarioError otherwise."""
    if isinstance(value, bool):
        return "skills" if value else "manual"
    if isinstance(value, str):
        name = _ALIASES.get(value, value)
        if name in ASSISTANCE:
            return name
        if name in _NOT_YET:
            raise ScenarioError(f"{where}: {key}: {name!r} is not available in the task "
                                f"diagram yet: {_NOT_YET[name]}")
    raise ScenarioError(f"{where}: {key}: expected one of {', '.join(ASSISTANCE)} (or true/"
                        f"false, on/off), got {value!r}")


def library_of(mode: str) -> str:
    return ASSISTANCE[mode][0]


def sharing_of(mode: str) -> str:
    return ASSISTANCE[mode][1]


@dataclasses.dataclass(frozen=True)
class SharedAutonomyConfig:
    """The parts of shared autonomy (``dims`` of each comes from the HMI)."""
    inference: GoalInferenceParams = dataclasses.field(default_factory=GoalInferenceParams)
    blend: PolicyBlendingParams = dataclasses.field(default_factory=PolicyBlendingParams)
    hindsight: HindsightParams = dataclasses.field(default_factory=HindsightParams)
    lookahead_m: float = 0.03
    """How far ahead of the hand on an object's approach line the robot's help aims, m
    (:class:`~..planner.approach_goals.ApproachGoals`; the participant's own slow-down
    distance, speed 0.12 m/s over gain 4 /s)."""

    def check(self, where: str, key: str) -> None:
        self.inference.check(where, f"{key}.inference")
        self.blend.check(where, f"{key}.blend")
        self.hindsight.check(where, f"{key}.hindsight")
        check_number(where, f"{key}.lookahead_m", self.lookahead_m, low=0.0, high=0.5)


def _tcp_position(builder, X_WT, name: str):
    select = np.zeros((3, 7))
    select[:, 4:] = np.eye(3)
    gain = builder.AddNamedSystem(name, MatrixGain(select))
    builder.Connect(X_WT, gain.get_input_port())
    return gain.get_output_port()


def add_shared_autonomy(builder, sharing: str, config: SharedAutonomyConfig, *, velocity,
                        X_WT, p_WGoals, n_goals: int, dims: int, mode, move: int) -> dict:
    """Goal inference and the ``sharing`` policy (``blend`` or ``hindsight``) between the
    decoded ``velocity`` and the planner, active in planner mode ``move`` (free control,
    hand empty). Returns the systems by name and ``velocity``: the port the planner's
    velocity input takes."""
    p_WT = _tcp_position(builder, X_WT, "assist_tcp_position")
    inference = builder.AddNamedSystem("goal_inference", GoalInference(
        n_goals, dataclasses.replace(config.inference, dims=dims)))
    approach = builder.AddNamedSystem("approach_goals", ApproachGoals(
        n_goals, config.lookahead_m))
    if sharing == "blend":
        policy = PolicyBlending(n_goals, dataclasses.replace(config.blend, dims=dims))
    else:
        policy = HindsightAssistance(n_goals, dataclasses.replace(config.hindsight, dims=dims))
    policy = builder.AddNamedSystem(sharing, policy)
    gate = builder.AddNamedSystem("assist_gate", ModeGate(dims, [move]))
    builder.Connect(velocity, inference.GetInputPort("velocity"))
    builder.Connect(p_WT, inference.GetInputPort("p_WT"))
    builder.Connect(p_WGoals, inference.GetInputPort("p_WGoals"))
    builder.Connect(gate.get_output_port_inactive(), inference.GetInputPort("reset"))
    builder.Connect(X_WT, approach.get_input_port_X_WT())
    builder.Connect(p_WGoals, approach.get_input_port_p_WGoals())
    builder.Connect(velocity, policy.GetInputPort("velocity"))
    builder.Connect(p_WT, policy.GetInputPort("p_WT"))
    builder.Connect(approach.get_output_port_p_WApproach(), policy.GetInputPort("p_WGoals"))
    builder.Connect(inference.GetOutputPort("posterior"), policy.GetInputPort("posterior"))
    builder.Connect(policy.GetOutputPort("velocity"), gate.get_input_port_active())
    builder.Connect(velocity, gate.get_input_port_passive())
    builder.Connect(mode, gate.get_input_port_mode())
    return {"systems": {"goal_inference": inference, "approach_goals": approach,
                        sharing: policy, "assist_gate": gate},
            "velocity": gate.get_output_port_output(),
            "user_share": policy.GetOutputPort("user_share"),
            "posterior": inference.GetOutputPort("posterior"),
            "entropy": inference.GetOutputPort("entropy")}


def add_event_levels(builder, params: EventLevelParams, *, V_WT_commanded, X_WT, p_WObjects,
                     n_objects: int, mode, move: int) -> dict:
    """The UCF event levels and object-proximity velocity reduction between the planner's
    command and the kernel, in planner mode ``move`` (free control, hand empty: holding an
    object, it would be "near" the one in the hand; a skill's motion is the robot's own)."""
    governor = builder.AddNamedSystem("event_levels", EventLevelGovernor(n_objects, params))
    gate = builder.AddNamedSystem("event_gate", ModeGate(6, [move]))
    builder.Connect(V_WT_commanded, governor.GetInputPort("V_WT_commanded"))
    builder.Connect(X_WT, governor.GetInputPort("X_WT"))
    builder.Connect(p_WObjects, governor.GetInputPort("p_WObjects"))
    builder.Connect(governor.GetOutputPort("V_WT"), gate.get_input_port_active())
    builder.Connect(V_WT_commanded, gate.get_input_port_passive())
    builder.Connect(mode, gate.get_input_port_mode())
    return {"systems": {"event_levels": governor, "event_gate": gate},
            "V_WT": gate.get_output_port_output(),
            "event_level": governor.GetOutputPort("event_level")}
