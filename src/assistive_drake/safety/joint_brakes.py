"""The arm's holding brakes: engaged after a latched fault whose safe state is ``brake``,
released only by a reset (a category 1 stop: decelerate under control, then brake)."""

import numpy as np
from pydrake.systems.framework import LeafSystem

from .fuzzy_fault_identifier import ACTUATOR_FAILURE, SENSOR_FAILURE

__all__ = ["JointBrakes", "SAFE_STATES", "lock_joints"]

SAFE_STATES = {"sensor": ("brake", "hold"), "actuator": ("brake", "float")}
"""The safe states each verdict may get: ``brake`` (the holding brakes of every joint after
``engage_delay_s``), ``hold`` (the kernel holds the pose on the monitor's model of the failed
joint), ``float`` (gravity compensation with a soft joint hold, :class:`.SafeStateTorque`)."""


class JointBrakes(LeafSystem):
    """When the latched ``fault``'s safe state is ``brake``: every joint's brake engages
    ``engage_delay_s`` after the latch; ``reset`` (> 0.5) releases them.

    .. pydrake_system::

        name: JointBrakes
        input_ports:
        - fault
        - reset (optional)
        - state (optional)
        output_ports:
        - brake

    ``brake`` is 1 per braked joint. A brake is no torque: it locks the joint in the plant
    (``Joint.Lock`` on the plant's context, :func:`lock_joints`, which the station calls
    after every step), so the joint stands still whatever the motors or gravity do — what
    gravity compensation cannot promise once a shoulder's motor is gone or the model that
    stands in for a frozen encoder drifts. During the delay the arm decelerates under the
    verdict's other safe state (the kernel holding its pose, or the gravity-compensated
    float).

    ``state`` (the plant's true arm state) guards the lock: a joint still moving two steps
    after its brake engaged means nobody locked it (a plain ``Simulator`` instead of
    :meth:`~assistive_drake.parts.BuiltDiagram.make_simulator`), and the update raises
    rather than simulate brakes that do not hold.

    Args:
        n_joints: the arm's joints.
        safe_states: verdict (``sensor``, ``actuator``) → safe state (:data:`SAFE_STATES`).
        engage_delay_s: from the latch to the brakes, s.
        period: the update period, s (the plant's step).
    """

    def __init__(self, n_joints: int, safe_states: dict, engage_delay_s: float,
                 period: float):
        super().__init__()
        self._n, self._delay = n_joints, float(engage_delay_s)
        self._braked_codes = {code for name, code in (("sensor", SENSOR_FAILURE),
                                                      ("actuator", ACTUATOR_FAILURE))
                              if safe_states.get(name) == "brake"}
        self._fault = self.DeclareVectorInputPort(name="fault", size=1)
        self._reset = self.DeclareVectorInputPort(name="reset", size=1)
        self._state = self.DeclareVectorInputPort(name="state", size=2 * n_joints)
        self._period = period
        # [time of the latch (-1: none), engaged, time engaged (-1: not)]
        self._x = self.DeclareDiscreteState(vector=np.array([-1.0, 0.0, -1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._update)
        self.DeclareVectorOutputPort(
            name="brake", size=n_joints, prerequisites_of_calc={self.xd_ticket()},
            calc=lambda context, out: out.SetFromVector(
                np.full(self._n, context.get_discrete_state(self._x).value()[1])))

    def get_input_port_fault(self):
        return self._fault

    def get_input_port_reset(self):
        return self._reset

    def get_input_port_state(self):
        return self._state

    def get_output_port_brake(self):
        return self.GetOutputPort("brake")

    def _update(self, context, discrete_state):
        x = context.get_discrete_state(self._x).value().copy()
        t = context.get_time()
        if self._reset.HasValue(context) and self._reset.Eval(context)[0] > 0.5:
            x[:] = [-1.0, 0.0, -1.0]
        elif int(self._fault.Eval(context)[0]) in self._braked_codes:
            if x[0] < 0:
                x[0] = t
            if t - x[0] >= self._delay - 1e-9 and x[1] < 0.5:
                x[1], x[2] = 1.0, t
        if x[1] > 0.5 and t - x[2] > 1.5 * self._period and self._state.HasValue(context):
            v = self._state.Eval(context)[self._n:]
            if np.any(np.abs(v) > 1e-9):
                raise RuntimeError(
                    f"JointBrakes: the brakes engaged at {x[2]:.3f} s but the arm's joints "
                    f"still move at {t:.3f} s: nothing locks them — simulate with "
                    f"BuiltDiagram.make_simulator (it runs the station's step hooks)")
        discrete_state.get_mutable_vector(self._x).SetFromVector(x)


def lock_joints(joints, plant_context, engaged) -> None:
    """Locks each joint whose ``engaged`` is > 0.5 and unlocks the others, in the plant's
    context (only those whose state changes)."""
    for joint, on in zip(joints, engaged):
        if (on > 0.5) != joint.is_locked(plant_context):
            (joint.Lock if on > 0.5 else joint.Unlock)(plant_context)
