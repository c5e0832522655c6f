"""SimulatedPoseEstimator: noise-free keypoints are the camera's projections of the user's
keypoint frames; noise and dropout statistics; reproducible frames; out of view is missing."""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.perception import PoseEstimatorParams, SimulatedPoseEstimator
from assistive_drake.perception.camera import CameraParams
from assistive_drake.perception import KEYPOINTS
from assistive_drake.robot_plant import make_parser

from perception_fixtures import FrameRunner

CAMERA = CameraParams(position=[-1.6, 0.0, 1.3], look_at=[0.9, 0.0, 1.0], width=640,
                      height=480, fov_y_deg=40.0).camera()


def scene():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    (user,) = make_parser(plant).AddModels(
        url="package://assistive_drake/seated_user_articulated.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("user_body"),
                     RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.95, 0, 0]))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    return plant, user, context, plant.get_body_poses_output_port().Eval(context)


def run(params, frames=1, camera=CAMERA, seed=0):
    plant, user, context, poses = scene()
    estimator = SimulatedPoseEstimator(plant, user, camera, params, seed=seed)
    runner = FrameRunner(estimator)
    out = []
    for k in range(frames):
        runner.feed(k * params.period, body_poses=poses)
        out.append(runner.output("keypoints").reshape(-1, 3))
    return plant, user, context, np.array(out)


def test_noise_free_projection():
    plant, user, context, out = run(PoseEstimatorParams(noise_px=0.0, dropout=0.0))
    assert out.shape == (1, len(KEYPOINTS), 3)
    points = np.array([plant.GetFrameByName(f"keypoint_{n}", user).CalcPoseInWorld(context)
                       .translation() for n in KEYPOINTS])
    np.testing.assert_allclose(out[0, :, :2], CAMERA.project(points), atol=1e-9)
    np.testing.assert_array_equal(out[0, :, 2], 0.8)


def test_noise_and_dropout_statistics_and_reproducibility():
    params = PoseEstimatorParams(noise_px=2.0, dropout=0.2)
    *_, clean = run(PoseEstimatorParams(noise_px=0.0, dropout=0.0))
    *_, out = run(params, frames=200)
    seen = out[:, :, 2] > 0
    assert abs(seen.mean() - 0.8) < 0.03
    residual = (out[:, :, :2] - clean[0, None, :, :2])[seen]
    assert abs(residual.std() - 2.0) < 0.15
    np.testing.assert_array_equal(out[~seen], 0.0)
    *_, again = run(params, frames=200)
    np.testing.assert_array_equal(out, again)


def test_out_of_view_is_missing():
    behind = CameraParams(position=[2.0, 0.0, 1.3], look_at=[4.0, 0.0, 1.3]).camera()
    *_, out = run(PoseEstimatorParams(dropout=0.0), camera=behind)
    np.testing.assert_array_equal(out, 0.0)
