"""The station: a discrete ``MultibodyPlant`` and ``SceneGraph`` built from a scenario.

:func:`add_station` adds the plant of a scenario's model directives to a ``DiagramBuilder``;
:func:`make_robot_plant` builds the controller's own copy of the arm and hand.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import (FlattenModelDirectives, ModelDirectives, Parser,
                                       ProcessModelDirectives)
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import (JointIndex, ModelInstanceIndex, RotationalInertia,
                                    SpatialInertia)
from pydrake.systems.framework import Context, DiagramBuilder
from pydrake.geometry import SceneGraph

from .resources import package_xml
from .scenario import BOTTLE_FILL_MASS_KG, Scenario, ScenarioError, package_map

__all__ = ["Station", "add_station", "bottle_spatial_inertia", "make_parser",
           "make_robot_plant", "robot_instances", "robot_state_permutation"]

#: Geometry of the 0.5 L bottle model (models/bottle.sdf): radius, height, shell mass.
BOTTLE_RADIUS_M = 0.036
BOTTLE_HEIGHT_M = 0.20
_BOTTLE_SHELL_KG = BOTTLE_FILL_MASS_KG["empty"]


@dataclasses.dataclass
class Station:
    """The plant and scene graph of a scenario, and the model instances we address."""
    scenario: Scenario
    plant: MultibodyPlant
    scene_graph: SceneGraph
    arm: ModelInstanceIndex | None
    """None when the scenario's ``arm_model`` is empty (a scene without an arm)."""
    hand: ModelInstanceIndex | None
    bottle: ModelInstanceIndex | None

    def set_default_parameters(self, plant_context: Context) -> None:
        """Applies what the scenario sets at run time (the bottle's fill) to a context."""
        if self.bottle is None:
            return
        (body_index,) = self.plant.GetBodyIndices(self.bottle)
        body = self.plant.get_body(body_index)
        body.SetSpatialInertiaInBodyFrame(
            plant_context, bottle_spatial_inertia(self.scenario.bottle.fill))


def make_parser(plant: MultibodyPlant) -> Parser:
    """A parser that resolves ``package://assistive_drake/...`` to our models."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package_xml()))
    return parser


def _instance(plant: MultibodyPlant, name: str, scenario: Scenario, key: str,
              required: bool) -> ModelInstanceIndex | None:
    if plant.HasModelInstanceNamed(name):
        return plant.GetModelInstanceByName(name)
    if required:
        raise ScenarioError(f"{scenario.source}: {key}: no model instance named '{name}' "
                            f"in the directives")
    return None


def add_station(builder: DiagramBuilder, scenario: Scenario) -> Station:
    """Adds the scenario's plant (named ``plant``) and scene graph to ``builder``."""
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    parser = make_parser(plant)
    try:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    except Exception as e:
        raise ScenarioError(f"{scenario.source}: directives: {' '.join(str(e).split())}") \
            from None
    plant.Finalize()
    return Station(
        scenario=scenario, plant=plant, scene_graph=scene_graph,
        arm=_instance(plant, scenario.arm_model, scenario, "arm_model",
                      bool(scenario.arm_model)) if scenario.arm_model else None,
        hand=_instance(plant, scenario.hand_model, scenario, "hand_model", False),
        bottle=_instance(plant, scenario.bottle.model_instance, scenario,
                         "bottle.model_instance", False))


def bottle_spatial_inertia(fill: str) -> SpatialInertia:
    """Spatial inertia of the bottle about its body origin (bottom centre, z up).

    A thin-walled PET shell (cap included) plus a solid column of water whose height is the
    fill fraction of the bottle; both are cylinders of the bottle's radius.
    """
    mass = BOTTLE_FILL_MASS_KG[fill]
    r, h = BOTTLE_RADIUS_M, BOTTLE_HEIGHT_M
    m_s = _BOTTLE_SHELL_KG
    I_side = m_s * (r**2 / 2 + h**2 / 12)  # thin-walled cylinder about its centre
    shell = SpatialInertia.MakeFromCentralInertia(
        m_s, [0, 0, h / 2], RotationalInertia(I_side, I_side, m_s * r**2))
    liquid_kg = mass - _BOTTLE_SHELL_KG
    if liquid_kg <= 0:
        return shell
    h_l = h * liquid_kg / (BOTTLE_FILL_MASS_KG["full"] - _BOTTLE_SHELL_KG)
    liquid = SpatialInertia.SolidCylinderWithMass(liquid_kg, r, h_l, [0, 0, 1])
    liquid = liquid.Shift([0, 0, -h_l / 2])  # about the bottom centre
    shell += liquid
    return shell


def _root_weld(plant: MultibodyPlant, instance: ModelInstanceIndex):
    """The joint that attaches ``instance`` to the rest of the plant."""
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        if (joint.child_body().model_instance() == instance
                and joint.parent_body().model_instance() != instance):
            return joint
    raise ValueError(f"model instance {plant.GetModelInstanceName(instance)} is not attached")


def make_robot_plant(station: Station, *, hand_joints: bool = True, payload_frame: str = "",
                     time_step: float = 0.0) -> MultibodyPlant:
    """A finalized plant of the arm and (if present) the hand alone, as mounted in the station.

    The controller's own model: same files, same mounting pose (so gravity points the same
    way), arm first then hand, so its state is ``[q_arm, q_hand, v_arm, v_hand]``. With
    ``hand_joints=False`` the hand's joints are welded at the scene's default (open) posture:
    the hand is one rigid payload on the flange and the plant has the arm's joints only.
    With ``payload_frame`` (e.g. ``"tcp"``) a massless body ``payload`` is welded at that frame:
    a controller sets its mass in its own context to the load it carries (a grasped bottle).
    """
    scene = station.plant
    context = scene.CreateDefaultContext()
    robot = MultibodyPlant(time_step=time_step)
    robot.set_name(f"{station.scenario.arm_model}_controller_plant")
    parser = make_parser(robot)
    directives = {d.add_model.name: d.add_model for d in _flat_directives(station.scenario)
                  if d.add_model is not None}
    previous = None
    for instance in (station.arm, station.hand):
        if instance is None:
            continue
        name = scene.GetModelInstanceName(instance)
        (added,) = parser.AddModels(url=directives[name].file)
        robot.RenameModelInstance(added, name)
        weld = _root_weld(scene, instance)
        X_PC = scene.CalcRelativeTransform(
            context, weld.parent_body().body_frame(), weld.child_body().body_frame())
        child = robot.GetBodyByName(weld.child_body().name(), added).body_frame()
        if previous is None:
            parent = robot.world_frame()
            X_PC = scene.CalcRelativeTransform(
                context, scene.world_frame(), weld.child_body().body_frame())
        else:
            parent = robot.GetBodyByName(weld.parent_body().name(), previous).body_frame()
        robot.WeldFrames(parent, child, RigidTransform(X_PC))
        if instance == station.hand and not hand_joints:
            _weld_joints(robot, added, scene, context, instance)
        previous = added
    if payload_frame:
        frame = robot.GetFrameByName(payload_frame)
        body = robot.AddRigidBody("payload", frame.model_instance(), SpatialInertia.Zero())
        robot.WeldFrames(frame, body.body_frame())
    robot.Finalize()
    return robot


def _weld_joints(robot: MultibodyPlant, added, scene: MultibodyPlant, scene_context,
                 instance) -> None:
    """Replaces every joint of ``added`` by a weld at the scene's default posture."""
    # (Before Finalize the per-instance index queries are empty: filter the full lists.)
    for index in robot.GetJointActuatorIndices():
        if robot.get_joint_actuator(index).model_instance() == added:
            robot.RemoveJointActuator(robot.get_joint_actuator(index))
    for index in robot.GetJointIndices():
        joint = robot.get_joint(index)
        if joint.model_instance() != added or joint.num_velocities() == 0:
            continue
        parent, child = joint.parent_body(), joint.child_body()
        X_PC = scene.CalcRelativeTransform(
            scene_context, scene.GetBodyByName(parent.name(), instance).body_frame(),
            scene.GetBodyByName(child.name(), instance).body_frame())
        robot.RemoveJoint(joint)
        robot.WeldFrames(parent.body_frame(), child.body_frame(), X_PC)


def robot_instances(station: Station, *, hand_joints: bool = True) -> list:
    """The model instances whose joints the controller plant has: arm (and hand)."""
    hand = station.hand if hand_joints else None
    return [i for i in (station.arm, hand) if i is not None]


def _flat_directives(scenario: Scenario):
    return FlattenModelDirectives(
        ModelDirectives(directives=scenario.directives), package_map()).directives


def robot_state_permutation(station: Station, *, hand_joints: bool = True) -> np.ndarray:
    """P with ``P @ [x_arm; x_hand] = [q_arm, q_hand, v_arm, v_hand]`` (x = [q; v] each).

    With ``hand_joints=False``: the identity on the arm's state ``[q_arm; v_arm]``.
    """
    sizes = []
    for instance in robot_instances(station, hand_joints=hand_joints):
        if instance is not None:
            sizes.append((station.plant.num_positions(instance),
                          station.plant.num_velocities(instance)))
    n = sum(nq + nv for nq, nv in sizes)
    P = np.zeros((n, n))
    row_q, row_v = 0, sum(nq for nq, _ in sizes)
    col = 0
    for nq, nv in sizes:
        P[row_q:row_q + nq, col:col + nq] = np.eye(nq)
        P[row_v:row_v + nv, col + nq:col + nq + nv] = np.eye(nv)
        row_q, row_v, col = row_q + nq, row_v + nv, col + nq + nv
    return P

