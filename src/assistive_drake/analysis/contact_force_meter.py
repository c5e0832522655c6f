"""Measures the contact force between two groups of model instances (robot and table)."""

import numpy as np
from pydrake.multibody.plant import ContactResults, MultibodyPlant
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

__all__ = ["ContactForceMeter"]


class ContactForceMeter(LeafSystem):
    """The magnitude of the total contact force that group B exerts on group A.

    .. pydrake_system::

        name: ContactForceMeter
        input_ports:
        - contact_results
        output_ports:
        - force
        - peak_force

    Sums the point-pair and hydroelastic contact forces of every contact between a body of
    group A and a body of group B (lists of model instances; ``contact_results`` of the
    plant), ``force`` = ‖Σ f‖ in newtons, sampled every ``period`` (default 1 ms, in the same
    update pass as the plant, so reading the contact results costs nothing extra), and the
    largest value so far, ``peak_force``. A measuring instrument for metrics and tests, not a
    sensor of the robot.
    """

    def __init__(self, plant: MultibodyPlant, scene_graph, instances_a, instances_b,
                 period: float = 0.001):
        super().__init__()
        self._bodies_a = {int(i) for m in instances_a for i in plant.GetBodyIndices(m)}
        self._bodies_b = {int(i) for m in instances_b for i in plant.GetBodyIndices(m)}
        self._plant = plant
        self._inspector = scene_graph.model_inspector()
        self._results = self.DeclareAbstractInputPort(
            name="contact_results", model_value=AbstractValue.Make(ContactResults()))
        self._index = self.DeclareDiscreteState(num_state_variables=2)  # [force, peak force]
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._update)
        self._force = self.DeclareVectorOutputPort(
            name="force", size=1, prerequisites_of_calc={self.xd_ticket()},
            calc=lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._index).value()[:1]))
        self._peak = self.DeclareVectorOutputPort(
            name="peak_force", size=1, prerequisites_of_calc={self.xd_ticket()},
            calc=lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._index).value()[1:]))

    def get_input_port_contact_results(self):
        return self._results

    def get_output_port_force(self):
        return self._force

    def get_output_port_peak_force(self):
        return self._peak

    def _update(self, context, discrete_state):
        force = self._measure(context)
        peak = max(force, context.get_discrete_state(self._index).value()[1])
        discrete_state.get_mutable_vector(self._index).SetFromVector([force, peak])

    def _sign(self, body_a: int, body_b: int) -> float:
        """+1 if the pair is (A, B), -1 if (B, A), 0 otherwise."""
        if body_a in self._bodies_a and body_b in self._bodies_b:
            return 1.0
        if body_a in self._bodies_b and body_b in self._bodies_a:
            return -1.0
        return 0.0

    def _measure(self, context) -> float:
        results = self._results.Eval(context)
        total = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            # contact_force() is the force on body B of the pair.
            total -= self._sign(int(info.bodyA_index()), int(info.bodyB_index())) * \
                info.contact_force()
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            a = int(self._body_of(surface.id_M()))
            b = int(self._body_of(surface.id_N()))
            # F_Ac_W() is the force on the body of geometry M.
            total += self._sign(a, b) * info.F_Ac_W().translational()
        return float(np.linalg.norm(total))

    def _body_of(self, geometry_id):
        return self._plant.GetBodyFromFrameId(self._inspector.GetFrameId(geometry_id)).index()
