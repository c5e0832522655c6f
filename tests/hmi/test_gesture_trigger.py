"""GestureTrigger (+ SimulatedPoseEstimator): features and similarities by hand; a raised hand
triggers, a lowered hand and random keypoints do not; voting; hostile keypoints."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.hmi import GESTURES, GestureParams, GestureTrigger
from assistive_drake.hmi.gesture_trigger import feature_vector, similarities
from assistive_drake.perception import KEYPOINTS, PoseEstimatorParams, SimulatedPoseEstimator
from assistive_drake.perception.camera import CameraParams
from assistive_drake.robot_plant import make_parser
from assistive_drake.validation import ScenarioError

PERIOD = 1.0 / 30.0
#: A camera 2.5 m before the seated user, at the mobile base's camera height.
CAMERA = CameraParams(position=[-1.6, 0.0, 1.3], look_at=[0.9, 0.0, 1.0], width=640,
                      height=480, fov_y_deg=40.0).camera()


def synthetic(raised_right=False, raised_left=False) -> np.ndarray:
    """Keypoints (12 × [u, v, c]) of an upright body in the image (v grows downward)."""
    rows = {"nose": 100, "left_eye": 95, "right_eye": 95, "neck": 130, "left_shoulder": 140,
            "right_shoulder": 140, "left_elbow": 200, "right_elbow": 200, "left_wrist": 230,
            "right_wrist": 230, "left_hip": 260, "right_hip": 260}
    if raised_right:
        rows.update(right_elbow=120, right_wrist=60)
    if raised_left:
        rows.update(left_elbow=120, left_wrist=60)
    return np.array([[300.0, rows[name], 0.9] for name in KEYPOINTS])


def test_features_and_similarities_by_hand():
    f = feature_vector(synthetic(raised_right=True))
    np.testing.assert_array_equal(f, [1, 1, 1, 1, 1, 1, -1] + [-1] * 7)
    sims = similarities(f)
    names = list(GESTURES)
    assert sims[names.index("raise_right_hand")] == 14
    assert sims[names.index("arms_down")] == -6 + 1 + 7
    # A missing right wrist zeroes its 4 features: the similarity range shrinks by 4.
    kp = synthetic(raised_right=True)
    kp[KEYPOINTS.index("right_wrist"), 2] = 0.0
    f = feature_vector(kp)
    assert np.count_nonzero(f) == 10
    assert similarities(f)[names.index("raise_right_hand")] == 10


def feed(trigger, frames):
    """(gesture, trigger) after each frame's update (frame k at k·PERIOD)."""
    simulator = Simulator(trigger)
    context = simulator.get_mutable_context()
    out = []
    for k, kp in enumerate(frames):
        trigger.get_input_port_keypoints().FixValue(context, np.ravel(kp))
        simulator.AdvanceTo(k * PERIOD + 1e-6)
        out.append((trigger.get_output_port_gesture().Eval(context)[0],
                    trigger.get_output_port_trigger().Eval(context)[0]))
    return out


def test_voting_needs_a_full_list_and_a_score():
    params = GestureParams(vote_frames=10, min_votes=7)
    out = feed(GestureTrigger(params), [synthetic(raised_right=True)] * 12)
    assert [t for _, t in out[:9]] == [0.0] * 9  # list not full yet
    assert out[9] == (list(GESTURES).index("raise_right_hand"), 1.0)
    # Alternating frames: no gesture reaches 7 of 10 votes.
    frames = [synthetic(raised_right=k % 2 == 0) for k in range(30)]
    assert all(t == 0.0 for _, t in feed(GestureTrigger(params), frames))


def test_trigger_latches():
    frames = [synthetic(raised_left=True)] * 16 + [synthetic()] * 30
    out = feed(GestureTrigger(), frames)
    assert out[-1][1] == 1.0 and out[-1][0] == list(GESTURES).index("arms_down")


def user_scene(shoulder: float):
    """The estimator and the trigger on the user's body poses (kinematic: arm at rest or
    raised by ``shoulder`` rad), as a diagram whose ``body_poses`` input is fixed."""
    plant_builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(plant_builder, 0.0)
    (user,) = make_parser(plant).AddModels(
        url="package://assistive_drake/seated_user_articulated.sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("user_body"),
                     RigidTransform(RotationMatrix.MakeZRotation(np.pi), [0.95, 0, 0]))
    plant.Finalize()
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, user, [0, 0, 0, shoulder, 0.0])
    poses = plant.get_body_poses_output_port().Eval(plant_context)
    builder = DiagramBuilder()
    estimator = builder.AddSystem(SimulatedPoseEstimator(
        plant, user, CAMERA, PoseEstimatorParams(noise_px=2.0, dropout=0.05), seed=1))
    trigger = builder.AddSystem(GestureTrigger())
    builder.ExportInput(estimator.get_input_port_body_poses(), "body_poses")
    builder.Connect(estimator.get_output_port_keypoints(), trigger.get_input_port_keypoints())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    diagram.get_input_port(0).FixValue(simulator.get_mutable_context(), poses)
    return simulator, estimator, trigger


@pytest.mark.parametrize("shoulder,expected", [(2.0, 1.0), (0.0, 0.0), (0.6, 0.0)])
def test_raised_hand_triggers_lowered_does_not(shoulder, expected):
    simulator, estimator, trigger = user_scene(shoulder)
    simulator.AdvanceTo(2.0)
    context = simulator.get_context()
    kp = estimator.get_output_port_keypoints().Eval(estimator.GetMyContextFromRoot(context))
    assert np.count_nonzero(kp.reshape(-1, 3)[:, 2]) >= 9  # the user is in view
    assert trigger.get_output_port_trigger().Eval(
        trigger.GetMyContextFromRoot(context))[0] == expected


def test_random_keypoints_do_not_trigger():
    rng = np.random.default_rng(7)
    frames = [np.column_stack([rng.uniform(0, 640, 12), rng.uniform(0, 480, 12),
                               rng.uniform(0, 1, 12)]) for _ in range(900)]
    assert all(t == 0.0 for _, t in feed(GestureTrigger(), frames))


@settings(max_examples=100, deadline=None)
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=36,
                       max_size=36))
def test_hostile_keypoints(values):
    f = feature_vector(np.array(values))
    assert np.all(np.isin(f, [-1.0, 0.0, 1.0]))
    out = feed(GestureTrigger(GestureParams(vote_frames=2, min_votes=2)), [values] * 3)
    assert all(np.isfinite(g) and t in (0.0, 1.0) for g, t in out)


def test_bad_params():
    with pytest.raises(ScenarioError, match="trigger_gestures"):
        GestureParams(trigger_gestures=["wave"]).check("f.yaml", "gesture")
    with pytest.raises(ScenarioError, match="min_votes"):
        GestureParams(vote_frames=5, min_votes=6).check("f.yaml", "gesture")
