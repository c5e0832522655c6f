"""Object pose from image points by virtual visual servoing (Mobi paper eqs. 4–9, Algorithm 1)."""

# No `from __future__ import annotations`: yaml_load_typed reads VvsParams' real types.

import dataclasses

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from ..pose import pose_from_vector, pose_vector
from ..validation import check_number
from .camera import PinholeCamera
from .fiducial import MARKER_ID, MARKER_SIDE_M, detect_marker, marker_corners

__all__ = ["VirtualVisualServoPose", "VvsParams", "VvsResult", "homography_pose_guess",
           "initial_pose_guess", "interaction_matrix", "se3_exp", "solve_marker_pose",
           "vvs_pose"]


@dataclasses.dataclass(frozen=True)
class VvsParams:
    """Parameters of the virtual visual servoing."""
    gain: float = 1.0
    """λ of eq. (5): the error decays as exp(−λ k) over the iterations (1: Gauss–Newton)."""
    threshold_px: float = 1e-4
    """Algorithm 1 stops when ‖s(r) − s*‖ (px) is below this."""
    step_tolerance: float = 1e-9
    """Or when the virtual camera stops: ‖v‖ below this. With measured corners (noisy, 8
    equations for 6 unknowns) the least residual is not zero and the threshold above is
    out of reach; the pose is then the least-squares one, valid if its residual is below
    ``max_residual_px``."""
    max_iterations: int = 100
    """Or after this many iterations (the estimate is then flagged invalid)."""
    max_residual_px: float = 2.0
    """A converged pose whose residual exceeds this (px) is rejected (a bad detection)."""
    period: float = 1.0 / 30.0
    """Update period of :class:`VirtualVisualServoPose`, s."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.gain", self.gain, low=0.0, low_open=True, high=2.0)
        check_number(where, f"{key}.threshold_px", self.threshold_px, low=0.0, low_open=True)
        check_number(where, f"{key}.step_tolerance", self.step_tolerance, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.max_iterations", self.max_iterations, low=1, high=10000)
        check_number(where, f"{key}.max_residual_px", self.max_residual_px, low=0.0,
                     low_open=True)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)


@dataclasses.dataclass
class VvsResult:
    X_CO: RigidTransform
    residuals_px: list
    """‖s(r) − s*‖ (px) at each iteration, the last one after the final update."""
    converged: bool

    @property
    def iterations(self) -> int:
        return len(self.residuals_px) - 1


def hat(w) -> np.ndarray:
    """The skew-symmetric matrix w^ with w^ a = w × a."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def se3_exp(v) -> RigidTransform:
    """exp(v^) of a twist v = [ρ; φ] (translation first, eq. 9): R = exp(φ^), t = V ρ."""
    v = np.asarray(v, dtype=float)
    rho, phi = v[:3], v[3:]
    theta = np.linalg.norm(phi)
    W = hat(phi)
    if theta < 1e-8:
        R = np.eye(3) + W + W @ W / 2.0
        V = np.eye(3) + W / 2.0 + W @ W / 6.0
    else:
        a = np.sin(theta) / theta
        b = (1.0 - np.cos(theta)) / theta**2
        c = (theta - np.sin(theta)) / theta**3
        R = np.eye(3) + a * W + b * W @ W
        V = np.eye(3) + b * W + c * W @ W
    return RigidTransform(RotationMatrix(R), V @ rho)


def interaction_matrix(x, y, Z) -> np.ndarray:
    """L of one point feature (x, y) at depth Z (normalised coordinates), 2 × 6 against the
    camera velocity [v; ω]: ṡ = L v (eq. 6)."""
    return np.array([[-1.0 / Z, 0.0, x / Z, x * y, -(1.0 + x * x), y],
                     [0.0, -1.0 / Z, y / Z, 1.0 + y * y, -x * y, -x]])


def initial_pose_guess(corners_px: np.ndarray, side: float, camera: PinholeCamera
                       ) -> RigidTransform:
    """A coarse ^cT_o for Algorithm 1's Initialize(): the marker facing the camera, on the ray
    of its image centre, at the depth its apparent size gives (Z = f·side / mean edge)."""
    edges = np.linalg.norm(corners_px - np.roll(corners_px, -1, axis=0), axis=1)
    Z = camera.f * side / max(float(np.mean(edges)), 1e-6)
    centre = camera.normalized(corners_px.mean(axis=0))
    # Marker axes: x right, y up, z toward the camera → in the camera: x, −y, −z.
    R = RotationMatrix(np.diag([1.0, -1.0, -1.0]))
    return RigidTransform(R, [centre[0] * Z, centre[1] * Z, Z])


def homography_pose_guess(corners_px: np.ndarray, side: float, camera: PinholeCamera
                          ) -> RigidTransform | None:
    """^cT_m of the planar marker from the homography of its 4 corners (the classical planar
    initialisation): x_n ~ H [X, Y, 1], R = [h1 h2 h1×h2]/‖h1‖ (made orthonormal),
    t = h3/‖h1‖. None if degenerate."""
    model = marker_corners(side)[:, :2]
    image = camera.normalized(corners_px)
    A = []
    for (X, Y), (x, y) in zip(model, image):
        A.append([X, Y, 1, 0, 0, 0, -x * X, -x * Y, -x])
        A.append([0, 0, 0, X, Y, 1, -y * X, -y * Y, -y])
    _, _, vt = np.linalg.svd(np.asarray(A))
    H = vt[-1].reshape(3, 3)
    scale = np.linalg.norm(H[:, 0])
    if not scale > 1e-12:
        return None
    H = H / scale
    if H[2, 2] < 0:  # the marker in front of the camera
        H = -H
    r1, r2 = H[:, 0], H[:, 1]
    R = np.column_stack([r1, r2, np.cross(r1, r2)])
    u, _, vh = np.linalg.svd(R)
    R = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vh)]) @ vh
    if not np.all(np.isfinite(R)) or not H[2, 2] > 0:
        return None
    return RigidTransform(RotationMatrix(R), H[:, 2])


def vvs_pose(points_O: np.ndarray, points_px: np.ndarray, camera: PinholeCamera,
             X_CO_initial: RigidTransform, params: VvsParams | None = None) -> VvsResult:
    """Algorithm 1: the pose ^cT_o that projects the model points onto the measured ones.

    Each iteration: transform the model points by T, project them (s(r), normalised),
    ε = s(r) − s*, stop if ‖ε‖·f < threshold; else L = [L_1; …; L_n] (eq. 6), the virtual
    camera velocity v = −λ L⁺ ε (eq. 7), and T ← exp(v^)⁻¹ T (eqs. 8, 9); stop also when
    ‖v‖ < ``step_tolerance`` (the least-squares pose of inconsistent measurements).
    """
    params = params or VvsParams()
    points_O = np.asarray(points_O, dtype=float).reshape(-1, 3)
    s_star = camera.normalized(np.asarray(points_px, dtype=float).reshape(-1, 2)).ravel()
    T = X_CO_initial
    residuals = []
    for _ in range(int(params.max_iterations) + 1):
        p_C = (T.rotation().matrix() @ points_O.T).T + T.translation()
        Z = p_C[:, 2]
        if not np.all(Z > 1e-6):
            return VvsResult(T, residuals + [np.inf], False)
        x, y = p_C[:, 0] / Z, p_C[:, 1] / Z
        s = np.column_stack([x, y]).ravel()
        error = s - s_star
        residuals.append(float(np.linalg.norm(error) * camera.f))
        if not np.isfinite(residuals[-1]):
            return VvsResult(T, residuals, False)
        if residuals[-1] < params.threshold_px:
            return VvsResult(T, residuals, True)
        if len(residuals) > params.max_iterations:
            return VvsResult(T, residuals, False)
        L = np.vstack([interaction_matrix(x[i], y[i], Z[i]) for i in range(len(Z))])
        v = -params.gain * np.linalg.pinv(L) @ error
        T = se3_exp(v).inverse().multiply(T)
        if np.linalg.norm(v) < params.step_tolerance:
            converged = True
            break
    else:
        converged = False
    p_C = (T.rotation().matrix() @ points_O.T).T + T.translation()
    if not np.all(p_C[:, 2] > 1e-6):
        return VvsResult(T, residuals + [np.inf], False)
    s = (p_C[:, :2] / p_C[:, 2:3]).ravel()
    residuals.append(float(np.linalg.norm(s - s_star) * camera.f))
    return VvsResult(T, residuals, converged and np.isfinite(residuals[-1]))


def solve_marker_pose(points_O, corners, camera: PinholeCamera, side: float,
                      X_OM: RigidTransform, params: VvsParams,
                      X_CO_previous: RigidTransform | None = None) -> VvsResult:
    """Algorithm 1 for the marker's corners, started from the previous estimate (kept if it
    converges to less than ``max_residual_px``), else from the homography's and the facing
    initial guesses; the result with the least final residual."""
    if X_CO_previous is not None:
        result = vvs_pose(points_O, corners, camera, X_CO_previous, params)
        if result.converged and result.residuals_px[-1] <= params.max_residual_px:
            return result
    results = []
    for guess in (homography_pose_guess(corners, side, camera),
                  initial_pose_guess(corners, side, camera)):
        if guess is not None:
            results.append(vvs_pose(points_O, corners, camera,
                                    guess.multiply(X_OM.inverse()), params))
    return min(results, key=lambda r: (not r.converged, r.residuals_px[-1]))


class VirtualVisualServoPose(LeafSystem):
    """The pose of an object carrying our ArUco fiducial, by virtual visual servoing.

    .. pydrake_system::

        name: VirtualVisualServoPose
        input_ports:
        - color_image
        - X_WB
        output_ports:
        - X_CO
        - X_WO
        - valid
        - residual_px
        - iterations

    Every period: the fiducial's 4 corners are detected in the image (``cv2.aruco``,
    sub-pixel refined: the desired features s*); the model points are the corners in the
    object frame, X_OM · corners_M. :func:`vvs_pose` (Mobi eqs. 4–9, Algorithm 1) then finds
    ^cT_o, starting from the previous estimate (or, at first, the marker facing the camera
    at the depth its apparent size gives). ``X_WO = X_WB · X_BC · X_CO`` where ``X_WB`` is the
    pose input of the body the camera is mounted on at ``camera.X_PC`` (= X_BC; e.g. the
    mobile base, from odometry); leave it unconnected for a camera fixed in the world
    (X_WB = I). The input is sampled with the image, so a moving camera's X_WO is
    consistent. Poses are [qw, qx, qy, qz, x, y, z]. When the marker is not seen or
    VVS does not converge, the outputs keep their last values and ``valid`` is 0.
    """

    def __init__(self, camera: PinholeCamera, params: VvsParams | None = None,
                 X_OM: RigidTransform | None = None, marker_id: int = MARKER_ID,
                 marker_side: float = MARKER_SIDE_M):
        super().__init__()
        self._camera = camera
        self._params = params = params or VvsParams()
        params.check("VirtualVisualServoPose", "params")
        self._X_OM = X_OM or RigidTransform()
        self._marker_id, self._side = int(marker_id), float(marker_side)
        self._points_O = (self._X_OM.rotation().matrix() @ marker_corners(marker_side).T).T \
            + self._X_OM.translation()
        self._image = self.DeclareAbstractInputPort(
            name="color_image", model_value=Value(ImageRgba8U()))
        self._X_WB = self.DeclareVectorInputPort(name="X_WB", size=7)
        identity = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        # State: X_CO (7), X_WO (7), valid, residual, iterations.
        self._index = self.DeclareDiscreteState(
            vector=np.array(identity + identity + [0.0, 0.0, 0.0]))
        parts = {"X_CO": slice(0, 7), "X_WO": slice(7, 14), "valid": slice(14, 15),
                 "residual_px": slice(15, 16), "iterations": slice(16, 17)}
        self._outputs = {
            name: self.DeclareVectorOutputPort(
                name=name, size=part.stop - part.start, calc=self._make_calc(part),
                prerequisites_of_calc={self.xd_ticket()})
            for name, part in parts.items()}
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)

    def get_input_port_color_image(self):
        return self._image

    def get_input_port_X_WB(self):
        return self._X_WB

    def get_output_port_X_CO(self):
        return self._outputs["X_CO"]

    def get_output_port_X_WO(self):
        return self._outputs["X_WO"]

    def get_output_port_valid(self):
        return self._outputs["valid"]

    def get_output_port_residual_px(self):
        return self._outputs["residual_px"]

    def get_output_port_iterations(self):
        return self._outputs["iterations"]

    def _make_calc(self, part):
        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self._index).value()[part])
        return calc

    def estimate(self, image, X_CO_previous: RigidTransform | None = None) -> VvsResult | None:
        """Detection + VVS on one image; None when the marker is not seen."""
        corners = detect_marker(image, self._marker_id)
        if corners is None:
            return None
        return self.solve(corners, X_CO_previous)

    def solve(self, corners, X_CO_previous: RigidTransform | None = None) -> VvsResult:
        """VVS from the previous estimate if it converges well, else from the homography's
        and the facing initial poses, keeping the least residual (a planar target has two
        poses that project nearly alike; Gauss–Newton finds the one near its start)."""
        return solve_marker_pose(self._points_O, corners, self._camera, self._side,
                                 self._X_OM, self._params, X_CO_previous)

    def _camera_pose(self, context) -> RigidTransform | None:
        """X_WC = X_WB · X_BC; None for a non-finite or degenerate X_WB."""
        if not self._X_WB.HasValue(context):
            return self._camera.X_PC
        x = np.asarray(self._X_WB.Eval(context), dtype=float)
        if not (np.all(np.isfinite(x)) and np.linalg.norm(x[:4]) > 1e-9):
            return None
        return pose_from_vector(x).multiply(self._camera.X_PC)

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._index).value().copy()
        previous = None
        if state[14] > 0.5:
            previous = pose_from_vector(state[:7])
        result = self.estimate(self._image.Eval(context), previous)
        X_WC = self._camera_pose(context)
        ok = (result is not None and result.converged and X_WC is not None
              and result.residuals_px[-1] <= self._params.max_residual_px)
        if ok:
            state[0:7] = pose_vector(result.X_CO)
            state[7:14] = pose_vector(X_WC.multiply(result.X_CO))
            state[15], state[16] = result.residuals_px[-1], result.iterations
        state[14] = 1.0 if ok else 0.0
        discrete_state.get_mutable_vector(self._index).SetFromVector(state)
