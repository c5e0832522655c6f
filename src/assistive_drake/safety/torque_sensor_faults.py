"""The arm's joint-torque sensors with faults (``torque_bias``)."""

from pydrake.systems.framework import LeafSystem

from .fault_config import FaultsParameter

__all__ = ["TorqueSensorFaults"]


class TorqueSensorFaults(FaultsParameter, LeafSystem):
    """The arm's joint-torque sensors with faults: the applied torque in, the reading out.

    .. pydrake_system::

        name: TorqueSensorFaults
        input_ports:
        - applied
        output_ports:
        - measured

    While a ``torque_bias`` is active its joint reads ``value`` N·m more (actuation order).
    """

    KINDS = ("torque_bias",)

    def __init__(self, faults: list, n_joints: int):
        LeafSystem.__init__(self)
        self._declare_faults(faults)
        self._applied = self.DeclareVectorInputPort(name="applied", size=n_joints)
        self.DeclareVectorOutputPort(name="measured", size=n_joints, calc=self._calc)

    def get_input_port_applied(self):
        return self._applied

    def get_output_port_measured(self):
        return self.GetOutputPort("measured")

    def _calc(self, context, output):
        t, u = context.get_time(), self._applied.Eval(context).copy()
        for f in self.faults(context):
            if f.active(t):
                u[f.joint] += f.value
        output.SetFromVector(u)
