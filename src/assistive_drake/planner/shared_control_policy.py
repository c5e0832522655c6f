"""The ports both shared-control policies have (policy blending, hindsight optimisation)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from ..validation import ScenarioError

__all__ = ["SharedControlPolicy"]


class SharedControlPolicy(LeafSystem):
    """A policy that combines the user's velocity with the robot's help toward goals.

    .. pydrake_system::

        name: SharedControlPolicy
        input_ports:
        - velocity
        - p_WT
        - p_WGoals
        - posterior
        output_ports:
        - velocity
        - alpha
        - user_share
        - robot_velocity

    ``law(u_user, p_WT, p_WGoals, posterior, params)`` returns (velocity, alpha, user_share,
    robot_velocity); it is evaluated once per input change (one cache entry on the four
    inputs) and every output reads it. A subclass gives the law and its docstring the
    equations (:class:`~.policy_blending.PolicyBlending`,
    :class:`~.hindsight_assistance.HindsightAssistance`). No state.
    """

    def __init__(self, name: str, n_goals: int, params, law):
        super().__init__()
        params.check(name, "params")
        if isinstance(n_goals, bool) or not isinstance(n_goals, (int, np.integer)) \
                or n_goals < 1:
            raise ScenarioError(f"{name}: n_goals: expected an integer >= 1, got {n_goals!r}")
        self._params, self._n, self._law_fn = params, int(n_goals), law
        n, dims = self._n, params.dims
        self._velocity = self.DeclareVectorInputPort(name="velocity", size=dims)
        self._p_WT = self.DeclareVectorInputPort(name="p_WT", size=3)
        self._p_WGoals = self.DeclareVectorInputPort(name="p_WGoals", size=3 * n)
        self._posterior = self.DeclareVectorInputPort(name="posterior", size=n)
        self._law = self.DeclareCacheEntry(
            description=f"{name} command",
            value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                         calc=self._calc_law),
            prerequisites_of_calc={self.input_port_ticket(port.get_index()) for port in (
                self._velocity, self._p_WT, self._p_WGoals, self._posterior)})
        law_ticket = {self._law.ticket()}
        self._outputs = {
            name: self.DeclareVectorOutputPort(
                name=name, size=size, calc=self._output_calc(i),
                prerequisites_of_calc=law_ticket)
            for i, (name, size) in enumerate((("velocity", dims), ("alpha", 1),
                                              ("user_share", 1), ("robot_velocity", dims)))}

    @property
    def params(self):
        return self._params

    @property
    def n_goals(self) -> int:
        return self._n

    def get_input_port_velocity(self):
        return self._velocity

    def get_input_port_p_WT(self):
        return self._p_WT

    def get_input_port_p_WGoals(self):
        return self._p_WGoals

    def get_input_port_posterior(self):
        return self._posterior

    def get_output_port_velocity(self):
        return self._outputs["velocity"]

    def get_output_port_alpha(self):
        return self._outputs["alpha"]

    def get_output_port_user_share(self):
        return self._outputs["user_share"]

    def get_output_port_robot_velocity(self):
        return self._outputs["robot_velocity"]

    def _calc_law(self, context, value):
        value.set_value(self._law_fn(self._velocity.Eval(context), self._p_WT.Eval(context),
                                     self._p_WGoals.Eval(context),
                                     self._posterior.Eval(context), self._params))

    def _output_calc(self, i: int):
        def calc(context, output):
            output.SetFromVector(np.atleast_1d(self._law.Eval(context)[i]))
        return calc
