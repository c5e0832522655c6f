"""The link from the HMI to the planner with packet loss (``hmi_loss``)."""

from pydrake.systems.framework import LeafSystem

from ..noise import draws_at

__all__ = ["HmiLinkFaults"]


class HmiLinkFaults(LeafSystem):
    """The link from the HMI to the planner, with packet loss.

    .. pydrake_system::

        name: HmiLinkFaults
        input_ports:
        - velocity
        - trigger
        output_ports:
        - velocity
        - trigger
        - stale
        - link_stats

    Every ``period`` the HMI sends one packet (its velocity and trigger). While an
    ``hmi_loss`` is active each is lost with probability ``value`` (default 1: all), a
    draw keyed by (seed, packet number): the same diagram simulated twice loses the same
    packets. The planner gets the last packet that came through while it is
    at most ``timeout_s`` old, and after that zero velocity, no trigger and ``stale`` 1
    (the receiver's rule: a stale link stops the arm). ``link_stats``: [packets lost,
    periods stale].
    """

    def __init__(self, faults: list, dims: int, period: float, seed: int = 0):
        super().__init__()
        self._faults = [f for f in faults if f.kind == "hmi_loss"]
        self._timeout = min(f.timeout_s for f in self._faults) if self._faults else 0.25
        self._dims, self._seed, self._period = dims, int(seed), float(period)
        self._velocity = self.DeclareVectorInputPort(name="velocity", size=dims)
        self._trigger = self.DeclareVectorInputPort(name="trigger", size=1)
        # [last velocity (dims), last trigger, time of the last packet, stale now,
        #  packets lost, periods stale]
        self._x = self.DeclareDiscreteState(num_state_variables=dims + 5)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._receive)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._receive)
        d = dims
        for name, size, calc in (("velocity", d, lambda x: x[:d] * (1.0 - x[d + 2])),
                                 ("trigger", 1, lambda x: x[d:d + 1] * (1.0 - x[d + 2])),
                                 ("stale", 1, lambda x: x[d + 2:d + 3]),
                                 ("link_stats", 2, lambda x: x[d + 3:d + 5])):
            self.DeclareVectorOutputPort(
                name=name, size=size, prerequisites_of_calc={self.xd_ticket()},
                calc=lambda context, out, calc=calc: out.SetFromVector(
                    calc(context.get_discrete_state(self._x).value())))

    def get_input_port_velocity(self):
        return self._velocity

    def get_input_port_trigger(self):
        return self._trigger

    def get_output_port_velocity(self):
        return self.GetOutputPort("velocity")

    def get_output_port_trigger(self):
        return self.GetOutputPort("trigger")

    def get_output_port_stale(self):
        return self.GetOutputPort("stale")

    def get_output_port_link_stats(self):
        return self.GetOutputPort("link_stats")

    def _receive(self, context, discrete_state):
        d, t = self._dims, context.get_time()
        x = context.get_discrete_state(self._x).value().copy()
        packet = int(round(t / self._period))
        if any(f.active(t) and draws_at(self._seed, packet).random()
               < (1.0 if f.value is None else f.value) for f in self._faults):
            x[d + 3] += 1
        else:
            x[:d], x[d], x[d + 1] = self._velocity.Eval(context), \
                self._trigger.Eval(context)[0], t
        x[d + 2] = 1.0 if t - x[d + 1] > self._timeout else 0.0
        x[d + 4] += x[d + 2]
        discrete_state.get_mutable_vector(self._x).SetFromVector(x)
