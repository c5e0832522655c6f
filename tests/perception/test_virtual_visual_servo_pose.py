"""VirtualVisualServoPose: the interaction matrix and exp map by hand, exponential decay of the
error, the pose of the rendered fiducial within 5 mm / 1° of the truth and in agreement with
cv2.solvePnP, the system's ports and hostile images."""

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import ImageRgba8U

from assistive_drake.perception import VirtualVisualServoPose, VvsParams
from assistive_drake.perception.camera import CameraParams, PinholeCamera, add_rgb_camera
from assistive_drake.perception.fiducial import (MARKER_ID, MARKER_SIDE_M, TEXTURE_NAME,
                                                 detect_marker, marker_corners,
                                                 marker_texture)
from assistive_drake.perception.virtual_visual_servo_pose import (interaction_matrix, se3_exp,
                                                                  solve_marker_pose, vvs_pose)
from assistive_drake.pose import pose_vector
from assistive_drake.resources import models_dir
from assistive_drake.robot_plant import make_parser

from perception_fixtures import FrameRunner

CAMERA = CameraParams(position=[0.0, 0.0, 1.0], look_at=[1.0, 0.0, 1.0], width=640,
                      height=480, fov_y_deg=45.0).camera()
#: Fiducial poses in the world (distance 0.4–0.8 m from the camera, tilted and rolled).
POSES = [RigidTransform(RollPitchYaw(*rpy), xyz) for rpy, xyz in [
    ((0.0, 0.0, 0.0), (0.5, 0.02, 1.01)),
    ((0.2, 0.3, 0.5), (0.6, 0.02, 1.01)),
    ((0.0, 0.0, -0.6), (0.8, -0.05, 0.97)),
    ((0.5, -0.3, 0.2), (0.4, 0.02, 1.01)),
    ((0.3, 0.1, 0.4), (0.5, 0.06, 1.05)),
]]


def angle(R1: RotationMatrix, R2: RotationMatrix) -> float:
    return float(R1.inverse().multiply(R2).ToAngleAxis().angle())


def render_fiducial(X_WF: RigidTransform):
    """(image, X_CM truth) of the fiducial welded at X_WF, seen by CAMERA."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    make_parser(plant).AddModels(url="package://assistive_drake/aruco_fiducial.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("fiducial_link"), X_WF)
    plant.Finalize()
    sensor = add_rgb_camera(builder, scene_graph, CAMERA, "camera")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    image = sensor.color_image_output_port().Eval(sensor.GetMyContextFromRoot(context))
    X_WM = plant.GetFrameByName("marker").CalcPoseInWorld(plant.GetMyContextFromRoot(context))
    return image, CAMERA.X_PC.inverse().multiply(X_WM)


@pytest.fixture(scope="module")
def renders():
    return [render_fiducial(X) for X in POSES]


def test_interaction_matrix_by_hand():
    L = interaction_matrix(0.1, -0.2, 2.0)
    np.testing.assert_allclose(L, [[-0.5, 0, 0.05, -0.02, -1.01, -0.2],
                                   [0, -0.5, -0.1, 1.04, 0.02, -0.1]])
    # Finite differences: a camera moving with velocity v sees p_C move by −v − ω × p_C.
    p = np.array([0.2, -0.4, 2.0])
    for k in range(6):
        v = np.zeros(6)
        v[k] = 1e-6
        X = se3_exp(v).inverse()  # the point in the moved camera frame
        q = X.multiply(p)
        ds = (q[:2] / q[2] - p[:2] / p[2]) / 1e-6
        np.testing.assert_allclose(ds, L[:, k], atol=1e-5)


def test_exp_map_by_hand():
    X = se3_exp([0.1, 0.2, 0.3, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(X.translation(), [0.1, 0.2, 0.3])
    X = se3_exp([0.0, 0.0, 0.0, 0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(X.rotation().matrix(), [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
                               atol=1e-12)
    # A screw: rotation π/2 about z with ρ = (1, 0, 0): t = V ρ = (2/π)(1, 1, 0)... by hand.
    X = se3_exp([1.0, 0.0, 0.0, 0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(X.translation(), [2 / np.pi, 2 / np.pi, 0.0], atol=1e-12)


def test_error_decays_exponentially_on_exact_features():
    """With exact features and λ = 0.3 the residual shrinks by about (1 − λ) per iteration
    near the solution (eq. 5) and the loop stops below the threshold (Algorithm 1)."""
    X = RigidTransform(RollPitchYaw(2.8, 0.3, 0.2), [0.04, -0.03, 0.6])
    points = marker_corners()
    at_origin = PinholeCamera(CAMERA.width, CAMERA.height, CAMERA.fov_y)  # points in C
    uv = at_origin.project((X.rotation().matrix() @ points.T).T + X.translation())
    start = RigidTransform(RollPitchYaw(3.0, 0.25, 0.25), [0.05, -0.02, 0.62])
    result = vvs_pose(points, uv, CAMERA, start, VvsParams(gain=0.3, threshold_px=1e-6,
                                                           max_iterations=200))
    assert result.converged and result.residuals_px[-1] < 1e-6
    ratios = np.array(result.residuals_px[-10:]) / np.array(result.residuals_px[-11:-1])
    np.testing.assert_allclose(ratios, 0.7, atol=0.02)
    assert np.linalg.norm(result.X_CO.translation() - X.translation()) < 1e-8
    assert angle(result.X_CO.rotation(), X.rotation()) < 1e-8


@pytest.mark.slow
def test_rendered_pose_within_5mm_1deg_and_agrees_with_solvepnp(renders):
    worst = [0.0, 0.0, 0.0, 0.0]
    for image, X_CM in renders:
        corners = detect_marker(image)
        assert corners is not None
        points = marker_corners()
        result = solve_marker_pose(points, corners, CAMERA, MARKER_SIDE_M, RigidTransform(),
                                   VvsParams())
        assert result.converged and result.residuals_px[-1] < 1.0
        position = np.linalg.norm(result.X_CO.translation() - X_CM.translation())
        orientation = angle(result.X_CO.rotation(), X_CM.rotation())
        assert position <= 0.005 and orientation <= np.radians(1.0)
        ok, rvec, tvec = cv2.solvePnP(points, corners, CAMERA.K, None,
                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        ok, rvec, tvec = cv2.solvePnP(points, corners, CAMERA.K, None, rvec, tvec, True,
                                      flags=cv2.SOLVEPNP_ITERATIVE)
        assert ok
        R_pnp = RotationMatrix(cv2.Rodrigues(rvec)[0])
        to_pnp = np.linalg.norm(result.X_CO.translation() - tvec.ravel())
        to_pnp_angle = angle(result.X_CO.rotation(), R_pnp)
        assert to_pnp <= 1e-5 and to_pnp_angle <= np.radians(0.01)
        worst = [max(worst[0], position), max(worst[1], orientation),
                 max(worst[2], to_pnp), max(worst[3], to_pnp_angle)]
    print(f"\nVVS vs truth: ≤ {worst[0] * 1e3:.2f} mm, ≤ {np.degrees(worst[1]):.3f}°; "
          f"vs solvePnP: ≤ {worst[2] * 1e3:.5f} mm, ≤ {np.degrees(worst[3]):.5f}°")


def test_system_ports_and_estimate(renders):
    image, X_CM = renders[1]
    X_OM = RigidTransform([0.0, 0.0, 0.3])  # the marker 30 cm above the object's origin
    vvs = VirtualVisualServoPose(CAMERA, VvsParams(), X_OM=X_OM)
    names = ["X_CO", "X_WO", "valid", "residual_px", "iterations"]
    assert [vvs.get_output_port(i).get_name() for i in range(5)] == names
    assert vvs.get_input_port_color_image().get_name() == "color_image"
    assert vvs.get_input_port_X_WB().size() == 7
    runner = FrameRunner(vvs)
    runner.feed(0.0, color_image=image)  # X_WB unconnected: a camera fixed in the world
    assert runner.output("valid")[0] == 1.0
    X_WO_true = CAMERA.X_PC.multiply(X_CM).multiply(X_OM.inverse())
    np.testing.assert_allclose(runner.output("X_WO")[4:], X_WO_true.translation(), atol=0.005)
    assert 0 < runner.output("iterations")[0] < 100
    # A lost marker: valid 0, the estimate held.
    held = runner.output("X_WO")
    blank = ImageRgba8U(640, 480)
    blank.mutable_data[:] = 255
    runner.feed(1 / 30, color_image=blank)
    assert runner.output("valid")[0] == 0.0
    np.testing.assert_array_equal(runner.output("X_WO"), held)


def test_camera_pose_input_moves_the_world_estimate(renders):
    image, X_CM = renders[0]
    vvs = VirtualVisualServoPose(CAMERA)
    runner = FrameRunner(vvs)
    X_WB = RigidTransform(RollPitchYaw(0, 0, 0.5), [1.0, 2.0, 0.3])  # the camera's mount
    runner.feed(0.0, color_image=image, X_WB=pose_vector(X_WB))
    np.testing.assert_allclose(runner.output("X_WO")[4:],
                               X_WB.multiply(CAMERA.X_PC).multiply(X_CM).translation(),
                               atol=0.005)
    runner.feed(1 / 30, color_image=image, X_WB=np.full(7, np.nan))  # hostile pose
    assert runner.output("valid")[0] == 0.0
    assert np.all(np.isfinite(runner.output("X_WO")))


def test_hostile_images_never_give_non_finite_outputs():
    vvs = VirtualVisualServoPose(CAMERA)
    runner = FrameRunner(vvs)
    rng = np.random.default_rng(3)
    for k in range(4):
        image = ImageRgba8U(640, 480)
        image.mutable_data[:] = rng.integers(0, 256, (480, 640, 4), dtype=np.uint8) \
            if k % 2 else (255 * k // 3)
        runner.feed(k / 30, color_image=image)
        for name in ("X_CO", "X_WO", "valid", "residual_px", "iterations"):
            assert np.all(np.isfinite(runner.output(name)))


def test_texture_is_the_generated_marker():
    committed = cv2.imread(str(models_dir() / TEXTURE_NAME), cv2.IMREAD_GRAYSCALE)
    np.testing.assert_array_equal(committed, marker_texture())
    corners = detect_marker(committed, refine=False)
    assert corners is not None  # decodes as MARKER_ID
    assert detect_marker(committed, MARKER_ID + 1) is None
