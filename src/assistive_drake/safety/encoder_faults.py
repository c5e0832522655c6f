"""The arm's encoders with faults (``encoder_freeze``, ``encoder_offset``)."""

from pydrake.systems.framework import LeafSystem

from .fault_config import ENCODER_KINDS, FaultsParameter

__all__ = ["EncoderFaults"]


class EncoderFaults(FaultsParameter, LeafSystem):
    """The arm's encoders with faults: the true state in, what the controller reads out.

    .. pydrake_system::

        name: EncoderFaults
        input_ports:
        - state
        output_ports:
        - encoder_state

    While an ``encoder_freeze`` is active its joint reads its frozen value and a zero rate;
    an ``encoder_offset`` adds its value. The frozen value is the fault's ``value`` or the
    reading of the last step before ``at`` (kept in the state, updated every ``period``).
    """

    KINDS = ENCODER_KINDS

    def __init__(self, faults: list, n_joints: int, period: float):
        LeafSystem.__init__(self)
        self._count = len(self._declare_faults(faults))
        self._n = n_joints
        self._state = self.DeclareVectorInputPort(name="state", size=2 * n_joints)
        self._held = self.DeclareDiscreteState(num_state_variables=max(1, self._count))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._hold)
        self.DeclareVectorOutputPort(name="encoder_state", size=2 * n_joints, calc=self._calc)

    def get_input_port_state(self):
        return self._state

    def get_output_port_encoder_state(self):
        return self.GetOutputPort("encoder_state")

    def _check_count(self, faults: list) -> None:
        if len(faults) != self._count:
            raise ValueError(f"EncoderFaults: built for {self._count} encoder faults, got "
                             f"{len(faults)}")

    def _hold(self, context, discrete_state):
        t, x = context.get_time(), self._state.Eval(context)
        held = context.get_discrete_state(self._held).value().copy()
        for i, f in enumerate(self.faults(context)):
            if t < f.at:
                held[i] = x[f.joint]
        discrete_state.get_mutable_vector(self._held).SetFromVector(held)

    def _calc(self, context, output):
        t, x = context.get_time(), self._state.Eval(context).copy()
        held = context.get_discrete_state(self._held).value()
        for i, f in enumerate(self.faults(context)):
            if not f.active(t):
                continue
            if f.kind == "encoder_freeze":
                x[f.joint] = held[i] if f.value is None else f.value
                x[self._n + f.joint] = 0.0
            else:
                x[f.joint] += f.value
        output.SetFromVector(x)
