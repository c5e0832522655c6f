"""Joint health monitor: a model-based estimate of each joint's motion, its residual to the
encoder, and fuzzy identification of sensor and actuator failures (Vanderbilt report §4)."""

# No `from __future__ import annotations`: the typed loader reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from ..control.robot_model import RobotModel
from ..validation import ScenarioError, check_choice, check_number
from .joint_brakes import SAFE_STATES
from .fuzzy_fault_identifier import (ACTUATOR_FAILURE, HEALTHY, SENSOR_FAILURE,
                                     FuzzyFaultParams, verdict as fuzzy_verdict)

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
    jump_rad: float = 0.005
    """A residual that changes by more than this in one step is a failed encoder at once:
    no joint moves so far from its model in 1 ms (the arm's fastest joint turns 2.4 mrad per
    ms at its velocity limit; a push changes the residual by ½·a·h², µrad). A frozen or
    offset reading that jumps is kept from the kernel from that very step. Smaller steps
    (an offset below 5 mrad, 0.3°) are not identified."""
    fuzzy: FuzzyFaultParams = dataclasses.field(default_factory=FuzzyFaultParams)
    safe_states: typing.Dict[str, str] = dataclasses.field(
        default_factory=lambda: {"sensor": "brake", "actuator": "brake"})
    """The safe state of each verdict (:data:`.SAFE_STATES`): ``brake`` locks every joint
    ``engage_delay_s`` after the latch (:class:`.JointBrakes`); ``hold`` (sensor) keeps the
    kernel holding on the model; ``float`` (actuator) keeps the gravity-compensated float.
    Brakes by default: a hold on a model of a frozen joint drifts (a frozen wrist's model
    carried the TCP 22 cm from where the kernel believed it was) and gravity compensation
    cannot hold a joint whose motor is gone (a limp shoulder dropped the bottle 24 cm)."""
    engage_delay_s: float = 0.05
    """From the latched verdict to the brakes, s: the controlled deceleration of a category
    1 stop (IEC 60204-1) before the spring-applied brakes hold. Our choice, not a paper's:
    long enough for the kernel to stop a moving arm from its 0.25 m/s limit, short against
    the 0.2–0.3 m a limp shoulder falls in 0.3 s."""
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
        check_number(where, f"{key}.jump_rad", self.jump_rad, low=0.0, low_open=True)
        check_number(where, f"{key}.engage_delay_s", self.engage_delay_s, low=0.0)
        for verdict, state in self.safe_states.items():
            if verdict not in SAFE_STATES:
                raise ScenarioError(f"{where}: {key}.safe_states.{verdict}: expected one of "
                                    f"{', '.join(SAFE_STATES)}")
            check_choice(where, f"{key}.safe_states.{verdict}", state, SAFE_STATES[verdict])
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
        - latched_at
        - estimated_state

    The model is the arm's controller plant, integrated every ``period`` h from the torque
    the controller commanded and the load known at its last restart, τ_L (the kernel's
    ``external_torque`` estimate then: a held bottle's offset, a contact; semi-implicit
    Euler; B the joint damping)::

        q̈_m = M(q_m)⁻¹ (τ_cmd + τ_L − C(q_m, q̇_m) q̇_m − g(q_m) − B q̇_m)
        q̇_m ← q̇_m + h q̈_m,   q_m ← q_m + h q̇_m,   r = q_encoder − q_m

    and restarted from the encoders every ``window_s`` while every joint is healthy and
    every motor gave the torque it was commanded (the "last trusted state": a fault stops
    the restarts, so its residual keeps growing). Beside it runs the same model driven by
    the *measured* torque, kept as its offset δ (δ̈ = M⁻¹(τ_motor − τ_cmd − B δ̇)), so
    r_meas = r − δ. Every ``identify_period`` each joint's inputs — r, the encoder's and the
    model's rates, the measured motor torque and its deficit |τ_cmd − τ_motor| (the command
    of the step the measurement covers; both as fractions of the effort limit), and
    ``explained`` = |r| − |r_meas| (which torque explains the motion) — go through the fuzzy
    rules (:func:`.verdict`: trapezoidal memberships, Mamdani min/max; the strongest output
    is the verdict, the centroid of the singletons the ``fuzzy_output``). The first code of
    a joint's run of non-healthy identifications, seen ``confirm`` times in a row, is
    latched in ``joint_status`` and ``fault``, with ``faulty_joint`` (−1: none) and
    ``latched_at``. When several joints confirm together the one that explains the others
    is latched: a jumped reading, then a sensor failure (the kernel drives every joint hard
    on a wrong reading, and their motors then look weak), then the one flagged longest.
    After it the other joints are not judged (the model no longer restarts). Only ``reset``
    (> 0.5 at an identification) clears the latch and restarts the model.

    Every step, a reading whose step disagrees with the rate read with it, |q_k − q_k−1 −
    h q̇_k| > ``jump_rad`` (a frozen value, an offset), marks its joint failed at once: the
    kernel never controls with it, and the next identification latches a sensor failure.

    ``estimated_state`` is what the kernel should control with: the encoders, except that a
    joint with a jumped reading or a latched sensor failure reads the model's q_m, q̇_m —
    after the latch the model keeps running on the commanded torque, its other joints set to
    their encoders every step (the arm held "on the remaining joints' model"). It is direct
    feedthrough of ``encoder_state`` only.

    A frozen encoder stands still while the model follows the torque the controller keeps
    commanding: residual large, encoder rate zero, model rate not (sensor, the report's
    rule). A limp or weak motor gives less than commanded and the measured torque explains
    the joint's motion (actuator); a biased torque sensor reads other than commanded while
    the commanded torque explains it (sensor). A push moves the joint away from both models
    while the motor gives what it was commanded (healthy).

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
        # [q_m, q̇_m, time since the restart, the load known at the restart, the command
        #  in flight, the measured-torque model's offset δ and its rate, the last residual,
        #  the joints whose reading jumped] (see _slices)
        # Before the first step the model is not a model (t = -1): other systems'
        # initialization may read estimated_state before this one's has run.
        self._model = self.DeclareDiscreteState(
            vector=np.r_[np.zeros(2 * n), -1.0, np.zeros(6 * n)])
        limit = params.fuzzy.memberships.get("torque_deficit", {}).get("L")
        self._deficit_limit = limit[0] if limit else np.inf
        # [residual, y, consecutive count, status] per joint, then [fault, faulty joint,
        #  time it latched (-1: none)], then per joint the code that began its streak
        self._verdict = self.DeclareDiscreteState(vector=self._healthy_verdict())
        for name, size, part in (("residual", n, slice(0, n)),
                                 ("fuzzy_output", n, slice(n, 2 * n)),
                                 ("joint_status", n, slice(3 * n, 4 * n)),
                                 ("fault", 1, slice(4 * n, 4 * n + 1)),
                                 ("faulty_joint", 1, slice(4 * n + 1, 4 * n + 2)),
                                 ("latched_at", 1, slice(4 * n + 2, 4 * n + 3))):
            self.DeclareVectorOutputPort(
                name=name, size=size, prerequisites_of_calc={self.xd_ticket()},
                calc=lambda context, out, part=part: out.SetFromVector(
                    context.get_discrete_state(self._verdict).value()[part]))
        self.DeclareVectorOutputPort(
            name="estimated_state", size=2 * n, calc=self._calc_estimated_state,
            prerequisites_of_calc={self.xd_ticket(), self._encoder.ticket()})
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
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

    def get_output_port_latched_at(self):
        return self.GetOutputPort("latched_at")

    def get_output_port_estimated_state(self):
        return self.GetOutputPort("estimated_state")

    @property
    def params(self) -> JointHealthParams:
        return self._params

    def _slices(self):
        n = self._n
        return {"q": slice(0, n), "v": slice(n, 2 * n), "t": 2 * n,
                "load": slice(2 * n + 1, 3 * n + 1), "cmd": slice(3 * n + 1, 4 * n + 1),
                "d": slice(4 * n + 1, 5 * n + 1), "dv": slice(5 * n + 1, 6 * n + 1),
                "qe": slice(6 * n + 1, 7 * n + 1), "jumped": slice(7 * n + 1, 8 * n + 1)}

    def _restart(self, context, discrete_state):
        """The model from the encoders; the command in flight and the jump flags kept."""
        M = self._slices()
        x = self._encoder.Eval(context)
        model = discrete_state.get_mutable_vector(self._model).value().copy()
        load = (self._external.Eval(context) if self._external.HasValue(context)
                else np.zeros(self._n))
        model[:2 * self._n], model[M["t"]], model[M["load"]] = x, 0.0, load
        model[M["d"]] = model[M["dv"]] = 0.0
        model[M["qe"]] = x[:self._n]
        discrete_state.get_mutable_vector(self._model).SetFromVector(model)

    def _initialize(self, context, discrete_state):
        model = np.r_[np.zeros(2 * self._n), -1.0, np.zeros(6 * self._n)]
        discrete_state.get_mutable_vector(self._model).SetFromVector(model)
        self._restart(context, discrete_state)
        # A plant whose outputs are sampled has not sampled them yet (its own
        # initialization), nor can the kernel command before its own: the first step
        # restarts the model again and takes the command in flight.
        discrete_state.get_mutable_vector(self._model).SetAtIndex(self._slices()["t"], -1.0)

    def _jumps(self, x, model) -> np.ndarray:
        """Per joint: the reading's step since the last one disagrees with the rate read
        with it, |q_k − q_k−1 − h q̇_k| > ``jump_rad`` (the plant integrates q_k = q_k−1 +
        h q̇_k, so a healthy encoder's disagree by nothing, however fast the joint)."""
        n, M = self._n, self._slices()
        if model[M["t"]] < 0:
            return np.zeros(n, dtype=bool)
        step = x[:n] - model[M["qe"]] - self._params.period * x[n:]
        return np.abs(step) > self._params.jump_rad

    def _deficit(self, context, cmd_prev):
        """|τ_cmd − τ_measured| per joint, as a fraction of its effort limit: the command of
        the step the measured torque covers."""
        return np.abs(cmd_prev - self._robot.Bt.T @ self._motor.Eval(context)) / self._limits

    def _step_model(self, context, discrete_state):
        n, h, robot, M = self._n, self._params.period, self._robot, self._slices()
        model = context.get_discrete_state(self._model).value().copy()
        verdict = context.get_discrete_state(self._verdict).value()
        commanded = robot.Bt.T @ self._commanded.Eval(context)
        if verdict[4 * n] == ACTUATOR_FAILURE:  # latched: the model's work is done (it
            return                               # would only drift off, open loop)
        x = self._encoder.Eval(context)
        jumped = (model[M["jumped"]] > 0.5) | self._jumps(x, model)
        deficit = self._deficit(context, model[M["cmd"]])
        # A stuck encoder (a rate of exactly zero), a jump, or a torque that differs from
        # its command is no trusted state to restart from.
        trusted = verdict[4 * n] == HEALTHY and not np.any(verdict[n:2 * n] >= 0.5) \
            and np.all(x[n:] != 0.0) and not jumped.any() \
            and not np.any(deficit >= self._deficit_limit)
        if model[M["t"]] < 0 or (trusted and model[M["t"]] + 0.5 * h >= self._params.window_s):
            model[M["cmd"]] = commanded
            discrete_state.get_mutable_vector(self._model).SetFromVector(model)
            self._restart(context, discrete_state)
            return
        q, v = model[M["q"]], model[M["v"]]
        if self._payload.HasValue(context):
            robot.set_payload_mass(float(self._payload.Eval(context)[0]))
        robot.set_state(model[:2 * n])  # dynamics only: no TCP pose or Jacobian
        mass = robot.mass_matrix()
        a = np.linalg.solve(mass, commanded + model[M["load"]] - robot.coriolis()
                            - robot.gravity() - robot.joint_damping * v)
        # The same model driven by the measured torque, as its offset δ from this one
        # (linear in the torque difference: the same mass matrix, the damping of the offset
        # rate — a lightly loaded wrist's damping sets its speed within milliseconds).
        measured = robot.Bt.T @ self._motor.Eval(context)
        dv = model[M["dv"]] + h * np.linalg.solve(
            mass, measured - model[M["cmd"]] - robot.joint_damping * model[M["dv"]])
        v = v + h * a
        q = q + h * v
        if not (np.all(np.isfinite(q)) and np.all(np.abs(v) < _MAX_RATE)):
            self._restart(context, discrete_state)  # a diverged model restarts, never NaN
            return
        if verdict[4 * n] == SENSOR_FAILURE:  # the model stands in for the failed encoders
            measured_joints = verdict[3 * n:4 * n] != SENSOR_FAILURE
            q[measured_joints] = x[:n][measured_joints]
            v[measured_joints] = x[n:][measured_joints]
        model[M["q"]], model[M["v"]], model[M["t"]] = q, v, model[M["t"]] + h
        model[M["cmd"]], model[M["dv"]] = commanded, dv
        model[M["d"]] += h * dv
        model[M["qe"]], model[M["jumped"]] = x[:n], jumped.astype(float)
        discrete_state.get_mutable_vector(self._model).SetFromVector(model)

    def _calc_estimated_state(self, context, output):
        n, M = self._n, self._slices()
        x = self._encoder.Eval(context).copy()
        verdict = context.get_discrete_state(self._verdict).value()
        model = context.get_discrete_state(self._model).value()
        # A reading that jumped (now or since the last reset) never reaches the kernel.
        failed = (model[M["jumped"]] > 0.5) | self._jumps(x, model)
        if verdict[4 * n] == SENSOR_FAILURE:
            failed |= verdict[3 * n:4 * n] == SENSOR_FAILURE
        elif verdict[4 * n] == ACTUATOR_FAILURE:
            failed[:] = False
        idx = np.flatnonzero(failed)
        x[idx], x[n + idx] = model[idx], model[n + idx]
        output.SetFromVector(x)

    def _healthy_verdict(self) -> np.ndarray:
        n = self._n
        return np.concatenate([np.zeros(4 * n), [HEALTHY, -1.0, -1.0], np.zeros(n)])

    def _identify(self, context, discrete_state):
        n, p, M = self._n, self._params, self._slices()
        verdict = context.get_discrete_state(self._verdict).value().copy()
        model = context.get_discrete_state(self._model).value()
        if self._reset.HasValue(context) and self._reset.Eval(context)[0] > 0.5:
            verdict[:] = self._healthy_verdict()
            discrete_state.get_mutable_vector(self._verdict).SetFromVector(verdict)
            reset = discrete_state.get_mutable_vector(self._model).value().copy()
            reset[M["jumped"]] = 0.0
            discrete_state.get_mutable_vector(self._model).SetFromVector(reset)
            self._restart(context, discrete_state)
            return
        x = self._encoder.Eval(context)
        if verdict[4 * n] != HEALTHY:  # latched: the model no longer restarts, so the other
            verdict[:n] = x[:n] - model[:n]  # joints' verdicts would mean nothing
            discrete_state.get_mutable_vector(self._verdict).SetFromVector(verdict)
            return
        Bt_T = self._robot.Bt.T
        motor = Bt_T @ self._motor.Eval(context) / self._limits
        deficit = self._deficit(context, model[M["cmd"]])
        residual = x[:n] - model[:n]
        explained = np.abs(residual) - np.abs(residual - model[M["d"]])
        jumped = model[M["jumped"]] > 0.5
        confirmed = []
        for i in range(n):
            y, code = fuzzy_verdict(p.fuzzy, {
                "residual": residual[i], "encoder_rate": x[n + i], "model_rate": model[n + i],
                "motor_torque": motor[i], "torque_deficit": deficit[i],
                "explained": explained[i]})
            code = SENSOR_FAILURE if jumped[i] else code
            count = verdict[2 * n + i] + 1 if code != HEALTHY else 0.0
            verdict[n + i], verdict[2 * n + i] = y, count
            # A streak's first code is its verdict: the onset is the cleanest evidence —
            # afterwards the kernel's reaction to the fault (the torques it piles on, the
            # other joints it drives) colours the inputs (measured: a limp wrist roll read
            # actuator at onset, then, 20 ms into the kernel's reaction, sensor).
            first = 4 * n + 3 + i
            if count == 1:
                verdict[first] = code
            if jumped[i]:
                verdict[first] = SENSOR_FAILURE
            if jumped[i] or count >= p.confirm:
                confirmed.append((i, int(verdict[first])))
        verdict[:n] = residual
        if confirmed:
            # The fault that explains the others: a reading that jumped, then a failed
            # sensor (the kernel drives the other joints hard on a wrong reading, and their
            # motors then look weak — a lost motor never makes a reading jump or stick),
            # then the joint flagged longest.
            i, code = min(confirmed, key=lambda c: (not jumped[c[0]], c[1] != SENSOR_FAILURE,
                                                    -verdict[2 * n + c[0]], c[0]))
            verdict[3 * n + i] = code
            verdict[4 * n], verdict[4 * n + 1] = code, float(i)
            verdict[4 * n + 2] = context.get_time()
        discrete_state.get_mutable_vector(self._verdict).SetFromVector(verdict)
