"""The joint hold law of :class:`~.joint_hold_controller.JointHoldController` in Drake's C++
blocks: no Python per step.

    τ = g(q) + K (q₀ − q) − D v,     u = Bᵀ τ

``InverseDynamics`` in gravity-compensation mode gives g(q) (the controller plant's gravity
torque, C++), an ``AffineSystem`` the PD term ``[−K, −D] x + K q₀``, an ``Adder`` their sum
and a ``MatrixGain`` Bᵀ. ``tests/control/test_joint_hold_blocks.py`` checks it equals the
LeafSystem to 1e-9 on random states; the LeafSystem stays for AutoDiffXd and Linearize.
"""

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import DiagramBuilder, InputPort, LeafSystem, OutputPort
from pydrake.systems.primitives import Adder, AffineSystem, MatrixGain, PassThrough

__all__ = ["JointHoldBlocks", "add_joint_hold_blocks"]


class _PlantOwner(LeafSystem):
    """Keeps the controller plant alive as long as the diagram: Drake's ``InverseDynamics``
    only points at its plant. Nothing runs: no ports, no events.

    .. pydrake_system::

        name: PlantOwner
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        self.plant = plant


@dataclasses.dataclass
class JointHoldBlocks:
    estimated_state: InputPort
    actuation: OutputPort
    systems: dict


def add_joint_hold_blocks(builder: DiagramBuilder, controller_plant: MultibodyPlant, kp, kd,
                          q0, name: str = "joint_hold") -> JointHoldBlocks:
    """Adds the hold law's blocks for a fully actuated, finalized ``controller_plant``:
    ``<name>_input``, ``<name>_gravity``, ``<name>_pd``, ``<name>_sum`` and ``<name>`` (Bᵀ,
    the actuation), and ``<name>_model`` (owns the plant); returns their state input and
    actuation output."""
    nq, nv = controller_plant.num_positions(), controller_plant.num_velocities()
    if nq != nv or controller_plant.num_actuators() != nv:
        raise ValueError(f"add_joint_hold_blocks needs a fully actuated plant with nq == nv "
                         f"== nu; got nq={nq}, nv={nv}, nu={controller_plant.num_actuators()}")
    kp, kd, q0 = (np.asarray(x, dtype=float).reshape(-1) for x in (kp, kd, q0))
    for label, x in (("kp", kp), ("kd", kd), ("q0", q0)):
        if x.shape != (nq,) or not np.all(np.isfinite(x)):
            raise ValueError(f"add_joint_hold_blocks: {label} must be {nq} finite numbers")
    builder.AddNamedSystem(f"{name}_model", _PlantOwner(controller_plant))
    state = builder.AddNamedSystem(f"{name}_input", PassThrough(nq + nv))
    gravity = builder.AddNamedSystem(f"{name}_gravity", InverseDynamics(
        controller_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    pd = builder.AddNamedSystem(f"{name}_pd", AffineSystem(
        A=np.zeros((0, 0)), B=np.zeros((0, nq + nv)), f0=np.zeros(0), C=np.zeros((nq, 0)),
        D=np.hstack([-np.diag(kp), -np.diag(kd)]), y0=kp * q0))
    add = builder.AddNamedSystem(f"{name}_sum", Adder(2, nv))
    actuation = builder.AddNamedSystem(name,
                                       MatrixGain(controller_plant.MakeActuationMatrix().T))
    builder.Connect(state.get_output_port(), gravity.get_input_port_estimated_state())
    builder.Connect(state.get_output_port(), pd.get_input_port())
    builder.Connect(gravity.get_output_port_generalized_force(), add.get_input_port(0))
    builder.Connect(pd.get_output_port(), add.get_input_port(1))
    builder.Connect(add.get_output_port(), actuation.get_input_port())
    return JointHoldBlocks(state.get_input_port(), actuation.get_output_port(),
                           {"state": state, "gravity": gravity, "pd": pd, "sum": add,
                            "actuation": actuation})
