"""Error attenuation of the closed-loop calibration (D17, D18)."""

from __future__ import annotations

from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

__all__ = ["ErrorAttenuation", "ErrorAttenuation_"]


@TemplateSystem.define("ErrorAttenuation_", T_list=[float, AutoDiffXd])
def ErrorAttenuation_(T):

    class Impl(LeafSystem_[T]):
        """Attenuates the part of the decoded velocity that does not point at the target.

        .. pydrake_system::

            name: ErrorAttenuation
            input_ports:
            - velocity
            - target_direction
            - alpha
            output_ports:
            - velocity_attenuated

        Vogel et al. 2015, §5.2 (after Jarosiewicz et al. 2013)::

            r′ = (ẋ_decoded · r) / (r · r) r                       (D18)
            ẋ_ea = r′ + α (ẋ_decoded − r′)                          (D17)

        with r the direction to the target (any length; r = 0 gives r′ = 0) and α ∈ [0, 1]
        raised from 0 (only the motion along r passes) to 1 (the decoded velocity as it is)
        during closed-loop training. α is an input so a session can raise it; it is used as
        given (no clipping, so the map stays smooth for ``Linearize``). Direct feedthrough,
        no state.

        Args:
            dims: 2 or 3 (size of all vector ports but ``alpha``).
        """

        def _construct(self, dims: int = 3, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if dims not in (2, 3):
                raise ValueError(f"ErrorAttenuation: dims must be 2 or 3, got {dims!r}")
            self._dims = dims
            self._velocity = self.DeclareVectorInputPort(name="velocity", size=dims)
            self._direction = self.DeclareVectorInputPort(name="target_direction", size=dims)
            self._alpha = self.DeclareVectorInputPort(name="alpha", size=1)
            self._out = self.DeclareVectorOutputPort(name="velocity_attenuated", size=dims,
                                                     calc=self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._dims, converter=converter)

        def get_input_port_velocity(self):
            return self._velocity

        def get_input_port_target_direction(self):
            return self._direction

        def get_input_port_alpha(self):
            return self._alpha

        def get_output_port_velocity_attenuated(self):
            return self._out

        def _calc(self, context, output):
            v = self._velocity.Eval(context)
            r = self._direction.Eval(context)
            alpha = self._alpha.Eval(context)[0]
            rr = r.dot(r)
            projection = (v.dot(r) / rr) * r if rr > 0 else 0.0 * r
            output.SetFromVector(projection + alpha * (v - projection))

    return Impl


ErrorAttenuation = ErrorAttenuation_[None]
