"""The ideal model the slip-adaptive law is designed on: a sliding object and a force drive."""

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

__all__ = ["SlipIdealObject", "SlipIdealObject_", "SlipIdealObjectParams"]


@dataclasses.dataclass(frozen=True)
class SlipIdealObjectParams:
    """True parameters of :class:`SlipIdealObject` (unknown to the controller)."""
    mass_kg: float = 0.30
    """m: the object's mass (the half-full 0.5 L bottle)."""
    weight_N: float = 0.30 * 9.81
    """W: the force that pulls the object out of the grasp (its weight)."""
    friction: float = 2.18
    """μ: friction force of the whole grasp per unit grip force (2μ_c for two pads)."""
    stiffness: float = 1000.0
    """κ: grip force rate per unit finger closing velocity, N/m."""
    initial_slip_velocity: float = 0.0
    """v(0), m/s."""
    initial_force_N: float = 1.05
    """F_a(0), N."""

    def validate(self) -> None:
        for name in ("mass_kg", "friction", "stiffness"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"SlipIdealObject: {name} must be a finite number > 0, "
                                 f"got {value!r}")
        for name in ("weight_N", "initial_slip_velocity", "initial_force_N"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"SlipIdealObject: {name} must be finite")


@TemplateSystem.define("SlipIdealObject_", T_list=[float, AutoDiffXd])
def SlipIdealObject_(T):

    class Impl(LeafSystem_[T]):
        """Object slip and gripper force dynamics of the UCF-MANUS law (DESIGN.md §5.2).

        .. pydrake_system::

            name: SlipIdealObject
            input_ports:
            - finger_velocity
            output_ports:
            - applied_force
            - slip_velocity

        The continuous model the Lyapunov design assumes, with no contact simulation::

            m v̇ = W − μ F_a,        Ḟ_a = κ v_g

        state [v, F_a]; the outputs are the state (no direct feedthrough). The object is
        always sliding (there is no static friction here): v < 0 means it is pulled up.

        Args:
            params: :class:`SlipIdealObjectParams`.
        """

        def _construct(self, params: SlipIdealObjectParams = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = SlipIdealObjectParams() if params is None else params
            params.validate()
            self._p = params
            x0 = [params.initial_slip_velocity, params.initial_force_N]
            if T == float:
                model = BasicVector_[T](np.array(x0, dtype=float))
            else:
                model = BasicVector_[T](np.array([AutoDiffXd(x) for x in x0], dtype=object))
            self.DeclareContinuousState(model_vector=model)
            self._v_g = self.DeclareVectorInputPort(name="finger_velocity", size=1)
            deps = {self.xc_ticket()}
            self._force = self.DeclareVectorOutputPort(
                name="applied_force", size=1, prerequisites_of_calc=deps,
                calc=lambda c, o: o.SetAtIndex(0, c.get_continuous_state_vector()[1]))
            self._slip = self.DeclareVectorOutputPort(
                name="slip_velocity", size=1, prerequisites_of_calc=deps,
                calc=lambda c, o: o.SetAtIndex(0, c.get_continuous_state_vector()[0]))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._p, converter=converter)

        @property
        def params(self) -> SlipIdealObjectParams:
            return self._p

        def get_input_port_finger_velocity(self):
            return self._v_g

        def get_output_port_applied_force(self):
            return self._force

        def get_output_port_slip_velocity(self):
            return self._slip

        def DoCalcTimeDerivatives(self, context, derivatives):
            p = self._p
            x = context.get_continuous_state_vector()
            v_g = self._v_g.Eval(context)[0]
            F_a = x[1]
            derivatives.get_mutable_vector().SetAtIndex(0, (p.weight_N - p.friction * F_a)
                                                        / p.mass_kg)
            derivatives.get_mutable_vector().SetAtIndex(1, p.stiffness * v_g)

    return Impl


SlipIdealObject = SlipIdealObject_[None]
