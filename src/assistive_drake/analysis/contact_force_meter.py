"""Measures the contact force (and a pressure proxy) between two groups of model instances
(robot and table, robot and the user's head)."""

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
        - pressure
        - peak_pressure

    Sums the point-pair and hydroelastic contact forces of every contact between a body of
    group A and a body of group B (lists of model instances; ``contact_results`` of the
    plant), ``force`` = ‖Σ f‖ in newtons, sampled every ``period`` (default 1 ms, in the same
    update pass as the plant, so reading the contact results costs nothing extra), and the
    largest value so far, ``peak_force``. ``pressure`` (and ``peak_pressure``), N/cm², is
    the largest pressure proxy of one contact: a hydroelastic contact's force over its
    surface's area (the mean pressure), a point contact's force over π r², r the radius of
    curvature of the group-A geometry there (a sphere's, a cylinder's or capsule's radius,
    half a box's smallest side: the area a blunt part of that size presses on; ISO/TS 15066
    gives its pressure limits in N/cm²). A measuring instrument for metrics and tests, not
    a sensor of the robot.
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
        self._radius = {}  # geometry id → radius of curvature (m), or None
        # [force, peak force, pressure, peak pressure]
        self._index = self.DeclareDiscreteState(num_state_variables=4)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._update)
        self._force = self.DeclareVectorOutputPort(
            name="force", size=1, prerequisites_of_calc={self.xd_ticket()},
            calc=lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._index).value()[:1]))
        self._peak = self.DeclareVectorOutputPort(
            name="peak_force", size=1, prerequisites_of_calc={self.xd_ticket()},
            calc=lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._index).value()[1:2]))
        for name, k in (("pressure", 2), ("peak_pressure", 3)):
            self.DeclareVectorOutputPort(
                name=name, size=1, prerequisites_of_calc={self.xd_ticket()},
                calc=lambda context, out, k=k: out.SetFromVector(
                    context.get_discrete_state(self._index).value()[k:k + 1]))

    def get_input_port_contact_results(self):
        return self._results

    def get_output_port_force(self):
        return self._force

    def get_output_port_peak_force(self):
        return self._peak

    def get_output_port_pressure(self):
        return self.GetOutputPort("pressure")

    def get_output_port_peak_pressure(self):
        return self.GetOutputPort("peak_pressure")

    def _update(self, context, discrete_state):
        force, pressure = self._measure(context)
        x = context.get_discrete_state(self._index).value()
        discrete_state.get_mutable_vector(self._index).SetFromVector(
            [force, max(force, x[1]), pressure, max(pressure, x[3])])

    def _sign(self, body_a: int, body_b: int) -> float:
        """+1 if the pair is (A, B), -1 if (B, A), 0 otherwise."""
        if body_a in self._bodies_a and body_b in self._bodies_b:
            return 1.0
        if body_a in self._bodies_b and body_b in self._bodies_a:
            return -1.0
        return 0.0

    def _measure(self, context) -> tuple:
        return self.measure(self._results.Eval(context))

    def measure(self, results: ContactResults) -> tuple:
        """(‖Σ f‖ N, the largest pressure proxy N/cm²) of one ``ContactResults`` (the
        meter's law, for a caller outside the diagram, e.g. a simulator monitor)."""
        total, pressure = np.zeros(3), 0.0
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            sign = self._sign(int(info.bodyA_index()), int(info.bodyB_index()))
            if sign == 0.0:
                continue
            # contact_force() is the force on body B of the pair.
            total -= sign * info.contact_force()
            pair = info.point_pair()
            r = self._radius_of(pair.id_A if sign > 0 else pair.id_B)
            if r:
                pressure = max(pressure, np.linalg.norm(info.contact_force())
                               / (np.pi * r * r) * 1e-4)
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            surface = info.contact_surface()
            a = int(self._body_of(surface.id_M()))
            b = int(self._body_of(surface.id_N()))
            sign = self._sign(a, b)
            if sign == 0.0:
                continue
            # F_Ac_W() is the force on the body of geometry M.
            f = info.F_Ac_W().translational()
            total += sign * f
            if surface.total_area() > 0:
                pressure = max(pressure, np.linalg.norm(f) / surface.total_area() * 1e-4)
        return float(np.linalg.norm(total)), float(pressure)

    def _radius_of(self, geometry_id):
        if geometry_id not in self._radius:
            from pydrake.geometry import Box, Capsule, Cylinder, Sphere
            shape = self._inspector.GetShape(geometry_id)
            self._radius[geometry_id] = (
                shape.radius() if isinstance(shape, (Sphere, Cylinder, Capsule)) else
                0.5 * min(shape.width(), shape.depth(), shape.height())
                if isinstance(shape, Box) else None)
        return self._radius[geometry_id]

    def _body_of(self, geometry_id):
        return self._plant.GetBodyFromFrameId(self._inspector.GetFrameId(geometry_id)).index()
