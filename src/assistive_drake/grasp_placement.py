"""Where the hand is put relative to the object: the placement, its poses, the arm's IK.

Functions of a station (anything with ``plant``, ``arm``, ``hand``, ``bottle``: a
:class:`~assistive_drake.station.Station`, or :func:`probe_station`'s plant alone); the
grasp, reach and assisted-task diagrams start their arm with them, and
:mod:`assistive_drake.experiments.placement` runs placements in a built grasp diagram.
Nothing here builds a Diagram.
"""

# No `from __future__ import annotations`: yaml_load_typed reads GraspPlacement's types.
import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.parsing import ModelDirectives, ProcessModelDirectives
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve

from .robot_plant import make_parser
from .validation import ScenarioError, check_number

__all__ = ["GraspPlacement", "arm_posture_hook", "nominal_grasp_pose", "placement_poses",
           "probe_station", "solve_arm_ik"]


@dataclasses.dataclass(frozen=True)
class GraspPlacement:
    """Where the hand is put relative to the bottle (hand frame of the nominal grasp)."""
    offset_x: float = 0.0
    """Bottle axis point relative to the TCP along the stacking direction (up), m."""
    offset_y: float = 0.0
    """Lateral: toward the four fingers (+) or the thumb (−), m."""
    offset_z: float = 0.0
    """Along the approach axis: + puts the bottle further from the palm, m."""
    roll_deg: float = 0.0
    """Rotation of the hand about its approach axis, deg."""
    pitch_deg: float = 0.0
    """Rotation of the hand about its y axis (tilts the fingers against the bottle), deg."""

    def check(self, where: str, key: str) -> None:
        for name, limit in (("offset_x", 0.1), ("offset_y", 0.1), ("offset_z", 0.1),
                            ("roll_deg", 45.0), ("pitch_deg", 45.0)):
            check_number(where, f"{key}.{name}", getattr(self, name), low=-limit, high=limit)


def probe_station(scenario, object_instance: str, where: str = "",
                  object_key: str = "bottle.model_instance"):
    """The scene's plant alone (no drivers, no scene graph), with ``plant``, ``arm``,
    ``hand`` and ``bottle`` (the object to grasp): enough for :func:`nominal_grasp_pose` and
    :func:`solve_arm_ik`."""
    plant = MultibodyPlant(scenario.plant_config.time_step)
    ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant,
                           make_parser(plant))
    plant.Finalize()
    names = (scenario.drivers.arm.model_instance, scenario.drivers.hand.model_instance,
             object_instance)
    keys = ("drivers.arm.model_instance", "drivers.hand.model_instance", object_key)
    for name, key in zip(names, keys):
        if not plant.HasModelInstanceNamed(name):
            raise ScenarioError(f"{where or scenario.source}: {key}: no model instance named "
                                f"{name!r} in the directives")
    arm, hand, bottle = (plant.GetModelInstanceByName(n) for n in names)
    return dataclasses.make_dataclass("Probe", ["plant", "arm", "hand", "bottle"])(
        plant, arm, hand, bottle)


def arm_posture_hook(model_instance: str, q):
    """A ``pre_finalize`` hook of :func:`~assistive_drake.station.add_station` that makes
    ``q`` the default of the arm's one-DoF joints (the kernel starts where the arm is)."""
    def hook(plant, parser):
        arm = plant.GetModelInstanceByName(model_instance)
        joints = [plant.get_joint(j) for j in plant.GetJointIndices(arm)]
        for joint, value in zip([j for j in joints if j.num_positions() == 1], q):
            joint.set_default_positions([value])
    return hook


def nominal_grasp_pose(station, p_W=None) -> RigidTransform:
    """X_WT of the aligned grasp: TCP on the bottle's axis at its centre, hand x up, hand z
    (approach) horizontal from the arm's base toward the bottle. ``p_W``: at that point
    instead (a row of objects' centre: the hand aimed at none of them)."""
    plant = station.plant
    context = plant.CreateDefaultContext()
    base = plant.GetFrameByName("base", station.arm).CalcPoseInWorld(context).translation()
    if p_W is None:
        p_W = plant.GetFrameByName("center", station.bottle).CalcPoseInWorld(
            context).translation()
    p_W = np.asarray(p_W, dtype=float)
    approach = (p_W - base) * [1.0, 1.0, 0.0]
    approach /= np.linalg.norm(approach)
    up = np.array([0.0, 0.0, 1.0])
    R = RotationMatrix(np.column_stack([up, np.cross(approach, up), approach]))
    return RigidTransform(R, p_W)


def placement_poses(station, placement: GraspPlacement, approach_distance: float):
    """(X_WT at the grasp, X_WT at the start of the approach, approach direction in world)."""
    X = nominal_grasp_pose(station)
    R_nom = X.rotation()
    offset = np.array([placement.offset_x, placement.offset_y, placement.offset_z])
    p_T = X.translation() - R_nom @ offset
    R = (R_nom @ RotationMatrix.MakeZRotation(math.radians(placement.roll_deg))
         @ RotationMatrix.MakeYRotation(math.radians(placement.pitch_deg)))
    approach = np.array(R_nom.matrix()[:, 2])
    grasp = RigidTransform(R, p_T)
    start = RigidTransform(R, p_T - approach_distance * approach)
    return grasp, start, approach


def solve_arm_ik(station, X_WT: RigidTransform, q_guess=None) -> np.ndarray:
    """Arm joint positions putting the hand's ``tcp`` at ``X_WT`` (ValueError if none);
    ``q_guess`` (default: the plant's default arm posture) is the start and the cost's
    centre."""
    plant = station.plant
    context = plant.CreateDefaultContext()
    tcp = plant.GetFrameByName("tcp", station.hand)
    ik = InverseKinematics(plant, with_joint_limits=True)
    p = X_WT.translation()
    ik.AddPositionConstraint(tcp, [0, 0, 0], plant.world_frame(), p - 1e-5, p + 1e-5)
    ik.AddOrientationConstraint(tcp, RotationMatrix(), plant.world_frame(), X_WT.rotation(),
                                1e-4)
    q0 = plant.GetPositions(context)
    arm = np.array([plant.get_joint(j).position_start() for j in plant.GetJointIndices(station.arm)
                    if plant.get_joint(j).num_positions() == 1])
    fixed = np.setdiff1d(np.arange(len(q0)), arm)
    prog = ik.get_mutable_prog()
    prog.AddBoundingBoxConstraint(q0[fixed], q0[fixed], ik.q()[fixed])
    guess = q0[arm] if q_guess is None else np.asarray(q_guess, dtype=float)
    prog.AddQuadraticErrorCost(1e-3 * np.eye(len(arm)), guess, ik.q()[arm])
    q_init = q0.copy()
    q_init[arm] = guess
    result = Solve(prog, q_init)
    if not result.is_success():
        raise ValueError(f"grasp: no arm posture puts the TCP at {np.round(p, 4).tolist()} "
                         f"with the requested orientation")
    return result.GetSolution(ik.q())[arm]
