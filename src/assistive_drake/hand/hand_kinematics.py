"""Kinematics of the five-finger hand in its own palm frame (not a system).

:class:`HandKinematics` owns a plant of the hand alone, its palm welded to the world (so the
world frame *is* the palm frame ``palm_link``), and answers what the hand controller, the hand
driver and the grasp check need:

* the translational Jacobian J_f (3×3) of each fingertip point (frame ``<finger>_tip``) with
  respect to that finger's three joints (abduction, proximal, distal), in the palm frame;
* the *planned contact posture* of each finger on a known cylinder: the joint angles at which
  the closing finger first touches a cylinder of given radius whose axis runs along the palm's
  x axis (the finger stacking direction) through a given point, found with SceneGraph's
  signed-distance queries on the hand's own collision geometry;
* the contact normal at the fingertip in that posture.

Joint order everywhere is the hand model's position order, ``<finger>_abduction,
<finger>_proximal, <finger>_distal`` for ``thumb, index, middle, ring, little``.
"""

import dataclasses

import numpy as np
from pydrake.geometry import Cylinder
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from ..control import robot_model_jit
from ..robot_plant import make_parser

__all__ = ["FINGERS", "FingerPosture", "HandKinematics", "ObjectScene"]

#: The fingers of hand5, in the model's joint order.
FINGERS = ("thumb", "index", "middle", "ring", "little")
_PHALANGES = ("abduction", "proximal", "distal")


@dataclasses.dataclass(frozen=True)
class FingerPosture:
    """The planned contact posture of one finger on the known object."""
    q: np.ndarray
    """(abduction, proximal, distal) in rad."""
    normal: np.ndarray
    """Unit contact normal at the fingertip, palm frame, pointing from the finger into the
    object (the direction in which the finger pushes)."""
    tip_touches: bool
    """Whether the fingertip (distal link) touches the object in this posture."""


class HandKinematics:
    """The hand alone, palm at the origin; Jacobians and planned contact postures.

    Args:
        hand_url: the hand model (``package://assistive_drake/hand5.sdf``).
        palm_body: name of the hand's root body.
    """

    def __init__(self, hand_url: str, palm_body: str = "palm_link"):
        self._url = hand_url
        self._palm_body = palm_body
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        (hand,) = make_parser(plant).AddModels(url=hand_url)
        plant.WeldFrames(plant.world_frame(), plant.GetBodyByName(palm_body, hand).body_frame())
        plant.Finalize()
        self.plant = plant
        self._context = plant.CreateDefaultContext()
        self.num_joints = plant.num_positions()
        if plant.num_velocities() != self.num_joints or plant.num_actuators() != self.num_joints:
            raise ValueError(f"HandKinematics: {hand_url} must be fully actuated with one "
                             f"position per joint")
        self.joint_names = [n.removesuffix("_q") for n in
                            plant.GetPositionNames(add_model_instance_prefix=False)]
        for finger in FINGERS:
            for phalanx in _PHALANGES:
                if f"{finger}_{phalanx}" not in self.joint_names:
                    raise ValueError(f"HandKinematics: {hand_url} has no joint "
                                     f"{finger}_{phalanx}")
        # Indices of each finger's (abduction, proximal, distal) in q and in v.
        self.finger_q = {f: np.array([plant.GetJointByName(f"{f}_{p}").position_start()
                                      for p in _PHALANGES]) for f in FINGERS}
        self.finger_v = {f: np.array([plant.GetJointByName(f"{f}_{p}").velocity_start()
                                      for p in _PHALANGES]) for f in FINGERS}
        actuated = [plant.get_joint_actuator(a).joint().velocity_start()
                    for a in plant.GetJointActuatorIndices()]
        if actuated != list(range(self.num_joints)):
            raise ValueError("HandKinematics: the hand's actuators must be in joint order")
        self.tip_frames = {f: plant.GetFrameByName(f"{f}_tip") for f in FINGERS}
        self.lower = plant.GetPositionLowerLimits()
        self.upper = plant.GetPositionUpperLimits()
        self.effort = np.array([plant.get_joint_actuator(a).effort_limit()
                                for a in plant.GetJointActuatorIndices()])
        self.tcp = plant.GetFrameByName("tcp").CalcPoseInWorld(self._context).translation()
        # The compiled fingertip Jacobians (robot_model_jit), where numba is there.
        self._chain = robot_model_jit.chain_model(plant)
        self._tips = (self._chain.frame_points(plant, [f"{f}_tip" for f in FINGERS])
                      if self._chain is not None else None)
        cols = np.stack([self.finger_v[f] for f in FINGERS])  # (fingers, 3) velocity indices
        self._tip_gather = (np.arange(len(FINGERS))[:, None, None], np.arange(3)[None, :, None],
                            cols[:, None, :])

    # Jacobians ---------------------------------------------------------------------------

    def tip_jacobians(self, q: np.ndarray, context=None) -> dict:
        """``{finger: J_f}``: 3×3 Jacobian of the fingertip point w.r.t. the finger's joints,
        palm frame, at hand posture ``q`` (all 15 joints). ``context``: the plant context to
        use on Drake's path (the compiled one needs none)."""
        if self._chain is not None:
            return dict(zip(FINGERS, self.tip_jacobian_stack(q)))
        plant = self.plant
        context = self._context if context is None else context
        plant.SetPositions(context, q)
        world = plant.world_frame()
        out = {}
        for finger in FINGERS:
            J = plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, self.tip_frames[finger], [0.0, 0.0, 0.0],
                world, world)
            out[finger] = J[:, self.finger_v[finger]]
        return out

    def tip_jacobian_stack(self, q: np.ndarray, context=None) -> np.ndarray:
        """The :meth:`tip_jacobians` as one (fingers × 3 × 3) array, in :data:`FINGERS`
        order (on the compiled path: one call and one gather, no per-finger arrays)."""
        if self._chain is None:
            J = self.tip_jacobians(q, context)
            return np.stack([J[f] for f in FINGERS])
        return self._chain.point_jacobians(q, self._tips)[self._tip_gather]

    def tip_positions(self, q: np.ndarray) -> dict:
        """``{finger: p}``: fingertip points in the palm frame at posture ``q``."""
        self.plant.SetPositions(self._context, q)
        return {f: self.tip_frames[f].CalcPoseInWorld(self._context).translation()
                for f in FINGERS}

    # The known object ------------------------------------------------------------------

    def object_scene(self, radius: float, axis_point=None) -> "ObjectScene":
        """The hand with a fixed cylinder of ``radius`` along the palm's x axis through
        ``axis_point`` (default: the ``tcp``), for signed-distance queries."""
        return ObjectScene(self, radius, self.tcp if axis_point is None else axis_point)

    def contact_postures(self, radius: float, axis_point=None) -> dict:
        """``{finger: FingerPosture}``: first touch of each closing finger on the cylinder
        (see :meth:`ObjectScene.contact_posture`)."""
        scene = self.object_scene(radius, axis_point)
        return {f: scene.contact_posture(f) for f in FINGERS}


class ObjectScene:
    """The hand and a fixed cylinder along the palm's x axis: where fingers touch it.

    Built by :meth:`HandKinematics.object_scene`; distances come from SceneGraph's
    signed-distance queries between the finger links' collision geometries and the cylinder.
    """

    def __init__(self, kinematics: HandKinematics, radius: float, axis_point):
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"HandKinematics: object radius must be > 0 m, got {radius}")
        self._kin = kinematics
        self.radius = float(radius)
        self.axis_point = np.asarray(axis_point, dtype=float).copy()
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        (hand,) = make_parser(plant).AddModels(url=kinematics._url)
        plant.WeldFrames(plant.world_frame(),
                         plant.GetBodyByName(kinematics._palm_body, hand).body_frame())
        X_PO = RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), self.axis_point)
        self._object = plant.RegisterCollisionGeometry(
            plant.world_body(), X_PO, Cylinder(radius, 0.5), "known_object",
            CoulombFriction(1.0, 1.0))
        plant.Finalize()
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant, self._scene_graph, self._hand = plant, scene_graph, hand
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = scene_graph.GetMyContextFromRoot(self._context)
        self._ids = {}
        for finger in FINGERS:
            for link in ("proximal", "distal"):
                body = plant.GetBodyByName(f"{finger}_{link}_link", hand)
                self._ids[finger, link] = plant.GetCollisionGeometriesForBody(body)

    def distance(self, finger: str, q_finger, links=("proximal", "distal")):
        """(smallest signed distance, its SignedDistancePair) between the finger's ``links``
        and the object, the finger at (abduction, proximal, distal) ``q_finger``, the other
        fingers open."""
        q = np.zeros(self._kin.num_joints)
        q[self._kin.finger_q[finger]] = q_finger
        self._plant.SetPositions(self._plant_context, q)
        query = self._scene_graph.get_query_output_port().Eval(self._sg_context)
        best = None
        for link in links:
            for g in self._ids[finger, link]:
                r = query.ComputeSignedDistancePairClosestPoints(g, self._object)
                if best is None or r.distance < best.distance:
                    best = r
        return best.distance, best

    def _largest_free(self, finger, q_finger, index, upper, links, tol=1e-6):
        """Largest angle of joint ``index`` (0..2) in [q_finger[index], upper] such that
        the finger stays clear of the object all the way (the first touch), or ``upper``."""
        q = np.array(q_finger, dtype=float)
        lo = q[index]
        q[index] = upper
        if self.distance(finger, q, links)[0] >= 0:
            return upper
        q[index] = lo
        if self.distance(finger, q, links)[0] < 0:
            return lo
        hi = upper
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            q[index] = mid
            if self.distance(finger, q, links)[0] >= 0:
                lo = mid
            else:
                hi = mid
        return lo

    def contact_posture(self, finger: str) -> FingerPosture:
        """The finger closes from open (abduction 0): the proximal joint turns until the
        finger touches the object; if that was the proximal phalanx, the distal joint then
        turns until the distal link touches too."""
        k = self._kin
        upper = k.upper[k.finger_q[finger]]
        theta1 = self._largest_free(finger, [0.0, 0.0, 0.0], 1, upper[1],
                                    ("proximal", "distal"))
        if theta1 >= upper[1]:
            raise ValueError(f"HandKinematics: the {finger} cannot reach an object of radius "
                             f"{self.radius} m at {self.axis_point.tolist()}")
        q = np.array([0.0, theta1, 0.0])
        tip_touches = self.distance(finger, q, ("distal",))[0] <= 1e-5
        if not tip_touches:
            theta2 = self._largest_free(finger, q, 2, upper[2], ("distal",))
            tip_touches = theta2 < upper[2]
            q[2] = theta2
        return FingerPosture(q=q, normal=self.push_direction(finger, q), tip_touches=tip_touches)

    def push_direction(self, finger: str, q_finger) -> np.ndarray:
        """Unit direction (palm frame) from the finger's point nearest to the object toward
        the object's axis, across it: how a contact there pushes the object."""
        _, r = self.distance(finger, q_finger)
        inspector = self._scene_graph.model_inspector()
        a = r.id_A if r.id_A != self._object else r.id_B
        p_ACa = r.p_ACa if r.id_A != self._object else r.p_BCb
        body = self._plant.GetBodyFromFrameId(inspector.GetFrameId(a))
        X_WA = self._plant.EvalBodyPoseInWorld(self._plant_context, body)
        p = X_WA @ (inspector.GetPoseInFrame(a) @ p_ACa)
        towards = self.axis_point - p
        towards[0] = 0.0
        return towards / np.linalg.norm(towards)

    def equilibrium(self, finger: str, q_desired, kp, *, samples: int = 24) -> np.ndarray:
        """Quasi-static rest posture of a finger that is a spring ``kp`` (3 stiffnesses)
        toward ``q_desired`` and stopped by the (rigid, frictionless) object: the posture
        minimising ½ Σ kp_j (q_j − q_desired,j)² over the postures clear of the object
        (abduction held at q_desired's). Per proximal angle θ1 the distal joint closes as far
        as it can toward its target; θ1 is found by a grid and a golden-section refinement."""
        q_desired = np.asarray(q_desired, dtype=float)
        kp = np.asarray(kp, dtype=float)
        a = q_desired[0]
        links = ("proximal", "distal")
        top1 = self._largest_free(finger, [a, 0.0, 0.0], 1, max(q_desired[1], 0.0), links)

        def posture(theta1):
            q = np.array([a, theta1, 0.0])
            if self.distance(finger, q, links)[0] < 0:  # touching already with distal at 0
                return q
            q[2] = self._largest_free(finger, q, 2, max(q_desired[2], 0.0), ("distal",))
            return q

        def energy(theta1):
            q = posture(theta1)
            return 0.5 * float(np.sum(kp[1:] * (q[1:] - q_desired[1:]) ** 2)), q

        grid = np.linspace(0.0, top1, samples)
        values = [energy(t)[0] for t in grid]
        i = int(np.argmin(values))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, samples - 1)]
        g = (np.sqrt(5.0) - 1.0) / 2.0
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        e1, e2 = energy(x1)[0], energy(x2)[0]
        for _ in range(30):
            if e1 < e2:
                hi, x2, e2 = x2, x1, e1
                x1 = hi - g * (hi - lo)
                e1 = energy(x1)[0]
            else:
                lo, x1, e1 = x1, x2, e2
                x2 = lo + g * (hi - lo)
                e2 = energy(x2)[0]
        candidates = [(values[i], grid[i]), (e1, x1), (e2, x2)]
        best = min(candidates)[1]
        return energy(best)[1]
