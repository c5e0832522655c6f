"""Kalman filter decoding the intended TCP velocity from binned spike counts (D12–D16)."""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import inv as drake_inv
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from .kalman_model import (KalmanDecoderParams, kalman_step, steady_state_covariance,
                           steady_state_step)

__all__ = ["KalmanVelocityDecoder", "KalmanVelocityDecoder_"]


@TemplateSystem.define("KalmanVelocityDecoder_", T_list=[float, AutoDiffXd])
def KalmanVelocityDecoder_(T):

    class Impl(LeafSystem_[T]):
        """Decodes the TCP velocity from spike counts with a Kalman filter, at the bin rate.

        .. pydrake_system::

            name: KalmanVelocityDecoder
            input_ports:
            - spike_counts
            output_ports:
            - velocity

        The model of the DLR/BrainGate2 decoder (Vogel et al. 2015, eqs. 12–14; Wu et al.
        2006): ξ_{k+1} = Aξ_k + w (D12), z_k = Hξ_k + c + v (D13), ξ = ẋ_decoded (D14), z the
        rates (counts / bin_s) of the N channels; A, H, c, W, Q fitted by
        :func:`~assistive_drake.hmi.fit_kalman` (D15, D16). Every bin (discrete update,
        period ``params.bin_s``)::

            full:          ξ⁻ = Aξ,  P⁻ = APAᵀ + W,  P = (P⁻⁻¹ + HᵀQ⁻¹H)⁻¹,
                           ξ = ξ⁻ + P HᵀQ⁻¹ (z − c − Hξ⁻)
            steady state:  ξ = (I − K∞H)A ξ + K∞ (z − c),  K∞ from the discrete algebraic
                           Riccati equation (:func:`~assistive_drake.hmi.steady_state_covariance`)

        The full filter uses the information form (the same gain K = P⁻Hᵀ(HP⁻Hᵀ + Q)⁻¹, but
        dims×dims inverses instead of an N×N one). State: one discrete group, ξ (``dims``)
        followed, for the full filter, by P (dims², row-major); ξ₀ = 0, P₀ = ``P0`` (default 0: the participant starts at
        rest). The output ``velocity`` (dims: x, y[, z], m/s) is the state, so it is the
        estimate from the counts read one bin earlier.

        Args:
            params: the fitted model (:class:`~assistive_drake.hmi.KalmanDecoderParams`).
            steady_state: use the constant gain K∞ (cheaper; the same after the transient).
            P0: initial covariance of the full filter (dims × dims), default zero.
        """

        def _construct(self, params: KalmanDecoderParams, steady_state: bool = False,
                       P0=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, KalmanDecoderParams):
                raise ValueError("KalmanVelocityDecoder: params must be KalmanDecoderParams, "
                                 f"got {type(params).__name__}")
            d = params.dims
            P0 = np.zeros((d, d)) if P0 is None else np.asarray(P0, dtype=float)
            if P0.shape != (d, d) or not np.all(np.isfinite(P0)):
                raise ValueError(f"KalmanVelocityDecoder: P0 must be {d}×{d} finite numbers")
            self._params, self._steady, self._P0 = params, bool(steady_state), P0
            self._info = params.information()
            self._inv = np.linalg.inv if T == float else drake_inv
            if self._steady:
                self._K = steady_state_covariance(params)[2]
                self._F = params.A - self._K @ params.H @ params.A
            self._counts = self.DeclareVectorInputPort(name="spike_counts",
                                                       size=params.n_units)
            # One discrete group (what Linearize needs): ξ, then P row-major (full filter).
            self._state = self.DeclareDiscreteState(vector=(
                np.zeros(d) if self._steady else np.concatenate([np.zeros(d), P0.reshape(-1)])))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=params.bin_s, offset_sec=0.0, update=self._update)
            if self._steady:
                self._velocity = self.DeclareStateOutputPort(name="velocity",
                                                             state_index=self._state)
            else:
                self._velocity = self.DeclareVectorOutputPort(
                    name="velocity", size=d, calc=self._calc_velocity,
                    prerequisites_of_calc={self.xd_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._steady, other._P0, converter=converter)

        @property
        def params(self) -> KalmanDecoderParams:
            return self._params

        @property
        def steady_state(self) -> bool:
            return self._steady

        def get_input_port_spike_counts(self):
            return self._counts

        def get_output_port_velocity(self):
            return self._velocity

        def _calc_velocity(self, context, output):
            x = context.get_discrete_state(self._state).CopyToVector()
            output.SetFromVector(x[:self._params.dims])

        def _update(self, context, discrete_state):
            counts = self._counts.Eval(context)
            x = context.get_discrete_state(self._state).CopyToVector()
            d = self._params.dims
            if self._steady:
                x = steady_state_step(self._params, self._F, self._K, x, counts)
            else:
                xi, P = kalman_step(self._params, self._info, x[:d], x[d:].reshape(d, d),
                                    counts, inv=self._inv)
                x = np.concatenate([xi, P.reshape(-1)])
            discrete_state.get_mutable_vector(self._state).SetFromVector(x)

    return Impl


KalmanVelocityDecoder = KalmanVelocityDecoder_[None]
