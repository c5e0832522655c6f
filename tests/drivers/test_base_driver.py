"""The base driver (``drivers.base.diff_drive``): the station's ports and their sizes, the
base follows its command through the plant's PD slides, one-line errors."""

import numpy as np
import pytest
from pydrake.multibody.parsing import AddModel, AddWeld, ModelDirective
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.base import DiffDriveParams
from assistive_drake.drivers import BaseDriver, Drivers
from assistive_drake.scenario import BottleConfig, Scenario, ScenarioError
from assistive_drake.station import add_station, make_station

BASE_URL = "package://assistive_drake/mobile_base_planar.sdf"
PARAMS = DiffDriveParams(max_speed=0.4, max_acceleration=0.3, period=0.01)


def base_scenario(driver=None, url=BASE_URL, root="odom") -> Scenario:
    """The planar base alone on the floor (no bottle), driven by ``driver``."""
    directives = [ModelDirective(add_model=AddModel(name="mobile_base", file=url)),
                  ModelDirective(add_weld=AddWeld(parent="world",
                                                  child=f"mobile_base::{root}"))]
    scenario = Scenario(name="base", directives=directives, source="base.scenario.yaml",
                        drivers=Drivers(base=driver or BaseDriver(diff_drive=PARAMS)),
                        bottle=BottleConfig(model_instance=""))
    return scenario


@pytest.fixture(scope="module")
def station():
    return make_station(base_scenario())


def sizes(ports):
    return {p.get_name(): p.size() for p in ports}


def test_exported_ports_and_sizes(station):
    d = station.diagram
    inputs = sizes(d.get_input_port(i) for i in range(d.num_input_ports()))
    outputs = sizes(d.get_output_port(i) for i in range(d.num_output_ports()))
    assert inputs["base.command"] == 2
    assert {"base.pose": 3, "base.velocity": 2, "base.X_WB": 7, "base.state": 10,
            "mobile_base.state": 10}.items() <= outputs.items()
    assert station.input("base.command").size() == 2
    assert "mobile_base.desired_state" not in inputs  # the drive sets the PD set point
    assert station.roles["base"] == station.plant.GetModelInstanceByName("mobile_base")
    for name in ("diff_drive_base", "base_pose_truth"):
        assert station.system(name).get_name() == name


def test_the_base_drives_where_the_odometry_says():
    """0.2 m/s and 0.3 rad/s for 2 s: the chassis (the plant's PD slides) follows the
    odometry's arc to within millimetres."""
    builder = DiagramBuilder()
    station = add_station(builder, base_scenario())
    command = builder.AddSystem(ConstantVectorSource([0.2, 0.3]))
    builder.Connect(command.get_output_port(), station.input("base.command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(2.0)
    context = station.diagram.GetMyContextFromRoot(simulator.get_context())
    x, y, theta = station.output("base.pose").Eval(context)
    v, w = station.output("base.velocity").Eval(context)
    assert v == pytest.approx(0.2) and w == pytest.approx(0.3)
    assert 0.25 < x < 0.4 and 0.01 < y < 0.1 and 0.4 < theta < 0.6
    X_WB = station.output("base.X_WB").Eval(context)
    assert np.linalg.norm(X_WB[4:6] - [x, y]) < 5e-3 and abs(X_WB[6]) < 1e-6
    yaw = 2 * np.arctan2(X_WB[3], X_WB[0])  # a rotation about z: q = (cos, 0, 0, sin)(θ/2)
    assert yaw == pytest.approx(theta, abs=5e-3)


def test_errors_are_one_line():
    with pytest.raises(ScenarioError, match="initial_pose") as e:
        make_station(base_scenario(BaseDriver(
            diff_drive=DiffDriveParams(initial_pose=[1.0, 0.0, 0.0]))))
    assert "\n" not in str(e.value)
    with pytest.raises(ScenarioError, match="drivers.base.body"):
        make_station(base_scenario(BaseDriver(body="tower", diff_drive=PARAMS)))
    with pytest.raises(ScenarioError, match="mobile_base_planar"):
        make_station(base_scenario(url="package://assistive_drake/mobile_base.sdf",
                                   root="chassis"))  # (the wheeled model: no slides)
    with pytest.raises(ScenarioError, match="expected exactly one of diff_drive"):
        BaseDriver().check("f.yaml", "drivers.base")
    with pytest.raises(ScenarioError, match="max_speed"):
        BaseDriver(diff_drive=DiffDriveParams(max_speed=0.0)).check("f.yaml", "drivers.base")
