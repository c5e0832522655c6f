"""The pick-and-place diagram: the glass from where it stands to a goal target on the table.

The drinking diagram's scene, station, HMI and planner (same skill library: grasp, lift,
release, open, retract; no mouth, so no drink), with the glass as the object and the place
target ``task.place_offset`` from its start. ``planner.assistance: false``: the trigger only
toggles the hand (the participant moves in 3-D, as in UCF-MANUS's manual mode).
"""

import dataclasses

from pydrake.geometry import Meshcat

from ..parts import BuiltDiagram
from ..hmi import PICK_PLACE_SUBGOALS, MANUAL_PICK_PLACE_SUBGOALS
from ..assisted_task import (AssistedTaskScenario, add_arguments, apply_arguments, build_task,
                             check as _check)

__all__ = ["PickPlaceScenario", "SCHEMA", "add_arguments", "apply_arguments", "build", "check"]


@dataclasses.dataclass(frozen=True)
class PickPlaceScenario(AssistedTaskScenario):
    pass


SCHEMA = PickPlaceScenario


def check(scenario: PickPlaceScenario, where: str) -> None:
    _check(scenario, where)


def build(scenario: PickPlaceScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    return build_task(scenario, meshcat, {"assisted": PICK_PLACE_SUBGOALS,
                                          "manual": MANUAL_PICK_PLACE_SUBGOALS})
