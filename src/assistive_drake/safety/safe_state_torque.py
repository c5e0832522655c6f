"""The arm's torque in its safe state: the kernel's until an actuator fails, then gravity
compensation with a soft joint hold (the arm goes limp, held up against gravity)."""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem

from ..control.robot_model import RobotModel
from .fuzzy_fault_identifier import ACTUATOR_FAILURE

__all__ = ["SafeStateTorque"]


class SafeStateTorque(LeafSystem):
    """Passes the kernel's torque; after an actuator failure, gravity compensation with a
    soft joint hold.

    .. pydrake_system::

        name: SafeStateTorque
        input_ports:
        - kernel_actuation
        - estimated_state
        - fault
        - faulty_joint
        - payload_kg (optional)
        output_ports:
        - actuation

    While ``fault`` (the health monitor's latched verdict) is not an actuator failure (4)
    the output is ``kernel_actuation``. With one it is::

        τ = g(q̄) + K (q_f − q) − D q̇,     u = Bᵀ τ,     q̄ = q with q̄_j = q_f,j

    g the gravity torque of the controller plant with the payload, q_f the posture of the
    last step before the fault (state, sampled every ``period``), j the failed joint, K a
    soft stiffness and D the joint damping. g is evaluated with the failed joint at its
    posture, not where it swings: compensating gravity on every joint but one at the true q
    is not a potential field (∂²V/∂q_j∂q_i ≠ 0), and it pumps energy into the limp joint's
    swing (measured: a limp elbow holding the bottle, its swing growing 15 % per period);
    with q̄ the arm is a damped potential system and the swing decays. K only keeps what g
    misses (the held bottle's offset from the TCP's payload point: ~0.02 N·m on the wrist, a
    1 °/s drift with damping alone) from turning the arm away: 1 N·m/rad on the last joint,
    20 on the shoulder, so a person pushing 10 N half a metre out moves the shoulder 0.25
    rad. No joint is driven against the broken one any more (the Cartesian impedance would
    bend the others to make up for it): the arm floats where it is, damped, and a person can
    push it away; the limp joint itself moves as gravity and the plant let it. A sensor
    failure keeps the kernel (it holds on the monitor's estimate). A switch, not a law: it
    has no AutoDiffXd form (the kernel and the hold law each have theirs).

    Args:
        controller_plant: the arm's controller plant (``payload_frame="tcp"``).
        stiffness, damping: K (N·m/rad), D (N·m·s/rad) per joint (explicit at 1 ms: keep
            D·h/M_ii < 0.5).
        period: the posture's sampling period, s (the plant's step).
    """

    def __init__(self, controller_plant: MultibodyPlant, stiffness, damping, period: float):
        super().__init__()
        tcp = "tcp" if controller_plant.HasFrameNamed("tcp") else "flange"
        self._robot = robot = RobotModel(controller_plant, float, tcp_frame=tcp)
        n = robot.nq
        self._stiffness, self._damping = (np.asarray(x, float) for x in (stiffness, damping))
        for name, x in (("stiffness", self._stiffness), ("damping", self._damping)):
            if x.shape != (n,):
                raise ValueError(f"SafeStateTorque: {name} must be {n} numbers (one per "
                                 f"joint), got {len(x)}")
        self._kernel = self.DeclareVectorInputPort(name="kernel_actuation", size=n)
        self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
        self._fault = self.DeclareVectorInputPort(name="fault", size=1)
        self._joint = self.DeclareVectorInputPort(name="faulty_joint", size=1)
        self._payload = self.DeclareVectorInputPort(name="payload_kg", size=1)
        self._posture = self.DeclareDiscreteState(num_state_variables=n)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._sample)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._sample)
        self.DeclareVectorOutputPort(name="actuation", size=n, calc=self._calc)

    def get_input_port_kernel_actuation(self):
        return self._kernel

    def get_input_port_estimated_state(self):
        return self._state

    def get_input_port_fault(self):
        return self._fault

    def get_input_port_faulty_joint(self):
        return self._joint

    def get_input_port_payload_kg(self):
        return self._payload

    def get_output_port_actuation(self):
        return self.GetOutputPort("actuation")

    def _sample(self, context, discrete_state):
        if self._fault.Eval(context)[0] != ACTUATOR_FAILURE:
            discrete_state.get_mutable_vector(self._posture).SetFromVector(
                self._state.Eval(context)[:self._robot.nq])

    def _calc(self, context, output):
        if self._fault.Eval(context)[0] != ACTUATOR_FAILURE:
            output.SetFromVector(self._kernel.Eval(context))
            return
        robot, x = self._robot, self._state.Eval(context)
        if self._payload.HasValue(context):
            robot.set_payload_mass(float(self._payload.Eval(context)[0]))
        n = robot.nq
        q_f = context.get_discrete_state(self._posture).value()
        q_bar = x[:n].copy()
        j = int(self._joint.Eval(context)[0])
        if 0 <= j < n:
            q_bar[j] = q_f[j]
        robot.set_state(np.concatenate([q_bar, x[n:]]))
        output.SetFromVector(robot.Bt @ (robot.gravity() + self._stiffness * (q_f - x[:n])
                                         - self._damping * x[n:]))
