"""Joint health monitor: a model-based estimate of each joint's motion, its residual to the
encoder, and fuzzy identification of sensor and actuator failures (Vanderbilt report §4)."""

# No `from __future__ import annotations`: the typed loader reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from ..control.robot_model import RobotModel
from ..validation import ScenarioError, check_number
from .fuzzy_fault_identifier import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE,
                                     FuzzyFaultParams, fault_code, identify)

__all__ = ["JointHealthMonitor", "JointHealthParams"]

_MAX_RATE = 100.0
"""rad/s: a model joint faster than this has diverged."""


@dataclasses.dataclass(frozen=True)
class JointHealthParams:
    """``health``: the monitor's rates, its model's restart window and the fuzzy rules."""
    period: float = 0.001
    """Step of the model's integration, s (the plant's)."""
    identify_period: float = 0.01
    """Period of the fuzzy identification, s."""
    window_s: float = 0.05
    """While every joint is healthy the model restarts from the encoders this often, s (an
    open-loop model drifts: the window bounds the healthy residual)."""
    confirm: int = 2
    """Consecutive identifications of the same fault before it is latched."""
    fuzzy: FuzzyFaultParams = dataclasses.field(default_factory=FuzzyFaultParams)
    safe_stiffness: typing.List[float] = dataclasses.field(
        default_factory=lambda: [20.0, 20.0, 10.0, 10.0, 2.0, 2.0, 1.0])
    """After an actuator failure (:class:`.SafeStateTorque`): the soft joint stiffness that
    keeps the gravity-compensated arm from wandering off its posture, N·m/rad per joint."""
    safe_damping: typing.List[float] = dataclasses.field(
        default_factory=lambda: [8.0, 8.0, 4.0, 4.0, 1.0, 1.0, 0.3])
    """... and its joint damping, N·m·s/rad per joint."""

    def check(self, where: str, key: str) -> None:
        for name in ("period", "identify_period", "window_s"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0, low_open=True)
        if self.identify_period < self.period or self.window_s < self.identify_period:
            raise ScenarioError(f"{where}: {key}: expected period <= identify_period <= "
                                f"window_s, got {self.period}, {self.identify_period}, "
                                f"{self.window_s}")
        check_number(where, f"{key}.confirm", self.confirm, low=1)
        for name in ("safe_stiffness", "safe_damping"):
            for i, value in enumerate(getattr(self, name)):
                check_number(where, f"{key}.{name}[{i}]", value, low=0.0)
        self.fuzzy.check(where, f"{key}.fuzzy")


class JointHealthMonitor(LeafSystem):
    """Per joint: the residual between the encoder and a model driven by the commanded
    torque, and a fuzzy verdict healthy (0) / sensor failure (2) / actuator failure (4).

    .. pydrake_system::

        name: JointHealthMonitor
        input_ports:
        - encoder_state
        - commanded_torque
        - motor_torque
        - payload_kg (optional)
        - reset (optional)
        - external_torque (optional)
        output_ports:
        - residual
        - fuzzy_output
        - joint_status
        - fault
        - faulty_joint
        - estimated_state

    The model is the arm's controller plant, integrated every ``period`` h from the torque
    the controller commanded and the load known at its last restart, τ_L (the kernel's
    ``external_torque`` estimate then: a held bottle's offset, a contact; semi-implicit
    Euler; B the joint damping)::

        q̈_m = M(q_m)⁻¹ (τ_cmd + τ_L − C(q_m, q̇_m) q̇_m − g(q_m) − B q̇_m)
        q̇_m ← q̇_m + h q̈_m,   q_m ← q_m + h q̇_m,   r = q_encoder − q_m

    and restarted from the encoders every ``window_s`` while every joint is healthy (the
    "last trusted state": a fault stops the restarts, so its residual keeps growing). Every
    ``identify_period`` each joint's inputs — r, the encoder's and the model's rates, the
    measured motor torque and its deficit |τ_cmd − τ_motor| (both as fractions of the
    effort limit) — go through the fuzzy rules (:func:`.identify`: triangular/trapezoidal
    memberships, Mamdani min/max, centroid of the output singletons). A fault seen
    ``confirm`` times in a row is latched in ``joint_status`` and ``fault``, with
    ``faulty_joint`` (−1: none); after it the other joints are not judged (the model no
    longer restarts). Only ``reset`` (> 0.5 at an identification) clears the latch and
    restarts the model.

    ``estimated_state`` is what the kernel should control with: the encoders, except that a
    joint with a latched sensor failure reads the model's q_m, q̇_m — after the latch the
    model keeps running on the commanded torque, its other joints set to their encoders
    every step (the arm held "on the remaining joints' model", its safe state for a sensor
    fault). It is direct feedthrough of ``encoder_state`` only.

    A frozen encoder stands still while the model follows the torque the controller keeps
    commanding: residual large, encoder rate zero, model rate not (sensor, the report's
    rule). A limp joint moves (falls) where the model, given the commanded torque, does not,
    and the motor gives no torque (actuator).

    Args:
        controller_plant: the arm's controller plant (``make_robot_plant(station,
            hand_joints=False, payload_frame="tcp")``).
        params: :class:`JointHealthParams`.
    """

    def __init__(self, controller_plant: MultibodyPlant, params: JointHealthParams = None):
        super().__init__()
        self._params = params = params or JointHealthParams()
        params.check("JointHealthMonitor", "params")
        tcp = "tcp" if controller_plant.HasFrameNamed("tcp") else "flange"
        self._robot = robot = RobotModel(controller_plant, float, tcp_frame=tcp)
        n = self._n = robot.nq
        self._limits = np.where(robot.effort_limits > 0, robot.effort_limits, 1.0)
        self._encoder = self.DeclareVectorInputPort(name="encoder_state", size=2 * n)
        self._commanded = self.DeclareVectorInputPort(name="commanded_torque", size=n)
        self._motor = self.DeclareVectorInputPort(name="motor_torque", size=n)
        self._payload = self.DeclareVectorInputPort(name="payload_kg", size=1)
        self._reset = self.DeclareVectorInputPort(name="reset", size=1)
        # The model: [q_m, q̇_m, time since its restart]; the verdicts: [residual, y,
        # consecutive count, status] per joint, then [fault, faulty joint].
        self._external = self.DeclareVectorInputPort(name="external_torque", size=n)
        # [q_m, q̇_m, time since the restart, the load known at the restart (n)]
        self._model = self.DeclareDiscreteState(num_state_variables=3 * n + 1)
        self._verdict = self.DeclareDiscreteState(
            np.concatenate([np.zeros(4 * n), [HEALTHY, -1.0]]))
        for name, size, part in (("residual", n, slice(0, n)),
                                 ("fuzzy_output", n, slice(n, 2 * n)),
                                 ("joint_status", n, slice(3 * n, 4 * n)),
                                 ("fault", 1, slice(4 * n, 4 * n + 1)),
                                 ("faulty_joint", 1, slice(4 * n + 1, 4 * n + 2))):
            self.DeclareVectorOutputPort(
                name=name, size=size, prerequisites_of_calc={self.xd_ticket()},
                calc=lambda context, out, part=part: out.SetFromVector(
                    context.get_discrete_state(self._verdict).value()[part]))
        self.DeclareVectorOutputPort(
            name="estimated_state", size=2 * n, calc=self._calc_estimated_state,
            prerequisites_of_calc={self.xd_ticket(), self._encoder.ticket()})
        self.DeclareInitializationDiscreteUpdateEvent(update=self._restart)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._step_model)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.identify_period,
                                                offset_sec=0.0, update=self._identify)

    def get_input_port_encoder_state(self):
        return self._encoder

    def get_input_port_commanded_torque(self):
        return self._commanded

    def get_input_port_motor_torque(self):
        return self._motor

    def get_input_port_payload_kg(self):
        return self._payload

    def get_input_port_reset(self):
        return self._reset

    def get_input_port_external_torque(self):
        return self._external

    def get_output_port_residual(self):
        return self.GetOutputPort("residual")

    def get_output_port_fuzzy_output(self):
        return self.GetOutputPort("fuzzy_output")

    def get_output_port_joint_status(self):
        return self.GetOutputPort("joint_status")

    def get_output_port_fault(self):
        return self.GetOutputPort("fault")

    def get_output_port_faulty_joint(self):
        return self.GetOutputPort("faulty_joint")

    def get_output_port_estimated_state(self):
        return self.GetOutputPort("estimated_state")

    @property
    def params(self) -> JointHealthParams:
        return self._params

    def _restart(self, context, discrete_state):
        x = self._encoder.Eval(context)
        load = (self._external.Eval(context) if self._external.HasValue(context)
                else np.zeros(self._n))
        discrete_state.get_mutable_vector(self._model).SetFromVector(np.r_[x, 0.0, load])

    def _step_model(self, context, discrete_state):
        n, h, robot = self._n, self._params.period, self._robot
        model = context.get_discrete_state(self._model).value()
        verdict = context.get_discrete_state(self._verdict).value()
        if verdict[4 * n] == ACTUATOR_FAILURE:  # latched: the model's work is done (it
            return                               # would only drift off, open loop)
        # A stuck encoder (a rate of exactly zero) is no trusted state to restart from.
        x = self._encoder.Eval(context)
        trusted = verdict[4 * n] == HEALTHY and not np.any(verdict[n:2 * n] >= 0.5) \
            and np.all(x[n:] != 0.0)
        if trusted and model[2 * n] + 0.5 * h >= self._params.window_s:
            self._restart(context, discrete_state)
            return
        q, v = model[:n], model[n:2 * n]
        if self._payload.HasValue(context):
            robot.set_payload_mass(float(self._payload.Eval(context)[0]))
        robot.set_state(model[:2 * n])  # dynamics only: no TCP pose or Jacobian
        tau = robot.Bt.T @ self._commanded.Eval(context)
        load = model[2 * n + 1:]
        a = np.linalg.solve(robot.mass_matrix(), tau + load - robot.coriolis() - robot.gravity()
                            - robot.joint_damping * v)
        v = v + h * a
        q = q + h * v
        if not (np.all(np.isfinite(q)) and np.all(np.abs(v) < _MAX_RATE)):
            self._restart(context, discrete_state)  # a diverged model restarts, never NaN
            return
        if verdict[4 * n] == SENSOR_FAILURE:  # the model stands in for the failed encoders
            measured = verdict[3 * n:4 * n] != SENSOR_FAILURE
            q[measured], v[measured] = x[:n][measured], x[n:][measured]
        discrete_state.get_mutable_vector(self._model).SetFromVector(
            np.concatenate([q, v, [model[2 * n] + h], load]))

    def _calc_estimated_state(self, context, output):
        n = self._n
        x = self._encoder.Eval(context).copy()
        verdict = context.get_discrete_state(self._verdict).value()
        if verdict[4 * n] == SENSOR_FAILURE:
            model = context.get_discrete_state(self._model).value()
            failed = np.flatnonzero(verdict[3 * n:4 * n] == SENSOR_FAILURE)
            x[failed], x[n + failed] = model[failed], model[n + failed]
        output.SetFromVector(x)

    def _identify(self, context, discrete_state):
        n, p = self._n, self._params
        verdict = context.get_discrete_state(self._verdict).value().copy()
        model = context.get_discrete_state(self._model).value()
        if self._reset.HasValue(context) and self._reset.Eval(context)[0] > 0.5:
            verdict[:] = np.concatenate([np.zeros(4 * n), [HEALTHY, -1.0]])
            discrete_state.get_mutable_vector(self._verdict).SetFromVector(verdict)
            self._restart(context, discrete_state)
            return
        x = self._encoder.Eval(context)
        if verdict[4 * n] != HEALTHY:  # latched: the model no longer restarts, so the other
            verdict[:n] = x[:n] - model[:n]  # joints' verdicts would mean nothing
            discrete_state.get_mutable_vector(self._verdict).SetFromVector(verdict)
            return
        Bt_T = self._robot.Bt.T
        commanded = Bt_T @ self._commanded.Eval(context) / self._limits
        motor = Bt_T @ self._motor.Eval(context) / self._limits
        residual = x[:n] - model[:n]
        for i in range(n):
            y = identify(p.fuzzy, {
                "residual": residual[i], "encoder_rate": x[n + i], "model_rate": model[n + i],
                "motor_torque": motor[i], "torque_deficit": abs(commanded[i] - motor[i])})
            code = fault_code(y)
            count = verdict[2 * n + i] + 1 if code != HEALTHY else 0.0
            verdict[n + i], verdict[2 * n + i] = y, count
            if count >= p.confirm and verdict[3 * n + i] == HEALTHY:
                verdict[3 * n + i] = code
        verdict[:n] = residual
        status = verdict[3 * n:4 * n]
        worst = (ACTUATOR_FAILURE if np.any(status == ACTUATOR_FAILURE) else
                 SENSOR_FAILURE if np.any(status == SENSOR_FAILURE) else HEALTHY)
        verdict[4 * n] = worst
        verdict[4 * n + 1] = float(np.flatnonzero(status == worst)[0]) if worst else -1.0
        discrete_state.get_mutable_vector(self._verdict).SetFromVector(verdict)
