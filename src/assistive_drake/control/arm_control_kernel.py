"""The soft-robotics control kernel as one system: the 1 kHz hot path (DLR paper §3.1).

The same laws as the six modular systems (:class:`TcpKinematics`, :class:`VirtualEnvironment`,
:class:`DesiredPoseIntegrator`, :class:`CartesianImpedanceController`,
:class:`MomentumObserver`, :class:`CollisionDetector`), called from one LeafSystem: the arm's
kinematics and dynamics are computed once per step (not five times), each law is evaluated
once per step, and the Drake binding calls and Python callbacks of six systems wired by a
diagram (each 5–10 µs inside a simulation) shrink to about thirty calls and four callbacks.
The modular systems stay for tests and per-law ``Linearize``.
"""

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import (BasicVector_, LeafSystem_, NumericParameterIndex,
                                       ValueProducer)
from pydrake.systems.scalar_conversion import TemplateSystem

from . import kernel_jit, kernel_step_jit
from .cartesian_impedance_controller import (CartesianImpedanceParams, LimitedTorque,
                                             impedance_stiffness, impedance_torque,
                                             limit_torque)
from .collision_detector import CONTACT, CollisionDetectorParams, detector_step
from .desired_pose_integrator import (STATE_SIZE as INTEGRATOR_STATE_SIZE, release_blocked,
                                      DesiredPoseIntegratorParams, desired_pose_initial_state,
                                      desired_pose_step)
from .momentum_observer import MomentumObserverParams, observer_initial_state, observer_step
from .robot_model import RobotKinematics, RobotModel, with_base_motion
from .tcp_kinematics import tcp_pose_and_velocity
from .virtual_environment import (VirtualEnvironmentParams, wall_arrays, wall_forces,
                                  walls_from_params)

__all__ = ["ArmControlKernel", "ArmControlKernel_", "ArmControlKernelParams"]


@dataclasses.dataclass(frozen=True)
class ArmControlKernelParams:
    """Parameters of the soft-robotics control kernel, one section per law."""
    impedance: CartesianImpedanceParams = dataclasses.field(
        default_factory=CartesianImpedanceParams)
    walls: VirtualEnvironmentParams = dataclasses.field(default_factory=VirtualEnvironmentParams)
    integrator: DesiredPoseIntegratorParams = dataclasses.field(
        default_factory=DesiredPoseIntegratorParams)
    observer: MomentumObserverParams = dataclasses.field(default_factory=MomentumObserverParams)
    detector: CollisionDetectorParams = dataclasses.field(
        default_factory=CollisionDetectorParams)

    def check(self, where: str, key: str) -> None:
        for name in ("impedance", "walls", "integrator", "observer", "detector"):
            getattr(self, name).check(where, f"{key}.{name}")


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


class _Kinematics(typing.NamedTuple):
    """The kinematics cache value: everything the outputs and the update read of one state."""
    robot: RobotKinematics
    X_WT: np.ndarray
    V_WT: np.ndarray
    f_V: np.ndarray
    """Total wall force at the TCP, world frame."""
    tau_VE: np.ndarray
    """The walls' torque, generalized (not actuation) order."""
    active_walls: np.ndarray


@TemplateSystem.define("ArmControlKernel_", T_list=[float, AutoDiffXd])
def ArmControlKernel_(T):

    class Impl(LeafSystem_[T]):
        """The arm's control kernel in one system: TCP kinematics, virtual walls, desired
        pose from the commanded velocity with wall shaping and reflexes, Cartesian impedance,
        momentum observer and collision detector.

        .. pydrake_system::

            name: ArmControlKernel
            input_ports:
            - estimated_state
            - V_WT_commanded
            - applied_actuation
            - payload_kg (optional)
            - release_block (optional)
            - base_motion_torque (optional)
            output_ports:
            - actuation
            - X_WT
            - V_WT
            - X_WT_desired
            - wall_wrench
            - wall_torque
            - active_walls
            - external_torque
            - collision
            - contact
            - rejected_inputs
            - torque_limited

        Vogel et al., "An assistive decision-and-control architecture for force-sensitive
        hand–arm systems driven by human–machine interfaces", IJRR 2015 (DESIGN §5.1), with
        x the TCP pose, x_d the desired pose, x̃ their error ([rotation vector; p_d − p]),
        J the TCP Jacobian and V = J q̇ (all world frame, [ω; v])::

            τ_imp = Jᵀ (K x̃ − D V) + g(q) + N J_eᵀ f_e,   D_ii = 2ζ sqrt(K_ii Λ_ii)   (D2)
            f_Vi  = max(0, K_Vi δ_i − D_Vi ẋ·n_i) n_i,    τ_VE = J_vᵀ Σ f_Vi       (D3, D4)
            u     = clip(τ_imp + τ_VE, −τ_max, τ_max)                             (actuation)
            x_d  ← x_d + k·(ẋ_cmd − shaping at the walls) dt, reflexes           (D5, D6)
            s_k   = s_{k−1} + h (τ_applied − B q̇ + Cᵀq̇ − g + r_{k−1}),  r_k = K_O (M q̇ − s_k)
            level = contact / collision from max_i |r_i| / τ_thr,i with hysteresis

        (each law in full in the docstring of its modular system and its law function:
        :func:`tcp_pose_and_velocity`, :func:`wall_forces`, :func:`desired_pose_step`,
        :func:`impedance_torque`, :func:`observer_step`, :func:`detector_step`). The
        observer after Haddadin, Albu-Schäffer, De Luca and Hirzinger (IROS 2008).

        Per step the kinematics and dynamics of the controller plant (X_WT, J, M, M⁻¹, g,
        Cq̇, Ṁq̇, the elbow's Jacobian and position) and the stateless wall law are one
        cache entry whose only prerequisites are ``estimated_state`` and the payload; the
        impedance torque is a second cache entry (that and the desired pose), read by
        ``actuation`` and ``torque_limited``: evaluated once per step. The state is one
        discrete vector with one period (``Linearize`` needs that)::

            [integrator (13) | observer: s (n), r (n), started | detector: level, d (3)]

        and one periodic update computes every next state from the current ones, as the
        modular systems do when wired together (each reads the others' current outputs):
        the integrator the current ``collision``, the detector the current
        ``external_torque``. ``X_WT``, ``V_WT``, ``wall_*`` and ``actuation`` are direct
        feedthrough of ``estimated_state`` (sampled once per 1 ms plant step); the other
        outputs are state.

        The float instance runs the numba-compiled transcription of the same laws
        (:mod:`.kernel_jit`) when numba is installed, the generic laws otherwise; both agree
        to 1e-10 (tested). On the compiled path each cache entry is one compiled call that
        writes into a buffer its cache value owns (:mod:`.kernel_step_jit`), and the update
        is one more. The AutoDiffXd instance (for ``Linearize``) always runs the generic
        laws.

        ``applied_actuation`` is the torque the joints received over the period that just
        ended: connect the plant's ``get_net_actuation_output_port(arm)``, not this system's
        ``actuation``, and hold it one period if the plant's ports are not sampled (see
        :class:`MomentumObserver`). ``payload_kg`` is the mass held at the
        TCP (the grasped bottle); while it is not connected the numeric parameter
        ``payload_kg`` (default ``params.impedance.payload_kg``) is used. The impedance's
        gravity compensation and the observer's model both include it, so a held bottle
        does not read as an external torque. ``base_motion_torque`` (generalized, when
        connected) is what the arm needs because the base under it moves
        (:class:`~assistive_drake.base.BaseMotionTorque`); it is added to g(q) in both.

        Args:
            controller_plant: finalized float plant of the arm with the hand welded
                (``make_robot_plant(station, hand_joints=False, payload_frame="tcp")``).
            params: any object with ``impedance``, ``walls``, ``integrator``, ``observer``
                and ``detector`` sections (:class:`ArmControlKernelParams`).
            q_nominal: joint positions whose elbow position is the null-space target.
            use_jit: the float instance runs the numba-compiled transcription of the laws
                (:mod:`.kernel_jit`, equal to the generic laws to 1e-10); None: when numba
                is installed. The AutoDiffXd instance always runs the generic laws.
        """

        def _construct(self, controller_plant: MultibodyPlant, params=None, q_nominal=None,
                       use_jit=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if use_jit and not kernel_jit.AVAILABLE:
                raise ValueError("ArmControlKernel: use_jit=True needs numba")
            self._use_jit = use_jit
            self._jit = T == float and (kernel_jit.AVAILABLE if use_jit is None else use_jit)
            params = params if params is not None else ArmControlKernelParams()
            self._plant_float, self._params = controller_plant, params
            imp, obs, det, integ = (params.impedance, params.observer, params.detector,
                                    params.integrator)
            for name, frame in (("walls", params.walls.tcp_frame),
                                ("detector", det.tcp_frame)):
                if frame != imp.tcp_frame:
                    raise ValueError(f"ArmControlKernel: {name}.tcp_frame {frame!r} differs "
                                     f"from impedance.tcp_frame {imp.tcp_frame!r}")
            if not integ.period == obs.period == det.period:
                raise ValueError(f"ArmControlKernel: one period for the whole kernel, got "
                                 f"integrator {integ.period}, observer {obs.period}, "
                                 f"detector {det.period}")
            if imp.payload_kg != obs.payload_kg:
                raise ValueError(f"ArmControlKernel: one payload for impedance and observer, "
                                 f"got {imp.payload_kg} and {obs.payload_kg} kg")
            self._robot = robot = RobotModel(controller_plant, T, imp.tcp_frame,
                                             imp.elbow_frame)
            n = robot.nq
            self._n = n
            if len(det.contact_threshold) != n:
                raise ValueError(f"ArmControlKernel: detector.contact_threshold needs {n} "
                                 f"values, got {len(det.contact_threshold)}")
            q_nominal = np.zeros(n) if q_nominal is None else np.asarray(q_nominal, float)
            if q_nominal.shape != (n,) or not np.all(np.isfinite(q_nominal)):
                raise ValueError(f"ArmControlKernel: q_nominal must be {n} finite joint "
                                 f"positions")
            self._q_nominal = q_nominal
            self._elbow_on = imp.elbow_stiffness > 0 or imp.elbow_damping > 0
            nominal = RobotModel(controller_plant, float, imp.tcp_frame, imp.elbow_frame)
            self._p_elbow_nominal = nominal.kinematics(np.r_[q_nominal, np.zeros(n)],
                                                       elbow=True).p_elbow
            self._K = impedance_stiffness(imp)
            self._threshold = np.asarray(det.contact_threshold, dtype=float)
            self.walls = walls_from_params(params.walls)
            self._walls = walls = wall_arrays(self.walls)
            m = len(self.walls)
            spheres = walls.spheres
            self._jit_walls = (
                walls.normals.copy(), walls.offsets.copy(), walls.planes.astype(np.int64),
                np.array([i for i, _, _ in spheres], dtype=np.int64),
                np.array([c for _, c, _ in spheres], dtype=float).reshape(-1, 3),
                np.array([r for _, _, r in spheres], dtype=float), walls.stiffness,
                walls.damping)
            self._jit_integrator = kernel_jit.integrator_parameters(integ)
            self._jit_elbow = (np.zeros((3, n)), np.zeros(3)) if not self._elbow_on else None
            self._Bt = robot.Bt
            self._B = robot.Bt.T.copy()
            # The compiled path on per-context buffers (kernel_step_jit), where the arm's
            # model is compiled too.
            self._fused = self._jit and robot.compiled_chain is not None
            if self._fused:
                self._layout, self._shapes = kernel_step_jit.kinematics_layout(n, m)
                self._zeros_n = np.zeros(n)
                self._kinematics_args = (self._elbow_on, self._layout,
                                         *robot.compiled_chain.args, *self._jit_walls)
                self._impedance_args = (
                    self._K, float(imp.damping_ratio), self._elbow_on,
                    self._p_elbow_nominal if self._elbow_on else np.zeros(3),
                    float(imp.elbow_stiffness), float(imp.elbow_damping), self._Bt,
                    robot.effort_limits)
                self._update_args = (
                    robot.joint_damping, self._jit_integrator, float(obs.gain),
                    float(obs.period), self._threshold, float(det.collision_factor),
                    float(det.release_ratio))
            self.integrator_slice = slice(0, INTEGRATOR_STATE_SIZE)
            self.observer_slice = slice(INTEGRATOR_STATE_SIZE, INTEGRATOR_STATE_SIZE + 2 * n + 1)
            self.detector_slice = slice(self.observer_slice.stop, self.observer_slice.stop + 4)
            self._r = slice(INTEGRATOR_STATE_SIZE + n, INTEGRATOR_STATE_SIZE + 2 * n)
            self._level = self.detector_slice.start

            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            self._command = self.DeclareVectorInputPort(name="V_WT_commanded", size=6)
            self._applied = self.DeclareVectorInputPort(name="applied_actuation", size=n)
            self._payload = self.DeclareVectorInputPort(name="payload_kg", size=1)
            self._release = self.DeclareVectorInputPort(name="release_block", size=1)
            self._base_torque = self.DeclareVectorInputPort(name="base_motion_torque", size=n)
            self._payload_index = self.DeclareNumericParameter(
                model_vector=BasicVector_[T]([imp.payload_kg]))
            model = np.concatenate([desired_pose_initial_state([1.0] + [0.0] * 6),
                                    np.zeros(2 * n + 1), np.zeros(4)])
            self._index = self.DeclareDiscreteState(model_vector=BasicVector_[T](model))

            self._kinematics = self.DeclareCacheEntry(
                description="kinematics, dynamics and walls",
                value_producer=ValueProducer(allocate=self._allocate_kinematics,
                                             calc=self._calc_kinematics),
                prerequisites_of_calc={
                    self.input_port_ticket(self._state.get_index()),
                    self.input_port_ticket(self._payload.get_index()),
                    self.input_port_ticket(self._base_torque.get_index()),
                    self.numeric_parameter_ticket(NumericParameterIndex(self._payload_index))})
            self._impedance = self.DeclareCacheEntry(
                description="impedance torque",
                value_producer=ValueProducer(allocate=self._allocate_impedance,
                                             calc=self._calc_impedance),
                prerequisites_of_calc={self._kinematics.ticket(),
                                       self.discrete_state_ticket(self._index)})

            kinematics, impedance = {self._kinematics.ticket()}, {self._impedance.ticket()}
            state = {self.xd_ticket()}
            self._outputs = {}
            for name, size, calc, prerequisites in (
                    ("actuation", n, self._calc_actuation, impedance),
                    ("X_WT", 7, self._calc_X_WT, kinematics),
                    ("V_WT", 6, self._calc_V_WT, kinematics),
                    ("X_WT_desired", 7, self._calc_X_WT_desired, state),
                    ("wall_wrench", 6, self._calc_wall_wrench, kinematics),
                    ("wall_torque", n, self._calc_wall_torque, kinematics),
                    ("active_walls", m, self._calc_active_walls, kinematics),
                    ("external_torque", n, self._calc_external_torque, state),
                    ("collision", 4, self._calc_collision, state),
                    ("contact", 1, self._calc_contact, state),
                    ("rejected_inputs", 1, self._calc_rejected_inputs, state),
                    ("torque_limited", 1, self._calc_torque_limited, impedance)):
                self._outputs[name] = self.DeclareVectorOutputPort(
                    name=name, size=size, calc=calc, prerequisites_of_calc=prerequisites)
            self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=integ.period, offset_sec=0.0, update=self._update)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._params, other._q_nominal,
                            other._use_jit if T == float else None, converter=converter)

        # Ports.

        def get_input_port_estimated_state(self):
            return self._state

        def get_input_port_V_WT_commanded(self):
            return self._command

        def get_input_port_applied_actuation(self):
            return self._applied

        def get_input_port_payload_kg(self):
            return self._payload

        def get_input_port_release_block(self):
            return self._release

        def get_input_port_base_motion_torque(self):
            return self._base_torque

        def get_output_port_actuation(self):
            return self._outputs["actuation"]

        def get_output_port_X_WT(self):
            return self._outputs["X_WT"]

        def get_output_port_V_WT(self):
            return self._outputs["V_WT"]

        def get_output_port_X_WT_desired(self):
            return self._outputs["X_WT_desired"]

        def get_output_port_wall_wrench(self):
            return self._outputs["wall_wrench"]

        def get_output_port_wall_torque(self):
            return self._outputs["wall_torque"]

        def get_output_port_active_walls(self):
            return self._outputs["active_walls"]

        def get_output_port_external_torque(self):
            return self._outputs["external_torque"]

        def get_output_port_collision(self):
            return self._outputs["collision"]

        def get_output_port_contact(self):
            return self._outputs["contact"]

        def get_output_port_rejected_inputs(self):
            return self._outputs["rejected_inputs"]

        def get_output_port_torque_limited(self):
            return self._outputs["torque_limited"]

        def set_payload_mass(self, context, mass: float) -> None:
            """Sets the mass held at the TCP while ``payload_kg`` is not connected."""
            context.get_mutable_numeric_parameter(self._payload_index).SetAtIndex(0, mass)

        # Cache entries.

        def _payload_mass(self, context):
            if self._payload.HasValue(context):
                return self._payload.Eval(context)[0]
            return context.get_numeric_parameter(self._payload_index).GetAtIndex(0)

        def _kin(self, context) -> _Kinematics:
            value = self._kinematics.Eval(context)
            return value.value if self._fused else value

        def _imp(self, context) -> LimitedTorque:
            value = self._impedance.Eval(context)
            return value.value if self._fused else value

        def _allocate_kinematics(self):
            if not self._fused:
                return AbstractValue.Make(None)
            return AbstractValue.Make(_KinematicsBuffer(self._layout, self._shapes,
                                                        self._elbow_on))

        def _allocate_impedance(self):
            return AbstractValue.Make(_ImpedanceBuffer(self._n) if self._fused else None)

        def _base_motion(self, context):
            port = self._base_torque
            return port.Eval(context) if port.HasValue(context) else self._zeros_n

        def _calc_kinematics(self, context, value):
            if self._fused:
                kernel_step_jit.kinematics_and_walls(
                    self._state.Eval(context), self._payload_mass(context),
                    self._base_motion(context), *self._kinematics_args,
                    value.get_mutable_value().flat)
                return
            k = self._robot.kinematics(self._state.Eval(context), self._payload_mass(context),
                                       dynamics=True, mass_rate=True, elbow=self._elbow_on,
                                       inverse=not self._jit)
            k = with_base_motion(k, self._base_torque, context)
            if self._jit:
                X_WT, V_WT, f_V, tau_VE, active = kernel_jit.state_laws(
                    k.R_WT, k.p_WT, k.J_WT, k.v, *self._jit_walls)
            else:
                X_WT, V_WT = tcp_pose_and_velocity(k.R_WT, k.p_WT, k.J_WT, k.v)
                f_V, tau_VE, active = wall_forces(k.p_WT, k.J_WT[3:], k.v, self._walls)
            value.set_value(_Kinematics(k, X_WT, V_WT, f_V, tau_VE, active))

        def _calc_impedance(self, context, value):
            """(u, torque limited) from the current state's kinematics and x_d."""
            if self._fused:
                kernel_step_jit.impedance_into(
                    self._kinematics.Eval(context).flat, self._layout,
                    context.get_discrete_state_vector().value(), *self._impedance_args,
                    value.get_mutable_value().flat)
                return
            kin = self._kinematics.Eval(context)
            k = kin.robot
            p = self._params.impedance
            elbow = ((k.J_elbow, k.p_elbow, self._p_elbow_nominal, p.elbow_stiffness,
                      p.elbow_damping) if self._elbow_on else None)
            X_WT_desired = context.get_discrete_state_vector().value()[:7] if T == float \
                else context.get_discrete_state_vector().CopyToVector()[:7]
            if self._jit:
                J_e, p_e = (k.J_elbow, k.p_elbow) if self._elbow_on else self._jit_elbow
                value.set_value(LimitedTorque(*kernel_jit.impedance_step(
                    kin.X_WT, X_WT_desired, k.v, k.J_WT, k.M, k.g, kin.tau_VE, self._K,
                    p.damping_ratio, self._elbow_on, J_e, p_e,
                    self._p_elbow_nominal if self._elbow_on else np.zeros(3),
                    float(p.elbow_stiffness), float(p.elbow_damping), self._Bt,
                    self._robot.effort_limits)))
                return
            tau = impedance_torque(kin.X_WT, X_WT_desired, k.v, k.J_WT, k.M_inv, k.g,
                                   kin.tau_VE, self._K, p.damping_ratio, elbow)
            value.set_value(limit_torque(self._Bt @ tau, self._robot.effort_limits))

        # Outputs.

        def _calc_actuation(self, context, output):
            output.SetFromVector(self._imp(context).u)

        def _calc_torque_limited(self, context, output):
            output.SetAtIndex(0, 1.0 if self._imp(context).limited else 0.0)

        def _calc_X_WT(self, context, output):
            output.SetFromVector(self._kin(context).X_WT)

        def _calc_V_WT(self, context, output):
            output.SetFromVector(self._kin(context).V_WT)

        def _calc_wall_wrench(self, context, output):
            f = self._kin(context).f_V
            output.SetFromVector(np.concatenate([f * 0.0, f]))

        def _calc_wall_torque(self, context, output):
            output.SetFromVector(self._Bt @ self._kin(context).tau_VE)

        def _calc_active_walls(self, context, output):
            output.SetFromVector(self._kin(context).active_walls)

        def _xd(self, context):
            return context.get_discrete_state_vector().CopyToVector()

        def _calc_X_WT_desired(self, context, output):
            output.SetFromVector(self._xd(context)[:7])

        def _calc_rejected_inputs(self, context, output):
            output.SetFromVector(self._xd(context)[7:8])

        def _calc_external_torque(self, context, output):
            output.SetFromVector(self._xd(context)[self._r])

        def _calc_collision(self, context, output):
            output.SetFromVector(self._xd(context)[self.detector_slice])

        def _calc_contact(self, context, output):
            level = _value(self._xd(context)[self._level])
            output.SetAtIndex(0, 1.0 if level >= CONTACT else 0.0)

        # Events.

        def _initialize(self, context, discrete_state):
            """x_d ← X_WT; the observer restarts (s = M q̇, r = 0, not started)."""
            kin = self._kin(context)
            xd = self._xd(context)
            discrete_state.get_mutable_vector(self._index).SetFromVector(np.concatenate([
                desired_pose_initial_state(kin.X_WT),
                observer_initial_state(kin.robot.M, kin.robot.v),
                xd[self.detector_slice]]))

        def _update(self, context, discrete_state):
            p = self._params
            xd = self._xd(context)
            release_blocked(xd, self._release, context)
            if self._fused:
                discrete_state.get_mutable_vector(self._index).SetFromVector(
                    kernel_step_jit.kernel_update_from(
                        xd, self._kinematics.Eval(context).flat, self._layout,
                        self._command.Eval(context), self._B @ self._applied.Eval(context),
                        *self._update_args))
                return
            kin = self._kinematics.Eval(context)
            k, X_WT, f_V = kin.robot, kin.X_WT, kin.f_V
            if self._jit:
                discrete_state.get_mutable_vector(self._index).SetFromVector(
                    kernel_jit.kernel_update(
                        xd, X_WT, self._command.Eval(context), f_V, k.M, k.v,
                        self._B @ self._applied.Eval(context), self._robot.joint_damping,
                        k.Mdot_v, k.Cv, k.g, k.J_WT, self._jit_integrator,
                        float(p.observer.gain), float(p.observer.period), self._threshold,
                        float(p.detector.collision_factor), float(p.detector.release_ratio)))
                return
            collision = xd[self.detector_slice]
            integrator = desired_pose_step(xd[self.integrator_slice], X_WT,
                                           self._command.Eval(context), f_V, collision,
                                           p.integrator)
            observer = observer_step(xd[self.observer_slice], k.M, k.v,
                                     self._B @ self._applied.Eval(context),
                                     self._robot.joint_damping, k.Mdot_v, k.Cv, k.g,
                                     p.observer.gain, p.observer.period)
            detector = detector_step(collision, xd[self._r], k.J_WT, self._threshold,
                                     p.detector.collision_factor, p.detector.release_ratio)
            discrete_state.get_mutable_vector(self._index).SetFromVector(
                np.concatenate([integrator, observer, detector]))

    return Impl


class _KinematicsBuffer:
    """The compiled path's kinematics cache value: one flat buffer, and ``value`` (what the
    generic path's cache holds) made of views into it. A context's copy gets its own."""

    def __init__(self, layout, shapes, elbow_on, flat=None):
        self._args = (layout, shapes, elbow_on)
        self.flat = np.zeros(int(layout[-1])) if flat is None else flat
        f = {name: self.flat[layout[i]:layout[i + 1]].reshape(shape)
             for i, (name, shape) in enumerate(shapes.items())}
        k = RobotKinematics(f["q"], f["v"], f["R"], f["p"], f["J"], f["M"], None, f["g"],
                            f["Cv"], f["Mdv"], f["J_e"] if elbow_on else None,
                            f["p_e"] if elbow_on else None)
        self.value = _Kinematics(k, f["X"], f["V"], f["f"], f["tau"], f["active"])

    def __deepcopy__(self, memo):
        return _KinematicsBuffer(*self._args, flat=self.flat.copy())


class _ImpedanceBuffer:
    """The compiled path's impedance cache value: [u; limited], and ``value`` read from it."""

    def __init__(self, n, flat=None):
        self.flat = np.zeros(n + 1) if flat is None else flat
        self._n, self._u = n, self.flat[:n]

    @property
    def value(self) -> LimitedTorque:
        return LimitedTorque(self._u, self.flat[self._n] > 0.5)

    def __deepcopy__(self, memo):
        return _ImpedanceBuffer(self._n, self.flat.copy())


ArmControlKernel = ArmControlKernel_[None]
