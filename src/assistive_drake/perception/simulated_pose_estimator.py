"""A stand-in for OpenPose: the user's body keypoints projected into a camera, with noise."""

# No `from __future__ import annotations`: yaml_load_typed reads PoseEstimatorParams' types.

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from ..validation import check_number
from .camera import PinholeCamera

__all__ = ["KEYPOINTS", "PoseEstimatorParams", "SimulatedPoseEstimator"]

#: Body keypoints, in the order of the ``keypoints`` output (OpenPose's body parts we use;
#: the user model has a ``keypoint_<name>`` frame for each).
KEYPOINTS = ("nose", "left_eye", "right_eye", "neck", "left_shoulder", "right_shoulder",
             "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hip", "right_hip")

_STREAM = 7  # stream id of this system's seeded generators


@dataclasses.dataclass(frozen=True)
class PoseEstimatorParams:
    """Parameters of :class:`SimulatedPoseEstimator`."""
    noise_px: float = 2.0
    """Standard deviation of the pixel noise of each keypoint."""
    dropout: float = 0.05
    """Probability that a keypoint is missed in a frame."""
    confidence: float = 0.8
    """Confidence reported for a detected keypoint (0 for a missed one)."""
    period: float = 1.0 / 30.0
    """Frame period, s."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.noise_px", self.noise_px, low=0.0)
        check_number(where, f"{key}.dropout", self.dropout, low=0.0, high=1.0)
        check_number(where, f"{key}.confidence", self.confidence, low=0.0, high=1.0)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)


class SimulatedPoseEstimator(LeafSystem):
    """The 2-D body keypoints a pose estimator (OpenPose) would report for the simulated user.

    .. pydrake_system::

        name: SimulatedPoseEstimator
        input_ports:
        - body_poses
        output_ports:
        - keypoints

    Every frame k the user's ``keypoint_<name>`` frames (``seated_user_articulated.sdf``, in
    :data:`KEYPOINTS` order) are projected into
    the camera (mounted at ``camera.X_PC`` on the body ``camera_body``, or in the world),
    plus Gaussian pixel noise (σ = ``noise_px``); each keypoint is dropped with probability
    ``dropout``, as are keypoints behind the camera or outside the image. ``keypoints`` is
    [u, v, c] per keypoint (c the confidence, 0 when missing, then u = v = 0 as OpenPose
    reports). The noise of frame k comes from ``numpy.random.default_rng([seed, 7, k])``, so
    a run is reproducible whatever else it simulates.
    """

    def __init__(self, plant: MultibodyPlant, user, camera: PinholeCamera,
                 params: PoseEstimatorParams | None = None, seed: int = 0,
                 camera_body=None):
        super().__init__()
        self._params = params = params or PoseEstimatorParams()
        params.check("SimulatedPoseEstimator", "params")
        self._camera, self._seed = camera, int(seed)
        self._frames = []
        for name in KEYPOINTS:
            frame = plant.GetFrameByName(f"keypoint_{name}", user)
            self._frames.append((int(frame.body().index()), frame.GetFixedPoseInBodyFrame()))
        self._camera_body = None if camera_body is None else int(camera_body.index())
        self._poses = self.DeclareAbstractInputPort(
            name="body_poses", model_value=Value([RigidTransform()]))
        self._index = self.DeclareDiscreteState(num_state_variables=3 * len(KEYPOINTS))
        self._keypoints = self.DeclareVectorOutputPort(
            name="keypoints", size=3 * len(KEYPOINTS), calc=self._calc,
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)

    def get_input_port_body_poses(self):
        return self._poses

    def get_output_port_keypoints(self):
        return self._keypoints

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._index).value())

    def true_pixels(self, poses) -> np.ndarray:
        """Noise-free (u, v) of every keypoint (NaN behind the camera)."""
        points = np.array([poses[b].multiply(X_BF).translation() for b, X_BF in self._frames])
        if self._camera_body is not None:
            X_WB = poses[self._camera_body]
            points = X_WB.inverse().multiply(points.T).T  # into the camera's parent frame
        return self._camera.project(points)

    def _update(self, context, discrete_state):
        p, cam = self._params, self._camera
        k = int(round(context.get_time() / p.period))
        rng = np.random.default_rng([self._seed, _STREAM, k])
        uv = self.true_pixels(self._poses.Eval(context))
        n = len(uv)
        uv = uv + rng.normal(0.0, p.noise_px, size=(n, 2))
        seen = rng.random(n) >= p.dropout
        seen &= np.all(np.isfinite(uv), axis=1)
        seen &= (uv[:, 0] >= 0) & (uv[:, 0] < cam.width) & (uv[:, 1] >= 0) & \
            (uv[:, 1] < cam.height)
        out = np.zeros((n, 3))
        out[seen, :2] = uv[seen]
        out[seen, 2] = p.confidence
        discrete_state.get_mutable_vector(self._index).SetFromVector(out.ravel())
