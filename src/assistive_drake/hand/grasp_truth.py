"""Ground truth of a grasp, from the simulation's contacts (the grasp check never sees them).

Where each finger touches the bottle relative to its equator, in the terms of the four
situations of Vogel et al. 2015, Fig. 4. Pure functions of a station (``plant``,
``scene_graph``, ``hand``, ``bottle``) and a plant context.
"""

import dataclasses
import math

import numpy as np
from pydrake.geometry import Cylinder
from pydrake.math import RigidTransform

from .hand_kinematics import FINGERS

__all__ = ["GraspTruth", "bottle_in_hand", "bottle_radius", "grasp_truth"]


@dataclasses.dataclass
class GraspTruth:
    """What actually happened, from the simulation's contacts (the check never sees them)."""
    situation: str
    """``no_contact``, ``valid``, ``not_enclosed`` or ``pushed_out``."""
    touching: list
    """Fingers in contact with the bottle (the plant's contact results)."""
    wrap: dict
    """Per touching finger: how far its farthest contact lies beyond the bottle's equator
    (palm z of the contact minus that of the axis at the same height, over the radius):
    > 0 the finger reaches around the bottle and pulls it in, < 0 it touches the near side
    and pushes it out."""
    palm_touching: bool
    between_fingers: bool
    """The thumb and at least one opposing finger touch the bottle."""
    axis_offset: np.ndarray
    """Where the bottle's axis crosses the hand's plane x = 0, minus the tcp, (y, z), m."""
    tilt_deg: float
    """Angle between the bottle's axis and the hand's stacking axis."""
    push_out_N: float
    """The hand's total contact force on the bottle along the approach axis (+: outward)."""


#: Ground truth (Fig. 4 of the paper, in the contacts' terms): VALID when the thumb and at
#: least TRUTH_MIN_FINGERS of the four opposing fingers touch and every touching finger
#: reaches at least TRUTH_WRAP_VALID radii beyond the bottle's equator (the object is enclosed)
#: with the bottle within TRUTH_TILT_DEG of the stacking axis; PUSHED_OUT when every touching
#: finger touches the near side only (wrap <= -TRUTH_WRAP_OUT: the forces push the object out
#: of the hand); NOT_ENCLOSED otherwise.
TRUTH_WRAP_VALID = 0.25
TRUTH_WRAP_OUT = 0.25
TRUTH_TILT_DEG = 10.0
TRUTH_MIN_FINGERS = 3
#: A finger touches when its contact forces on the bottle add up to more than this, N.
TRUTH_TOUCH_N = 0.2


def grasp_truth(station, plant_context) -> GraspTruth:
    """The ground-truth situation in ``plant_context`` (a context of ``station.plant``)."""
    plant = station.plant
    inspector = station.scene_graph.model_inspector()
    (bottle_index,) = plant.GetBodyIndices(station.bottle)
    bottle = plant.get_body(bottle_index)
    radius = bottle_radius(station)
    X_WH = plant.GetFrameByName("tcp", station.hand).CalcPoseInWorld(plant_context)
    X_HW = X_WH.inverse()
    X_HB = X_HW @ bottle.EvalPoseInWorld(plant_context)
    u = np.array(X_HB.rotation().matrix()[:, 2])  # the bottle's axis
    o = X_HB.translation()

    def axis_at(x):
        s = (x - o[0]) / u[0] if abs(u[0]) > 1e-6 else 0.0
        return o + s * u

    contacts = []  # (hand body, point in world, force on the bottle in world)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.bodyA_index(), info.bodyB_index()
        if bottle_index not in (a, b):
            continue
        other = b if a == bottle_index else a
        force = info.contact_force() if b == bottle_index else -info.contact_force()
        contacts.append((plant.get_body(other), info.contact_point(), force))
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        surface = info.contact_surface()
        body_m = plant.GetBodyFromFrameId(inspector.GetFrameId(surface.id_M()))
        body_n = plant.GetBodyFromFrameId(inspector.GetFrameId(surface.id_N()))
        if bottle_index not in (body_m.index(), body_n.index()):
            continue
        other = body_n if body_m.index() == bottle_index else body_m
        # F_Ac_W is the force on body A = the body of id_M, at the centroid.
        force = info.F_Ac_W().translational()
        force = -force if body_m.index() != bottle_index else force
        contacts.append((other, surface.centroid(), force))
    force, wrap, palm, push = {}, {}, False, 0.0
    for body, p_W, f_W in contacts:
        if body.model_instance() != station.hand:
            continue
        push += float((X_HW.rotation() @ f_W)[2])
        if body.name() == "palm_link":
            palm = palm or np.linalg.norm(f_W) > TRUTH_TOUCH_N
            continue
        finger = next((f for f in FINGERS if body.name().startswith(f + "_")), None)
        if finger is None:
            continue
        p_H = X_HW @ p_W
        w = (p_H[2] - axis_at(p_H[0])[2]) / radius
        force[finger] = force.get(finger, 0.0) + float(np.linalg.norm(f_W))
        wrap[finger] = max(wrap.get(finger, -np.inf), float(w))
    touching = {f for f, v in force.items() if v > TRUTH_TOUCH_N}
    wrap = {f: wrap[f] for f in touching}
    tilt = math.degrees(math.acos(min(1.0, abs(u[0]))))
    between = "thumb" in touching and len(touching - {"thumb"}) > 0
    if not touching:
        situation = "no_contact"
    elif (between and len(touching - {"thumb"}) >= TRUTH_MIN_FINGERS
          and tilt <= TRUTH_TILT_DEG and min(wrap.values()) >= TRUTH_WRAP_VALID):
        situation = "valid"
    elif max(wrap.values()) <= -TRUTH_WRAP_OUT:
        situation = "pushed_out"
    else:
        situation = "not_enclosed"
    order = sorted(touching, key=FINGERS.index)
    return GraspTruth(situation=situation, touching=order,
                      wrap={f: round(wrap[f], 3) for f in order}, palm_touching=palm,
                      between_fingers=between, axis_offset=axis_at(0.0)[1:],
                      tilt_deg=tilt, push_out_N=push)


def bottle_radius(station) -> float:
    """The radius of the bottle's collision cylinder, m."""
    plant, inspector = station.plant, station.scene_graph.model_inspector()
    (b,) = plant.GetBodyIndices(station.bottle)
    for g in plant.GetCollisionGeometriesForBody(plant.get_body(b)):
        shape = inspector.GetShape(g)
        if isinstance(shape, Cylinder):
            return float(shape.radius())
    raise ValueError("the bottle has no collision cylinder")


def bottle_in_hand(station, plant_context, x_plant=None) -> RigidTransform:
    """X_TB, the bottle in the hand's ``tcp`` frame, in ``plant_context`` (first set to the
    plant state ``x_plant`` when given: pass a scratch context then)."""
    plant = station.plant
    if x_plant is not None:
        plant.SetPositionsAndVelocities(plant_context, x_plant)
    X_WT = plant.GetFrameByName("tcp", station.hand).CalcPoseInWorld(plant_context)
    (b,) = plant.GetBodyIndices(station.bottle)
    return X_WT.inverse() @ plant.get_body(b).EvalPoseInWorld(plant_context)
