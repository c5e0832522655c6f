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

    Sums the point-pair and hydroelastic contact forces of every contact between a body of
    group A and a body of group B (lists of model instances; ``contact_results`` of the
    plant), ``force`` = ‖Σ f‖ in newtons. A measuring instrument for metrics and tests, not
    a sensor of the robot.
    """

    def __init__(self, plant: MultibodyPlant, scene_graph, instances_a, instances_b):
        super().__init__()
        self._bodies_a = {int(i) for m in instances_a for i in plant.GetBodyIndices(m)}
        self._bodies_b = {int(i) for m in instances_b for i in plant.GetBodyIndices(m)}
        self._plant = plant
        self._inspector = scene_graph.model_inspector()
        self._results = self.DeclareAbstractInputPort(
            name="contact_results", model_value=AbstractValue.Make(ContactResults()))
        self._force = self.DeclareVectorOutputPort(name="force", size=1, calc=self._calc)

    def get_input_port_contact_results(self):
        return self._results

    def get_output_port_force(self):
        return self._force

    def _sign(self, body_a: int, body_b: int) -> float:
        """+1 if the pair is (A, B), -1 if (B, A), 0 otherwise."""
        if body_a in self._bodies_a and body_b in self._bodies_b:
            return 1.0
        if body_a in self._bodies_b and body_b in self._bodies_a:
            return -1.0
        return 0.0

    def _calc(self, context, output):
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
        output.SetFromVector([np.linalg.norm(total)])

    def _body_of(self, geometry_id):
        return self._plant.GetBodyFromFrameId(self._inspector.GetFrameId(geometry_id)).index()
