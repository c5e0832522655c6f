"""Camera helpers: look-at frames, projection, the rectified rig, and the rendered principal
point (RenderEngineVtk's images sit half a pixel off CameraInfo's principal point)."""

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.perception.camera import (RENDER_PIXEL_OFFSET, CameraParams,
                                               StereoRigParams, add_rgb_camera,
                                               look_at_rotation)
from assistive_drake.validation import ScenarioError

SQUARE = """<?xml version="1.0"?>
<sdf version="1.9"><model name="square"><link name="plate">
<inertial><mass>0.01</mass><inertia><ixx>1e-5</ixx><iyy>1e-5</iyy><izz>1e-5</izz>
<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
<visual name="v"><geometry><box><size>0.002 0.1 0.1</size></box></geometry>
<material><diffuse>0 0 0 1</diffuse></material></visual></link></model></sdf>"""


def test_look_at_axes():
    R = look_at_rotation([0, 0, 1], [1, 0, 1]).matrix()
    np.testing.assert_allclose(R[:, 2], [1, 0, 0], atol=1e-12)   # optical axis
    np.testing.assert_allclose(R[:, 0], [0, -1, 0], atol=1e-12)  # image right
    np.testing.assert_allclose(R[:, 1], [0, 0, -1], atol=1e-12)  # image down
    with pytest.raises(ValueError, match="parallel"):
        look_at_rotation([0, 0, 0], [0, 0, 1])


def test_projection_by_hand():
    camera = CameraParams(position=[0, 0, 1], look_at=[1, 0, 1], width=640, height=480,
                          fov_y_deg=45.0).camera()
    f = 240.0 / np.tan(np.radians(22.5))
    assert camera.f == pytest.approx(f)
    assert (camera.cx, camera.cy) == (319.5 - RENDER_PIXEL_OFFSET, 239.5 - RENDER_PIXEL_OFFSET)
    # 0.1 m left of and 0.05 m above the axis at 2 m: u = c_x − f·0.05, v = c_y − f·0.025.
    np.testing.assert_allclose(camera.project([2.0, 0.1, 1.05]),
                               [camera.cx - f * 0.05, camera.cy - f * 0.025])
    assert np.all(np.isnan(camera.project([-1.0, 0.0, 1.0])))  # behind
    np.testing.assert_allclose(camera.normalized(camera.project([2.0, 0.1, 1.05])),
                               [-0.05, -0.025])


def test_rig_is_rectified_and_ordered():
    left, right = StereoRigParams(center=[0, 0, 1], look_at=[1, 0, 1], baseline=0.2).cameras()
    np.testing.assert_allclose(left.X_PC.translation(), [0, 0.1, 1])  # left: +y (image left)
    np.testing.assert_allclose(right.X_PC.translation(), [0, -0.1, 1])
    p = [1.5, 0.0, 1.0]
    assert left.project(p)[0] - right.project(p)[0] == pytest.approx(left.f * 0.2 / 1.5)
    with pytest.raises(ScenarioError, match="baseline"):
        StereoRigParams(baseline=0.0).check("f.yaml", "rig")
    with pytest.raises(ScenarioError, match="look_at"):
        CameraParams(position=[1, 1, 1], look_at=[1, 1, 1]).check("f.yaml", "camera")


def test_rendered_principal_point(tmp_path):
    """A black square centred on the optical axis renders centred on (w/2 − 1, h/2 − 1): the
    rendered principal point is CameraInfo's minus RENDER_PIXEL_OFFSET."""
    path = tmp_path / "square.sdf"
    path.write_text(SQUARE)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModels(str(path))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("plate"),
                     RigidTransform([0.5, 0.0, 1.0]))
    plant.Finalize()
    camera = CameraParams(position=[0, 0, 1], look_at=[1, 0, 1], width=320, height=240,
                          fov_y_deg=45.0).camera()
    sensor = add_rgb_camera(builder, scene_graph, camera, "camera")
    diagram = builder.Build()
    image = sensor.color_image_output_port().Eval(
        sensor.GetMyContextFromRoot(diagram.CreateDefaultContext())).data
    rows, cols = np.nonzero(cv2.cvtColor(image[:, :, :3], cv2.COLOR_RGB2GRAY) < 50)
    assert (cols.mean(), rows.mean()) == (camera.cx, camera.cy) == (159.0, 119.0)
