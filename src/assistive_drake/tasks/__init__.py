"""Assisted tasks: the one assisted-task diagram (:mod:`.assisted_task`) and its metrics.

A task -- drinking, pick-and-place, or a new one -- is a scenario file of the
``assisted_task`` diagram (scene, skill library, the participant's sub-goals, success
criteria), not a module: see ``diagrams/drinking.scenario.yaml``.
"""

from .assisted_task import (AssistedTaskScenario, PlannerConfig, SuccessCriteria, TaskConfig,
                            TaskOptions, TaskPerception, apply_options)
from .task_metrics import attach_metrics

__all__ = ["AssistedTaskScenario", "PlannerConfig", "SuccessCriteria", "TaskConfig",
           "TaskOptions", "TaskPerception", "apply_options", "attach_metrics"]
