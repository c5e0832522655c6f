"""Gravity compensation plus joint damping: holds a robot where it is."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

__all__ = ["JointHoldController", "JointHoldController_"]


@TemplateSystem.define("JointHoldController_", T_list=[float, AutoDiffXd])
def JointHoldController_(T):

    class Impl(LeafSystem_[T]):
        """Holds a fully actuated robot with gravity compensation and joint damping.

        .. pydrake_system::

            name: JointHoldController
            input_ports:
            - estimated_state
            output_ports:
            - actuation

        The law, per generalized coordinate of the controller plant::

            τ = g(q) + K (q₀ − q) − D v,     u = Bᵀ τ

        with g(q) the gravity torque of the controller plant (so ``-CalcGravityGeneralizedForces``),
        K, D diagonal, q₀ the held posture and B the plant's actuation matrix (a permutation for
        a fully actuated plant, so Bᵀ = B⁻¹). With K = 0 the robot floats where it is put and
        motion is damped; the drinking diagram uses K = 0 for the arm and a weak K for the hand
        to keep it open. The output is direct feedthrough: inside a discrete plant at 1 ms it is
        evaluated once per plant step, i.e. at 1 kHz.

        Args:
            controller_plant: a finalized, fully actuated ``MultibodyPlant`` of the robot alone
                (its own copy, not the simulation plant).
            kp, kd: per-position / per-velocity gains (length nq / nv).
            q0: the held posture (length nq).
        """

        def _construct(self, controller_plant: MultibodyPlant, kp, kd, q0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            nq, nv, nu = (controller_plant.num_positions(), controller_plant.num_velocities(),
                          controller_plant.num_actuators())
            if nq != nv or nu != nv:
                raise ValueError(
                    f"JointHoldController needs a fully actuated plant with nq == nv == nu; "
                    f"got nq={nq}, nv={nv}, nu={nu}")
            kp, kd, q0 = (np.asarray(x, dtype=float).reshape(-1) for x in (kp, kd, q0))
            for name, x in (("kp", kp), ("kd", kd), ("q0", q0)):
                if x.shape != (nq,) or not np.all(np.isfinite(x)):
                    raise ValueError(f"JointHoldController: {name} must be {nq} finite numbers")
            if np.any(kp < 0) or np.any(kd < 0):
                raise ValueError("JointHoldController: gains kp, kd must be >= 0")
            self._plant_float = controller_plant
            self._kp, self._kd, self._q0 = kp, kd, q0
            self._plant = (controller_plant if T == float
                           else controller_plant.ToAutoDiffXd())
            self._plant_context = self._plant.CreateDefaultContext()
            self._Bt = controller_plant.MakeActuationMatrix().T
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=nq + nv)
            self._actuation = self.DeclareVectorOutputPort(
                name="actuation", size=nu, calc=self._calc_actuation)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._kp, other._kd, other._q0,
                            converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_output_port_actuation(self):
            return self._actuation

        def _calc_actuation(self, context, output):
            x = self._state.Eval(context)
            nq = self._q0.size
            q, v = x[:nq], x[nq:]
            self._plant.SetPositionsAndVelocities(self._plant_context, x)
            tau_g = self._plant.CalcGravityGeneralizedForces(self._plant_context)
            tau = -tau_g + self._kp * (self._q0 - q) - self._kd * v
            output.SetFromVector(self._Bt @ tau)

    return Impl


JointHoldController = JointHoldController_[None]
