"""Every scene with hand5 on arm7's flange ignores the robot's self-collision: the arm's and
the hand's own pairs (their SDF groups) and the hand's against the arm's (the scenes' group),
while the robot still collides with the table, the user and the objects."""

import pytest
from pydrake.multibody.parsing import LoadModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.resources import models_dir
from assistive_drake.robot_plant import make_parser

SCENES = ["drinking", "drinking_face", "face_tracking", "fetch", "grasp", "pick_place", "scene",
          "workcell"]


def candidate_instances(scene):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    ProcessModelDirectives(LoadModelDirectives(str(models_dir() / f"{scene}.dmd.yaml")),
                           plant, make_parser(plant))
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    return {frozenset(plant.GetBodyFromFrameId(inspector.GetFrameId(g)).model_instance()
                      for g in pair)
            for pair in inspector.GetCollisionCandidates()}, plant


@pytest.mark.parametrize("scene", SCENES)
def test_the_robot_does_not_collide_with_itself(scene):
    pairs, plant = candidate_instances(scene)
    arm, hand = (plant.GetModelInstanceByName(n) for n in ("arm7", "hand5"))
    assert frozenset([arm, hand]) not in pairs
    assert frozenset([arm]) not in pairs and frozenset([hand]) not in pairs
    others = {i for pair in pairs for i in pair} - {arm, hand}
    assert others, "the robot collides with nothing"
    for instance in (arm, hand):
        assert any(instance in pair and len(pair) == 2 for pair in pairs)


@pytest.mark.parametrize("scene,objects", [("drinking", {"bottle"}), ("drinking_face", {"bottle"}),
                                           ("pick_place", {"bottle", "glass"})])
def test_the_task_scenes_hold_their_objects(scene, objects):
    """The drinking tasks' scenes hold the bottle only (a glass nothing of theirs touches cost
    ~9 % of a trial); pick_place's adds the glass it moves."""
    _, plant = candidate_instances(scene)
    free = {plant.GetModelInstanceName(joint.model_instance())
            for joint in map(plant.get_joint, plant.GetJointIndices())
            if joint.num_positions() == 7}  # a free body's quaternion floating joint
    assert free == objects
