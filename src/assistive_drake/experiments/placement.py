"""Placement runs: a grasp placement simulated in a built grasp diagram, and the grasp check
and ground truth read at its end (the grasp scenario's tests, notebook 03 and the placement
studies ``benchmarks/bench_grasp.py``, ``benchmarks/grasp_offset_sweep.py``)."""

import dataclasses
import time

import numpy as np
from pydrake.systems.framework import Context

from ..bottle import BOTTLE_FILL_MASS_KG, bottle_spatial_inertia
from ..grasp_placement import GraspPlacement, placement_poses, solve_arm_ik
from ..hand import FINGERS, GraspState
from ..hand.grasp_truth import GraspTruth, grasp_truth

__all__ = ["PlacementRun", "run_placement", "set_placement"]


def set_placement(built, context: Context, placement: GraspPlacement,
                  fill: str | None = None) -> None:
    """Puts the arm of ``context`` (a context of ``built.diagram``, a grasp diagram) at the
    start pose of ``placement`` and, if given, the bottle's fill (its inertia and the payload
    part's mass): one diagram serves many placements. The approach direction, the script's
    times and the kernel's null-space posture stay the diagram's."""
    station, plant = built.station, built.station.plant
    _, start, _ = placement_poses(station, placement, built.scenario.script.approach_distance)
    q = solve_arm_ik(station, start, built.start_positions)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, station.arm, q)
    plant.SetVelocities(plant_context, station.arm, np.zeros(len(q)))
    if fill is not None:
        (b,) = plant.GetBodyIndices(station.bottle)
        plant.get_body(b).SetSpatialInertiaInBodyFrame(plant_context,
                                                       bottle_spatial_inertia(fill))
        payload = built.part("payload")
        payload.set_object_mass(payload.GetMyMutableContextFromRoot(context),
                                BOTTLE_FILL_MASS_KG[fill])


@dataclasses.dataclass
class PlacementRun:
    """One simulated placement (:func:`run_placement`)."""
    placement: GraspPlacement
    fill: str
    check: str
    """The grasp check's state at the end of the run (default: the script's check time)."""
    truth: GraspTruth
    gamma_deg: np.ndarray
    force_error_N: np.ndarray
    contact_force: np.ndarray
    """f_ext, 5 × 3 (palm frame)."""
    context: Context
    wall_time_s: float


def run_placement(built, placement: GraspPlacement, fill: str = "half",
                  until: float | None = None) -> PlacementRun:
    """Simulates ``placement`` in ``built`` (a grasp diagram) from a fresh context until
    ``until`` (default: the script's check time) and reads the grasp check (the station's
    ``hand.*`` outputs) and the ground truth there."""
    context = built.create_context()
    set_placement(built, context, placement, fill)
    simulator = built.make_simulator(context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(built.scenario.script.check_time if until is None else until)
    wall = time.perf_counter() - start
    station = built.station
    sc = station.diagram.GetMyContextFromRoot(context)
    state = GraspState(int(round(station.output("hand.grasp_state").Eval(sc)[0])))
    return PlacementRun(
        placement=placement, fill=fill, check=state.label,
        truth=grasp_truth(station, station.plant.GetMyContextFromRoot(context)),
        gamma_deg=np.degrees(station.output("hand.force_angle").Eval(sc)),
        force_error_N=station.output("hand.force_error").Eval(sc).copy(),
        contact_force=station.output("hand.contact_force").Eval(sc).reshape(
            len(FINGERS), 3).copy(),
        context=context, wall_time_s=wall)
