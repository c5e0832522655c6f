"""Virtual workspace walls acting on the TCP (DLR paper, eqs. 3 and 4)."""

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import sqrt
from pydrake.multibody.plant import MultibodyPlant
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import ScenarioError, check_number, check_numbers
from .robot_model import RobotModel, scalar_values

__all__ = ["VirtualEnvironment", "VirtualEnvironment_", "VirtualEnvironmentParams", "Wall",
           "WallArrays", "WallForces", "wall_arrays", "wall_forces", "walls_from_params"]


@dataclasses.dataclass(frozen=True)
class VirtualEnvironmentParams:
    """The workspace: a box, the table plane and a keep-out sphere around the head."""
    box_min: list[float] = dataclasses.field(default_factory=lambda: [-0.7, -0.5, 0.6])
    box_max: list[float] = dataclasses.field(default_factory=lambda: [0.8, 0.5, 1.6])
    box_stiffness: float = 30000.0
    box_damping: float = 400.0
    table_z: typing.Optional[float] = None
    """Height of the table wall (TCP may not go below it); None: no table wall."""
    table_stiffness: float = 30000.0
    table_damping: float = 400.0
    head_center: typing.Optional[list[float]] = None
    """Centre of the keep-out sphere around the user's head; None: no sphere."""
    head_radius: float = 0.18
    head_stiffness: float = 30000.0
    head_damping: float = 400.0
    tcp_frame: str = "tcp"

    def check(self, where: str, key: str) -> None:
        for name in ("box_min", "box_max") + (("head_center",) if self.head_center else ()):
            value = getattr(self, name)
            check_numbers(where, f"{key}.{name}", value, 3)
        for i in range(3):
            if not self.box_min[i] < self.box_max[i]:
                raise ScenarioError(f"{where}: {key}: expected box_min < box_max on every "
                                    f"axis, got {self.box_min} and {self.box_max}")
        for name in ("box_stiffness", "box_damping", "table_stiffness", "table_damping",
                     "head_stiffness", "head_damping"):
            check_number(where, f"{key}.{name}", getattr(self, name), low=0.0)
        check_number(where, f"{key}.head_radius", self.head_radius, low=0.0, low_open=True)
        if self.table_z is not None:
            check_number(where, f"{key}.table_z", self.table_z)


@dataclasses.dataclass(frozen=True)
class Wall:
    """A plane (``point``, unit ``normal`` into the allowed side) or a keep-out sphere."""
    name: str
    kind: str
    point: tuple
    normal: tuple = (0.0, 0.0, 1.0)
    radius: float = 0.0
    stiffness: float = 30000.0
    damping: float = 400.0

    def signed_distance_and_normal(self, p):
        """(d, n): d > 0 inside the allowed space; n points into it."""
        c = np.asarray(self.point)
        if self.kind == "sphere":
            offset = p - c
            dist = sqrt(offset @ offset)
            n = offset / dist if _value(dist) > 1e-9 else np.array([1.0, 0.0, 0.0])
            return dist - self.radius, n
        n = np.asarray(self.normal)
        return n @ (p - c), n


def walls_from_params(p: VirtualEnvironmentParams) -> list[Wall]:
    walls = []
    for axis, name in enumerate("xyz"):
        e = np.eye(3)[axis]
        walls.append(Wall(f"box_{name}_min", "plane", tuple(p.box_min), tuple(e),
                          stiffness=p.box_stiffness, damping=p.box_damping))
        walls.append(Wall(f"box_{name}_max", "plane", tuple(p.box_max), tuple(-e),
                          stiffness=p.box_stiffness, damping=p.box_damping))
    if p.table_z is not None:
        walls.append(Wall("table", "plane", (0.0, 0.0, p.table_z), (0.0, 0.0, 1.0),
                          stiffness=p.table_stiffness, damping=p.table_damping))
    if p.head_center is not None:
        walls.append(Wall("head", "sphere", tuple(p.head_center), radius=p.head_radius,
                          stiffness=p.head_stiffness, damping=p.head_damping))
    return walls


class WallArrays(typing.NamedTuple):
    """The walls as arrays, for :func:`wall_forces` (one row per wall, in wall order)."""
    normals: np.ndarray
    """m×3 unit inward normals of the planes (unused rows of spheres: 0)."""
    offsets: np.ndarray
    """n·c of each plane: its signed distance is n·p − n·c."""
    stiffness: np.ndarray
    damping: np.ndarray
    planes: np.ndarray
    """Indices of the planes."""
    spheres: tuple
    """(index, centre (3,), radius) of each keep-out sphere."""


def wall_arrays(walls: list[Wall]) -> WallArrays:
    planes = [i for i, w in enumerate(walls) if w.kind != "sphere"]
    normals = np.zeros((len(walls), 3))
    offsets = np.zeros(len(walls))
    for i in planes:
        normals[i] = walls[i].normal
        offsets[i] = np.dot(walls[i].normal, walls[i].point)
    spheres = tuple((i, np.asarray(w.point, float), float(w.radius))
                    for i, w in enumerate(walls) if w.kind == "sphere")
    return WallArrays(normals[planes], offsets[planes],
                      np.array([w.stiffness for w in walls], float),
                      np.array([w.damping for w in walls], float),
                      np.array(planes, dtype=int), spheres)


class WallForces(typing.NamedTuple):
    """What :func:`wall_forces` finds (entries of the scalar type of its inputs)."""
    f_V: np.ndarray
    """The total wall force on the TCP, world frame, (3,)."""
    tau_VE: np.ndarray
    """Its joint torque J_vᵀ f_V, generalized coordinates."""
    active: np.ndarray
    """1.0 for each wall the TCP penetrates, else 0.0, in the order of the walls."""


def wall_forces(p_WT, J_v, v, walls: WallArrays) -> WallForces:
    """The law of :class:`VirtualEnvironment`, eqs. (D3, D4), any scalar type.

    Args:
        p_WT: the TCP position (world); J_v: its 3×nv translational Jacobian; v: q̇.
        walls: :func:`wall_arrays` of the workspace.

    Returns:
        :class:`WallForces` (f_V, τ_VE, active).
    """
    p_WT = np.asarray(p_WT)
    m = len(walls.stiffness)
    normals = [None] * m
    if p_WT.dtype != object:  # float path: one matrix product for all the planes
        distance = np.empty(m)
        if len(walls.planes):
            distance[walls.planes] = walls.normals @ p_WT - walls.offsets
    else:
        distance = np.empty(m, dtype=object)
        if len(walls.planes):
            distance[walls.planes] = list(walls.normals @ p_WT - walls.offsets)
    for k, i in enumerate(walls.planes.tolist()):
        normals[i] = walls.normals[k]
    for i, c, radius in walls.spheres:
        offset = p_WT - c
        dist = sqrt(offset @ offset)
        distance[i] = dist - radius
        normals[i] = offset / dist if _value(dist) > 1e-9 else np.array([1.0, 0.0, 0.0])
    inside = scalar_values(distance) < 0.0
    active = inside.astype(float)
    f = p_WT * 0.0  # zeros of the scalar type
    if inside.any():
        xdot = J_v @ v
        for i in np.flatnonzero(inside).tolist():
            n = normals[i]
            magnitude = walls.stiffness[i] * (-distance[i]) - walls.damping[i] * (xdot @ n)
            if _value(magnitude) > 0.0:
                f = f + magnitude * n
    return WallForces(f, J_v.T @ f, active)


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)
@TemplateSystem.define("VirtualEnvironment_", T_list=[float, AutoDiffXd])
def VirtualEnvironment_(T):

    class Impl(LeafSystem_[T]):
        """Virtual walls: repelling spring–dampers on the TCP (eqs. D3, D4).

        .. pydrake_system::

            name: VirtualEnvironment
            input_ports:
            - estimated_state
            output_ports:
            - wall_wrench
            - wall_torque
            - active_walls

        For each wall i with inward normal n_i and signed distance d_i of the TCP position
        (d > 0 inside the allowed space), penetration δ_i = max(0, −d_i) and TCP velocity ẋ::

            f_Vi = max(0, K_Vi δ_i − D_Vi ẋ·n_i) n_i   while δ_i > 0, else 0
            f_V  = Σ f_Vi,      τ_VE = J_vᵀ f_V

        The max(0, ·) keeps the wall unilateral: its damper brakes motion into the wall but
        never pulls the TCP back in. ``wall_wrench`` is [0, 0, 0, f_V] at the TCP (world
        frame, rotational part first); ``active_walls`` has a 1 for each penetrated wall (for
        audio/visual feedback), in the order of :attr:`walls`.
        """

        def _construct(self, controller_plant: MultibodyPlant, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = params or VirtualEnvironmentParams()
            self._plant_float, self._params = controller_plant, params
            self._robot = RobotModel(controller_plant, T, params.tcp_frame)
            self.walls = walls_from_params(params)
            self._arrays = wall_arrays(self.walls)
            n = self._robot.nq
            self._state = self.DeclareVectorInputPort(name="estimated_state", size=2 * n)
            # The three outputs share one evaluation of the law per state.
            self._forces = self.DeclareCacheEntry(
                description="wall_forces",
                value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                             calc=self._calc_forces),
                prerequisites_of_calc={self.input_port_ticket(self._state.get_index())})
            prerequisites = {self._forces.ticket()}
            self._wrench = self.DeclareVectorOutputPort(
                name="wall_wrench", size=6, calc=self._calc_wrench,
                prerequisites_of_calc=prerequisites)
            self._torque = self.DeclareVectorOutputPort(
                name="wall_torque", size=n, calc=self._calc_torque,
                prerequisites_of_calc=prerequisites)
            self._active = self.DeclareVectorOutputPort(
                name="active_walls", size=len(self.walls), calc=self._calc_active,
                prerequisites_of_calc=prerequisites)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant_float, other._params, converter=converter)

        def get_input_port_estimated_state(self):
            return self._state

        def get_output_port_wall_wrench(self):
            return self._wrench

        def get_output_port_wall_torque(self):
            return self._torque

        def get_output_port_active_walls(self):
            return self._active

        def _calc_forces(self, context, value):
            k = self._robot.kinematics(self._state.Eval(context))
            value.set_value(wall_forces(k.p_WT, k.J_WT[3:], k.v, self._arrays))

        def _calc_wrench(self, context, output):
            f = self._forces.Eval(context).f_V
            output.SetFromVector(np.concatenate([f * 0.0, f]))

        def _calc_torque(self, context, output):
            output.SetFromVector(
                self._robot.generalized_to_actuation(self._forces.Eval(context).tau_VE))

        def _calc_active(self, context, output):
            output.SetFromVector(self._forces.Eval(context).active)

    return Impl


VirtualEnvironment = VirtualEnvironment_[None]
