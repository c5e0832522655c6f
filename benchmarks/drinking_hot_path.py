"""The drinking diagram's hot path, composed from the station and parts (no scenario module).

Until the assistive planner lands (the drinking-task issue), this is what a drinking trial
runs every millisecond minus the 50 Hz planner: the drinking scene with point contact, the
arm under the fused control kernel, the hand under the finger cascade (C++ loop, 200 Hz
driver and grasp check), and the simulated BCI participant (96 channels, 20 ms bins) whose
Kalman-decoded 2-D velocity drives the TCP parallel to the table toward the bottle; the LDA
trigger runs but nothing acts on it. The kernel parameters are the reach scenario's, the
hand's the grasp scenario's.
"""

import copy
import dataclasses
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

from assistive_drake import load_scenario
from assistive_drake.hmi_config import HmiConfig, ParticipantHmi
from assistive_drake.parts import add_hmi, finish
from assistive_drake.perception.frame_position import FramePosition
from assistive_drake.resources import diagrams_dir
from assistive_drake.station import add_station

__all__ = ["build_drinking_hot_path"]


def build_drinking_hot_path():
    start = time.perf_counter()
    drinking, reach, grasp = (load_scenario(n) for n in ("drinking", "reach", "grasp"))
    plant_config = copy.copy(drinking.plant_config)  # a Drake config: not a dataclass
    plant_config.contact_model = "point"
    scenario = dataclasses.replace(
        drinking, plant_config=plant_config,
        drivers=dataclasses.replace(drinking.drivers, arm=reach.drivers.arm,
                                    hand=grasp.drivers.hand))
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    hmi = add_hmi(builder, HmiConfig(participant=ParticipantHmi(
        decoder=str(diagrams_dir() / "decoders" / "decoder_2d.npz"))))
    plant = station.plant
    select_p = np.zeros((3, 7))
    select_p[:, 4:] = np.eye(3)
    p_WT = builder.AddNamedSystem("p_WT", MatrixGain(select_p))
    builder.Connect(station.output("arm.X_WT"), p_WT.get_input_port())
    builder.Connect(p_WT.get_output_port(), hmi.inputs["p_WT"])
    goal = builder.AddNamedSystem("bottle_position", FramePosition(
        plant, plant.GetBodyByName("bottle_link").body_frame()))
    builder.Connect(station.output("body_poses"), goal.get_input_port_body_poses())
    builder.Connect(goal.get_output_port_p_WF(), hmi.inputs["p_WG"])
    cue = builder.AddNamedSystem("trigger_cue", ConstantVectorSource([1.0]))
    builder.Connect(cue.get_output_port(), hmi.inputs["trigger_cue"])
    lift = np.zeros((6, hmi.dims))
    lift[3:3 + hmi.dims, :] = np.eye(hmi.dims)  # [ω; v] with v = (vx, vy[, vz])
    to_tcp = builder.AddNamedSystem("V_WT_from_hmi", MatrixGain(lift))
    builder.Connect(hmi.velocity, to_tcp.get_input_port())
    builder.Connect(to_tcp.get_output_port(), station.input("arm.V_WT_commanded"))
    hand = builder.AddNamedSystem("hand_open", ConstantVectorSource([0.0, 0.0]))
    builder.Connect(hand.get_output_port(), station.input("hand.command"))
    built = finish(builder, station, parts={"hmi": hmi})
    built.build_time_s = time.perf_counter() - start
    return built
