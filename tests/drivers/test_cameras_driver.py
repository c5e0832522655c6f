"""Camera drivers (``drivers.cameras``): exported ``<name>.rgb_image`` (+ depth, label), the
mounting (world, a body, a frame on a body), a rectified stereo pair, the discrete sensor,
one-line errors."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.parsing import AddModel, AddWeld, ModelDirective
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U, RgbdSensorDiscrete

from assistive_drake.drivers import CameraDriver, Drivers
from assistive_drake.perception import StereoFaceTracker
from assistive_drake.scenario import BottleConfig, Scenario, ScenarioError
from assistive_drake.station import make_station

SMALL = dict(width=64, height=48, fov_y_deg=40.0)
#: Above and behind the base's start, looking down at it.
OVERHEAD = CameraDriver(position=[-1.5, 0.0, 1.5], look_at=[0.0, 0.0, 0.3], depth=True,
                        label=True, **SMALL)
MAST = CameraDriver(parent="mobile_base::chassis", position=[-0.18, 0.0, 1.28],
                    look_at=[1.0, 0.0, 1.093], **SMALL)


def scenario_with(cameras: dict) -> Scenario:
    """The planar base alone on the floor (not driven) and the given cameras."""
    directives = [ModelDirective(add_model=AddModel(
                      name="mobile_base", file="package://assistive_drake/mobile_base_planar.sdf")),
                  ModelDirective(add_weld=AddWeld(parent="world", child="mobile_base::odom"))]
    scenario = Scenario(name="cameras", directives=directives, source="cameras.scenario.yaml",
                        drivers=Drivers(cameras=cameras),
                        bottle=BottleConfig(model_instance=""))
    scenario.drivers.check(scenario.source)
    return scenario


@pytest.fixture(scope="module")
def station():
    return make_station(scenario_with({
        "overhead": OVERHEAD, "mast": MAST,
        "flange": dataclasses.replace(MAST, parent="mobile_base::camera_mount",
                                      position=[0.0, 0.0, 0.0], look_at=[1.0, 0.0, 0.0])}))


def test_exported_image_ports(station):
    outputs = station.output_names()
    assert {"overhead.rgb_image", "overhead.depth_image", "overhead.label_image",
            "mast.rgb_image"} <= set(outputs)
    assert "mast.depth_image" not in outputs and "mast.label_image" not in outputs
    assert not any(name.endswith("_image") for name in station.input_names())
    context = station.diagram.CreateDefaultContext()
    rgb = station.output("overhead.rgb_image").Eval(context)
    depth = station.output("overhead.depth_image").Eval(context)
    assert isinstance(rgb, ImageRgba8U) and isinstance(depth, ImageDepth32F)
    assert (rgb.width(), rgb.height()) == (64, 48) == (depth.width(), depth.height())
    # The base is in view, in front of the floor-less background: a finite depth band.
    d = depth.data[:, :, 0]
    assert np.isfinite(d).any() and 1.0 < np.nanmin(d[np.isfinite(d)]) < 2.5
    assert rgb.data[:, :, :3].std() > 1.0  # not a blank image


def test_mounting(station):
    plant = station.plant
    root = station.diagram.CreateDefaultContext()

    def mounting(name):
        sensor = station.system(name)
        context = sensor.GetMyContextFromRoot(root)
        return sensor.GetParentFrameId(context), sensor.GetX_PB(context)

    chassis = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName("chassis").index())
    parent, X_PB = mounting("mast")
    assert parent == chassis and X_PB.IsNearlyEqualTo(MAST.camera().X_PC, 1e-12)
    # A frame on the body: the sensor sits at X_BF · X_FC on the body.
    X_BF = plant.GetFrameByName("camera_mount").GetFixedPoseInBodyFrame()
    parent, X_PB = mounting("flange")
    expected = X_BF.multiply(CameraDriver(position=[0, 0, 0], look_at=[1, 0, 0]).camera().X_PC)
    assert parent == chassis and X_PB.IsNearlyEqualTo(expected, 1e-12)
    assert mounting("overhead")[0] == station.scene_graph.world_frame_id()
    # The camera model consumers get: Drake's frame convention, z at the target.
    X_WC = OVERHEAD.camera().X_PC
    z = X_WC.rotation().col(2)
    target = np.subtract(OVERHEAD.look_at, OVERHEAD.position)
    np.testing.assert_allclose(z, target / np.linalg.norm(target), atol=1e-12)
    assert OVERHEAD.camera().info.width() == 64


def test_stereo_pair_by_x_offset_is_rectified():
    left, right = (CameraDriver(position=[-0.12, 0.0, 1.45], look_at=[0.93, 0.0, 1.22],
                                x_offset=s * 0.1).camera() for s in (-1, 1))
    np.testing.assert_allclose(left.X_PC.rotation().matrix(), right.X_PC.rotation().matrix(),
                               atol=1e-12)
    offset = left.X_PC.inverse().multiply(right.X_PC).translation()
    np.testing.assert_allclose(offset, [0.2, 0.0, 0.0], atol=1e-12)
    StereoFaceTracker(left, right)  # accepts them (it refuses unrectified pairs)


def test_period_gives_a_discrete_sensor():
    station = make_station(scenario_with(
        {"slow": dataclasses.replace(MAST, period=0.1)}))
    assert isinstance(station.system("slow"), RgbdSensorDiscrete)
    assert "slow.rgb_image" in station.output_names()


@pytest.mark.parametrize("cameras,match", [
    ({"arm": OVERHEAD}, "identifier other than"),
    ({"two words": OVERHEAD}, "identifier other than"),
    ({"up": dataclasses.replace(OVERHEAD, look_at=[-1.5, 0.0, 3.0])}, "vertical"),
    ({"c": dataclasses.replace(OVERHEAD, position=[0.0, 0.0])}, "position"),
    ({"c": dataclasses.replace(OVERHEAD, width=4)}, "width"),
])
def test_bad_configs_are_one_line_errors(cameras, match):
    with pytest.raises(ScenarioError, match=match) as e:
        scenario_with(cameras)
    assert "\n" not in str(e.value)


def test_unknown_parent_frame():
    with pytest.raises(ScenarioError, match="drivers.cameras.c.parent: no frame") as e:
        make_station(scenario_with({"c": dataclasses.replace(MAST,
                                                             parent="mobile_base::mast")}))
    assert "\n" not in str(e.value)
