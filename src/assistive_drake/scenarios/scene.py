"""The scene diagram: the drinking scene held still (a physics check and the physics floor).

Scene: ``models/scene.dmd.yaml`` — arm7 with hand5 on the table edge, a bottle and a glass
on the table, the user seated across. The arm is held by
gravity compensation plus joint damping and the hand is kept open: nothing moves but the physics.
"""

import dataclasses

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, DiagramBuilder

from ..analysis import plot_hold_run
from ..parts import BuiltDiagram, add_logs, finish
from ..scenario import Scenario
from ..station import add_station

__all__ = ["SceneScenario", "SCHEMA", "build"]


@dataclasses.dataclass(frozen=True)
class SceneScenario(Scenario):
    pass


SCHEMA = SceneScenario


def _metrics(built: BuiltDiagram):
    station = built.station
    plant = station.plant
    tcp = plant.GetFrameByName("tcp", station.hand) if station.hand is not None else \
        plant.GetFrameByName("flange", station.arm)

    def metrics(initial: Context, final: Context) -> dict:
        c0 = plant.GetMyContextFromRoot(initial)
        c1 = plant.GetMyContextFromRoot(final)
        q_drift = plant.GetPositions(c1, station.arm) - plant.GetPositions(c0, station.arm)
        p0 = tcp.CalcPoseInWorld(c0).translation()
        p1 = tcp.CalcPoseInWorld(c1).translation()
        out = {"arm_joint_drift_max_rad": float(np.max(np.abs(q_drift))),
               "tcp_drift_m": float(np.linalg.norm(p1 - p0))}
        if station.bottle is not None:
            (b,) = plant.GetBodyIndices(station.bottle)
            body = plant.get_body(b)
            d = (body.EvalPoseInWorld(c1).translation()
                 - body.EvalPoseInWorld(c0).translation())
            out["bottle_displacement_m"] = float(np.linalg.norm(d))
            out["bottle_mass_kg"] = float(body.get_mass(c1))
        return out

    return metrics


def _figure(built: BuiltDiagram):
    station = built.station
    plant = station.plant
    tcp = (plant.GetFrameByName("tcp", station.hand) if station.hand is not None
           else plant.GetFrameByName("flange", station.arm))

    def figure(context: Context) -> Figure:
        log = built.logs.read(context)
        t, x = log.times, log.trace("state")
        scratch = plant.CreateDefaultContext()
        q_arm, tcp_xyz, bottle_xyz = [], [], []
        body = (plant.get_body(plant.GetBodyIndices(station.bottle)[0])
                if station.bottle is not None else None)
        for k in range(x.shape[1]):
            plant.SetPositionsAndVelocities(scratch, x[:, k])
            q_arm.append(plant.GetPositions(scratch, station.arm))
            tcp_xyz.append(tcp.CalcPoseInWorld(scratch).translation())
            if body is not None:
                bottle_xyz.append(body.EvalPoseInWorld(scratch).translation())
        return plot_hold_run(t, np.array(q_arm).T, np.array(tcp_xyz).T,
                             np.array(bottle_xyz).T if body is not None else None,
                             title=f"{built.scenario.name}: arm held by gravity compensation "
                                   f"+ joint damping, hand open, bottle resting")

    return figure


def build(scenario: SceneScenario, meshcat: Meshcat | None = None) -> BuiltDiagram:
    """The station (its drivers as the file says) + a state log (+ Meshcat if given)."""
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    logs = add_logs(builder, {"state": station.output("state")}, period=0.02)
    built = finish(builder, station, meshcat=meshcat, logs=logs, notes=[
        "the scene diagram holds the arm with gravity compensation plus joint damping and "
        "keeps the hand open (the drinking task is `run drinking`)"])
    built.metrics = _metrics(built)
    built.figure = _figure(built)
    return built
