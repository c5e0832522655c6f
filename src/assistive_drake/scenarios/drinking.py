"""The drinking diagram: the DLR/BrainGate2 drinking task (Vogel et al. 2015, §6.3, Fig. 13).

Scene ``models/drinking.dmd.yaml``: arm7 with hand5 on the table edge, the half-full bottle
on the table, the user seated across. The simulated participant (96 channels,
Kalman-decoded 2-D velocity and LDA trigger from a shipped decoder file) steers the hand
parallel to the table; the assistive planner runs the skills a trigger asks for (grasp, lift,
drink, release, open, retract). Sub-goals: align with the bottle, trigger the grasp, bring it
to the mouth, trigger the drink, drink, trigger back, move above the table, trigger the
release. ``planner.assistance: false``: the trigger only toggles the hand (3-D decoder).
"""

import dataclasses

from pydrake.geometry import Meshcat

from ..parts import BuiltDiagram
from ..hmi import DRINKING_SUBGOALS, MANUAL_DRINKING_SUBGOALS
from ..assisted_task import (AssistedTaskScenario, add_arguments, apply_arguments, build_task,
                             check as _check)

__all__ = ["DrinkingScenario", "SCHEMA", "add_arguments", "apply_arguments", "build", "check"]


@dataclasses.dataclass(frozen=True)
class DrinkingScenario(AssistedTaskScenario):
    pass


SCHEMA = DrinkingScenario


def check(scenario: DrinkingScenario, where: str) -> None:
    _check(scenario, where)


def build(scenario: DrinkingScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    return build_task(scenario, meshcat, {"assisted": DRINKING_SUBGOALS,
                                          "manual": MANUAL_DRINKING_SUBGOALS})
