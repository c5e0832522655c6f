"""The arm's motors with faults (``actuator_limp``, ``torque_loss``)."""

from pydrake.systems.framework import LeafSystem

from .fault_config import ACTUATOR_KINDS, FaultsParameter

__all__ = ["ActuatorFaults"]


class ActuatorFaults(FaultsParameter, LeafSystem):
    """The arm's motors with faults: the commanded torque in, what the joints get out.

    .. pydrake_system::

        name: ActuatorFaults
        input_ports:
        - commanded
        output_ports:
        - applied

    While an ``actuator_limp`` is active its joint gets no torque; a ``torque_loss`` scales
    it by 1 − value (actuation order = the arm's joint order).
    """

    KINDS = ACTUATOR_KINDS

    def __init__(self, faults: list, n_joints: int):
        LeafSystem.__init__(self)
        self._declare_faults(faults)
        self._commanded = self.DeclareVectorInputPort(name="commanded", size=n_joints)
        self.DeclareVectorOutputPort(name="applied", size=n_joints, calc=self._calc)

    def get_input_port_commanded(self):
        return self._commanded

    def get_output_port_applied(self):
        return self.GetOutputPort("applied")

    def _calc(self, context, output):
        t, u = context.get_time(), self._commanded.Eval(context).copy()
        for f in self.faults(context):
            if f.active(t):
                u[f.joint] *= 0.0 if f.kind == "actuator_limp" else 1.0 - f.value
        output.SetFromVector(u)
