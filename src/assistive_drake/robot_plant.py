"""The robot's own plant: parsing our models, and the controllers' copy of the arm and hand.

A controller that needs the robot's kinematics or dynamics owns a *controller plant*
(DESIGN §3): :func:`make_robot_plant` builds it from a station, i.e. anything with
``plant`` (the scene's finalized plant), ``arm`` and ``hand`` (model instances, ``hand`` may
be None) and ``scenario`` (with ``directives``) -- a :class:`~assistive_drake.station.Station`
while its drivers are being added. Nothing here builds a Diagram.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import FlattenModelDirectives, ModelDirectives, Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (FixedOffsetFrame, FrameIndex, JointIndex,
                                    ModelInstanceIndex, PlanarJoint, SpatialInertia)

from .resources import package_map, package_xml

__all__ = ["flat_directives", "make_parser", "make_robot_plant", "robot_instances",
           "robot_state_permutation", "root_weld"]


def make_parser(plant: MultibodyPlant) -> Parser:
    """A parser that resolves ``package://assistive_drake/...`` to our models."""
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package_xml()))
    return parser


def flat_directives(scenario):
    """The model directives of ``scenario`` (anything with ``directives``) with every
    ``add_directives`` expanded."""
    return FlattenModelDirectives(
        ModelDirectives(directives=scenario.directives), package_map()).directives


def root_weld(plant: MultibodyPlant, instance: ModelInstanceIndex):
    """The joint that attaches ``instance`` to the rest of the plant."""
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        if (joint.child_body().model_instance() == instance
                and joint.parent_body().model_instance() != instance):
            return joint
    raise ValueError(f"model instance {plant.GetModelInstanceName(instance)} is not attached")


def make_robot_plant(station, *, hand_joints: bool = True, payload_frame: str = "",
                     time_step: float = 0.0, planar_base: bool = False) -> MultibodyPlant:
    """A finalized plant of the arm and (if present) the hand alone, as mounted in the station.

    The controller's own model: same files, same mounting pose (so gravity points the same
    way), arm first then hand, so its state is ``[q_arm, q_hand, v_arm, v_hand]``. With
    ``hand_joints=False`` the hand open (its joints at 0, within their limits: the hand
    driver's first target; not the scene's default posture, where a hand driver may let the
    fingers rest sagged under gravity) is one rigid body on the flange (its links' composite
    inertia, its frames) and the plant has the arm's joints only.
    With ``payload_frame`` (e.g. ``"tcp"``) a massless body ``payload`` is welded at that frame:
    a controller sets its mass in its own context to the load it carries (a grasped bottle).
    With ``planar_base`` the arm is mounted on a massless body ``moving_base`` (its own model
    instance) that a planar joint ``moving_base`` (x, y, yaw in the world's x-y plane) joins to
    the world, at the world origin: the model of an arm riding on a mobile base
    (:class:`~assistive_drake.base.BaseMotionTorque`).
    """
    scene = station.plant
    context = scene.CreateDefaultContext()
    if station.hand is not None:
        scene.SetPositions(context, station.hand, _open_posture(scene, station.hand))
    robot = MultibodyPlant(time_step=time_step)
    robot.set_name(f"{scene.GetModelInstanceName(station.arm)}_controller_plant")
    parser = make_parser(robot)
    directives = {d.add_model.name: d.add_model for d in flat_directives(station.scenario)
                  if d.add_model is not None}
    previous = None
    for instance in (station.arm, station.hand):
        if instance is None:
            continue
        name = scene.GetModelInstanceName(instance)
        weld = root_weld(scene, instance)
        if instance == station.hand and not hand_joints:
            added = _add_rigid_hand(robot, scene, context, instance, weld.child_body())
        else:
            (added,) = parser.AddModels(url=directives[name].file)
            robot.RenameModelInstance(added, name)
        X_PC = scene.CalcRelativeTransform(
            context, weld.parent_body().body_frame(), weld.child_body().body_frame())
        child = robot.GetBodyByName(weld.child_body().name(), added).body_frame()
        if previous is None:
            parent = robot.world_frame()
            if planar_base:
                base = robot.AddRigidBody("moving_base", robot.AddModelInstance("moving_base"),
                                          SpatialInertia.Zero())
                robot.AddJoint(PlanarJoint("moving_base", robot.world_frame(),
                                           base.body_frame(), np.zeros(3)))
                parent = base.body_frame()
            X_PC = scene.CalcRelativeTransform(
                context, scene.world_frame(), weld.child_body().body_frame())
        else:
            parent = robot.GetBodyByName(weld.parent_body().name(), previous).body_frame()
        robot.WeldFrames(parent, child, RigidTransform(X_PC))
        previous = added
    if payload_frame:
        frame = robot.GetFrameByName(payload_frame)
        body = robot.AddRigidBody("payload", frame.model_instance(), SpatialInertia.Zero())
        robot.WeldFrames(frame, body.body_frame())
    robot.Finalize()
    return robot


def _open_posture(plant: MultibodyPlant, instance) -> np.ndarray:
    """Every position of ``instance`` at 0, within its joint's limits."""
    return np.clip(np.zeros(plant.num_positions(instance)),
                   plant.GetPositionsFromArray(instance, plant.GetPositionLowerLimits()),
                   plant.GetPositionsFromArray(instance, plant.GetPositionUpperLimits()))


def _add_rigid_hand(robot: MultibodyPlant, scene: MultibodyPlant, scene_context, instance,
                    root) -> ModelInstanceIndex:
    """The hand open (``scene_context``'s posture) as ONE rigid body named after its root
    body, with the composite spatial inertia of all its links and every frame of the hand
    (``tcp``, ``palm``, ...) as a fixed frame on it. Same mass properties and frames as the
    welded links, one body instead of twenty: the kernel's M, g, C cost scales with bodies."""
    name = scene.GetModelInstanceName(instance)
    added = robot.AddModelInstance(name)
    M_RRo_R = scene.CalcSpatialInertia(scene_context, root.body_frame(),
                                       scene.GetBodyIndices(instance))
    body = robot.AddRigidBody(root.name(), added, M_RRo_R)
    for index in range(scene.num_frames()):
        frame = scene.get_frame(FrameIndex(index))
        if (frame.model_instance() != instance or frame.name() in ("", "__model__")
                or frame.index() == frame.body().body_frame().index()):
            continue
        X_RF = scene.CalcRelativeTransform(scene_context, root.body_frame(), frame)
        robot.AddFrame(FixedOffsetFrame(frame.name(), body.body_frame(), X_RF))
    return added


def robot_instances(station, *, hand_joints: bool = True) -> list:
    """The model instances whose joints the controller plant has: arm (and hand)."""
    hand = station.hand if hand_joints else None
    return [i for i in (station.arm, hand) if i is not None]


def robot_state_permutation(station, *, hand_joints: bool = True) -> np.ndarray:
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
