"""UCF-MANUS event levels and object-proximity velocity reduction on the commanded TCP
velocity (Ding et al., Machines 2025, §4 and §4.3.2)."""

# No `from __future__ import annotations`: yaml_load_typed reads EventLevelParams' types.

import dataclasses
import math
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.math import sqrt
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from ..validation import ScenarioError, check_number

__all__ = ["EventLevel", "EventLevelGovernor", "EventLevelGovernor_", "EventLevelParams",
           "GovernedCommand", "ProhibitedZoneParams", "ProximitySpeedParams",
           "RestrictedZoneParams", "event_level_law"]


class EventLevel:
    """The values of the ``event_level`` output (UCF-MANUS §4: A, B, C)."""
    NONE = 0
    SUGGESTED = 1
    """A: a suggestion is on offer (the optional ``suggestion_active`` input)."""
    RESTRICTED = 2
    """B: warning and soft resistance; the user may override."""
    PROHIBITED = 3
    """C: hard resistance."""


@dataclasses.dataclass(frozen=True)
class ProximitySpeedParams:
    """Object-proximity velocity reduction (UCF §4.3.2). UCF names its speed options
    ('slow', 'medium', 'high', 'auto') but publishes no values: the numbers are ours."""
    enabled: bool = True
    radius_m: float = 0.142
    """Within this distance (3-D) of a known object the translational speed cap is
    ``speed``. Our choice: the restricted zone's radius (see RestrictedZoneParams), the
    distance at which a full-speed command reaches contact within the user's visual delay."""
    outer_radius_m: float = 0.242
    """The cap rises linearly from ``speed`` at ``radius_m`` to ``free_speed`` here (no
    step the user would feel; sane AutoDiff gradients). Our choice: a 0.1 m ramp, as the
    kernel's slow zone around the head (DesiredPoseIntegratorParams.slow_ramp)."""
    speed: float = 0.05
    """m/s. Our choice: at 0.05 m/s the hand moves 1 cm during the simulated participant's
    0.2 s visual delay (ParticipantIntentParams.visual_delay_s), the scale of the open hand's
    clearance around the bottle (inner finger faces at ±0.040 m, bottle radius 0.036 m)."""
    free_speed: float = 0.25
    """m/s: the cap beyond ``outer_radius_m`` (and everywhere when disabled): the kernel's own
    speed limit (DesiredPoseIntegratorParams.speed_limit), so there this governor passes
    everything the kernel would."""

    def check(self, where: str, key: str) -> None:
        if not isinstance(self.enabled, bool):
            raise ScenarioError(f"{where}: {key}.enabled: expected true or false, "
                                f"got {self.enabled!r}")
        check_number(where, f"{key}.radius_m", self.radius_m, low=0.0)
        check_number(where, f"{key}.outer_radius_m", self.outer_radius_m, low=0.0)
        check_number(where, f"{key}.free_speed", self.free_speed, low=0.0, low_open=True)
        check_number(where, f"{key}.speed", self.speed, low=0.0, low_open=True)
        if not self.outer_radius_m > self.radius_m:
            raise ScenarioError(f"{where}: {key}.outer_radius_m: expected more than radius_m "
                                f"({self.radius_m:g}), got {self.outer_radius_m!r}")
        if not self.speed <= self.free_speed:
            raise ScenarioError(f"{where}: {key}.speed: expected at most free_speed "
                                f"({self.free_speed:g}), got {self.speed!r}")


@dataclasses.dataclass(frozen=True)
class RestrictedZoneParams:
    """Level B: soft resistance to the hand moving sideways into an object."""
    radius_m: float = 0.142
    """Within this distance (3-D) of the nearest known object. Our choice: the prohibited
    radius plus the free speed (0.25 m/s) times the participant's visual delay (0.2 s), 5 cm:
    a full-speed sideways command seen late still stops short of contact."""
    resistance: float = 0.5
    """The share of the sideways-toward component removed, in [0, 1] (0: warn only; 1 would
    be level C). Our choice: half, so the user can still override (UCF §4) but approaches
    contact at half the speed, with twice the time to react."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.radius_m", self.radius_m, low=0.0, low_open=True)
        check_number(where, f"{key}.resistance", self.resistance, low=0.0, high=1.0)


@dataclasses.dataclass(frozen=True)
class ProhibitedZoneParams:
    """Level C: hard resistance to the hand moving sideways into an object."""
    radius_m: float = 0.092
    """Within this distance (3-D) of the nearest known object (0: no prohibited zone). The
    bottle's radius 0.036 m (bottle.BOTTLE_RADIUS_M) plus the hand's outer half width
    0.056 m (hand5: finger links at ±0.048 m, 0.016 m thick; the palm is 0.11 m wide): any
    closer and a sideways motion can bring the side of the hand onto the bottle."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.radius_m", self.radius_m, low=0.0)


@dataclasses.dataclass(frozen=True)
class EventLevelParams:
    """Parameters of :class:`EventLevelGovernor`."""
    proximity: ProximitySpeedParams = dataclasses.field(default_factory=ProximitySpeedParams)
    restricted: RestrictedZoneParams = dataclasses.field(default_factory=RestrictedZoneParams)
    prohibited: ProhibitedZoneParams = dataclasses.field(default_factory=ProhibitedZoneParams)
    max_command: float = 2.0
    """A linear command above this (m/s) is absurd: zero output (the kernel's
    DesiredPoseIntegratorParams.max_command)."""
    max_angular_command: float = 6.0
    """An angular command above this (rad/s) is absurd: zero output (the kernel's
    DesiredPoseIntegratorParams.max_angular_command)."""

    def check(self, where: str, key: str) -> None:
        for name in ("proximity", "restricted", "prohibited"):
            getattr(self, name).check(where, f"{key}.{name}")
        if not self.prohibited.radius_m < self.restricted.radius_m:
            raise ScenarioError(
                f"{where}: {key}.prohibited.radius_m: expected less than restricted.radius_m "
                f"({self.restricted.radius_m:g}), got {self.prohibited.radius_m!r}")
        check_number(where, f"{key}.max_command", self.max_command, low=0.0, low_open=True)
        check_number(where, f"{key}.max_angular_command", self.max_angular_command, low=0.0,
                     low_open=True)


class GovernedCommand(typing.NamedTuple):
    """What :func:`event_level_law` finds (entries of the scalar type of its inputs)."""
    V_WT: list
    """The shaped command [ω; v], world, 6 scalars."""
    event_level: float
    """0 none, 1 suggested, 2 restricted, 3 prohibited (:class:`EventLevel`)."""
    speed_limit: typing.Any
    """The translational speed cap in force, m/s (a scalar of the input type)."""
    nearest: int
    """Index of the nearest known object; −1 with none (or a hostile pose)."""


_EPS_LATERAL = 1e-6
"""m: an object less than this off the approach axis has no sideways direction."""


def event_level_law(V_WT_commanded, X_WT, p_WObjects, suggestion_active,
                    p: EventLevelParams) -> GovernedCommand:
    """The law of :class:`EventLevelGovernor`, any scalar type (float or AutoDiffXd).

    Args:
        V_WT_commanded: [ω; v] (6), world. X_WT: [qw, qx, qy, qz, x, y, z] of the TCP.
        p_WObjects: 3n object positions (a non-finite coordinate: that object is ignored).
        suggestion_active: a scalar (≥ 0.5: a suggestion is on offer), or None.
        p: the parameters (checked).
    """
    command = _scalars(V_WT_commanded)
    pose = _scalars(X_WT)
    objects = _scalars(p_WObjects)
    suggested = (suggestion_active is not None and math.isfinite(_value(suggestion_active))
                 and _value(suggestion_active) >= 0.5)
    floor = float(EventLevel.SUGGESTED if suggested else EventLevel.NONE)

    pose_values = [_value(c) for c in pose]
    q2 = sum(c * c for c in pose_values[:4]) if all(map(math.isfinite, pose_values)) else 0.0
    if not q2 > 1e-12:  # no pose (or no orientation): no motion
        return GovernedCommand([0.0] * 6, float(EventLevel.PROHIBITED), 0.0, -1)
    qn = _sqrt(_dot4(pose[:4]))
    w, x, y, z = [c / qn for c in pose[:4]]
    p_T = pose[4:7]
    a = [2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y)]

    nearest, d2_min = -1, math.inf
    for i in range(len(objects) // 3):
        o = [_value(c) for c in objects[3 * i:3 * i + 3]]
        if not all(map(math.isfinite, o)):
            continue
        d2 = sum((oc - _value(tc)) ** 2 for oc, tc in zip(o, p_T))
        if d2 < d2_min:
            nearest, d2_min = i, d2

    cap = p.proximity.free_speed
    level = EventLevel.NONE
    values = [_value(c) for c in command]
    w2, v2 = _dot(values[:3], values[:3]), _dot(values[3:], values[3:])
    hostile = (not (math.isfinite(w2) and math.isfinite(v2)) or v2 > p.max_command ** 2
               or w2 > p.max_angular_command ** 2)
    omega, v = ([0.0] * 3, [0.0] * 3) if hostile else (command[:3], command[3:])
    if nearest >= 0:
        r = _sub(objects[3 * nearest:3 * nearest + 3], p_T)
        d = _sqrt(_dot(r, r))
        d_value = math.sqrt(d2_min)
        if p.proximity.enabled and d_value < p.proximity.outer_radius_m:
            q = p.proximity
            rise = (d - q.radius_m) / (q.outer_radius_m - q.radius_m) \
                if d_value > q.radius_m else 0.0
            cap = q.speed + (q.free_speed - q.speed) * rise
        if d_value < p.restricted.radius_m:
            prohibited = d_value < p.prohibited.radius_m
            level = EventLevel.PROHIBITED if prohibited else EventLevel.RESTRICTED
            lateral = _sub(r, _scale(a, _dot(r, a)))
            lateral2 = _dot(lateral, lateral)
            if _value(lateral2) > _EPS_LATERAL ** 2:
                u = _scale(lateral, 1.0 / _sqrt(lateral2))
                s = _dot(v, u)
                if _value(s) > 0.0:  # sideways toward the object
                    k = 1.0 if prohibited else p.restricted.resistance
                    v = _sub(v, _scale(u, k * s))
    speed2 = _dot(v, v)
    if _value(speed2) > _value(cap) ** 2:
        v = _scale(v, cap / _sqrt(speed2))
    return GovernedCommand(list(omega) + list(v), float(max(level, floor)), cap, nearest)


def _value(x) -> float:
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def _scalars(a) -> list:
    return a.tolist() if isinstance(a, np.ndarray) else list(a)


def _sqrt(x):
    return math.sqrt(x) if isinstance(x, float) else sqrt(x)


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _dot4(q):
    return q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]


def _scale(a, k):
    return [a[0] * k, a[1] * k, a[2] * k]


def _sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


@TemplateSystem.define("EventLevelGovernor_", T_list=[float, AutoDiffXd])
def EventLevelGovernor_(T):

    class Impl(LeafSystem_[T]):
        """Shapes the commanded TCP velocity near known objects: UCF-MANUS event levels B
        and C and object-proximity velocity reduction (Ding et al., Machines 2025, §4,
        §4.3.2), between the planner's command and the arm kernel's input.

        .. pydrake_system::

            name: EventLevelGovernor
            input_ports:
            - V_WT_commanded
            - X_WT
            - p_WObjects
            - suggestion_active (optional)
            output_ports:
            - V_WT
            - event_level
            - speed_limit

        ``V_WT_commanded`` = [ω; v] (world), ``X_WT`` = [qw, qx, qy, qz, x, y, z] (the TCP
        as the kernel outputs it), ``p_WObjects`` the n known objects' positions (e.g. grasp
        points; an object with a non-finite coordinate is unknown and ignored). With p_T the
        TCP position, a the TCP frame's z axis (the hand's approach axis, from the
        quaternion), the nearest known object O (3-D distance; ties: the first) at
        r = p_O − p_T, d = ‖r‖, and its sideways direction u = r_⊥/‖r_⊥‖,
        r_⊥ = r − (r·a) a, s = v·u::

            v ← v − s u          if d < r_C and s > 0             (level C, prohibited)
            v ← v − k_B s u      if r_C ≤ d < r_B and s > 0       (level B, restricted)
            c = v_near + (v_free − v_near) · clip((d − r_p)/(R_p − r_p), 0, 1)
            v ← v · min(1, c/‖v‖)                              (proximity reduction)
            V_WT = [ω; v]                                      (rotation unaffected)

        k_B = ``restricted.resistance``, r_B, r_C the restricted and prohibited radii, r_p,
        R_p, v_near, v_free the ``proximity`` radius, outer radius, speed and free speed;
        with proximity disabled, or no known object, c = v_free. ``speed_limit`` is c.
        Motion along the approach axis (enveloping the object: s = 0), away from the object
        (s ≤ 0) and sideways past it is never reduced by the levels (only by the cap). An
        object less than 1 µm off the approach axis has no sideways direction: nothing is
        resisted. Only the nearest object shapes the command. The objects are points (3-D
        distance: a sphere around each), so an object in the hand must be given as unknown
        (NaN) or the governor will hold the carrying speed at v_near, at level C.

        ``event_level`` is the zone the TCP is in, whether or not the command is being
        resisted (so the warning does not flicker with a noisy decoded command): 3 (C)
        within r_C of the nearest object, 2 (B) within r_B, else 1 (A) while the optional
        ``suggestion_active`` is ≥ 0.5 (unconnected: never), else 0. The kernel's workspace
        walls (:class:`VirtualEnvironment`, the shaping of eq. D6 in the
        :class:`DesiredPoseIntegrator`) are level C as well; this output does not report
        them (the kernel's ``active_walls`` does).

        Hostile input: a non-finite command, or one faster than ``max_command`` /
        ``max_angular_command``, gives a zero ``V_WT`` (levels and cap still reported);
        a non-finite pose or a zero quaternion gives a zero ``V_WT``, level 3 and a cap of
        0. The law is direct feedthrough (one evaluation per input change, in a cache entry
        the three outputs share) and supports AutoDiffXd: the cap's ramp is linear in d,
        the projections linear in v.
        """

        def _construct(self, n_objects: int, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = params if params is not None else EventLevelParams()
            params.check("EventLevelGovernor", "params")
            if isinstance(n_objects, bool) or not isinstance(n_objects, (int, np.integer)) \
                    or n_objects < 1:
                raise ScenarioError(f"EventLevelGovernor: n_objects: expected an integer "
                                    f">= 1, got {n_objects!r}")
            self._n, self._params = int(n_objects), params
            self._command = self.DeclareVectorInputPort(name="V_WT_commanded", size=6)
            self._pose = self.DeclareVectorInputPort(name="X_WT", size=7)
            self._objects = self.DeclareVectorInputPort(name="p_WObjects", size=3 * self._n)
            self._suggestion = self.DeclareVectorInputPort(name="suggestion_active", size=1)
            self._law = self.DeclareCacheEntry(
                description="event_level_law",
                value_producer=ValueProducer(allocate=lambda: AbstractValue.Make(None),
                                             calc=self._calc_law),
                prerequisites_of_calc={self.input_port_ticket(port.get_index()) for port in
                                       (self._command, self._pose, self._objects,
                                        self._suggestion)})
            prerequisites = {self._law.ticket()}
            self._V = self.DeclareVectorOutputPort(
                name="V_WT", size=6, calc=self._calc_V, prerequisites_of_calc=prerequisites)
            self._level = self.DeclareVectorOutputPort(
                name="event_level", size=1, calc=self._calc_level,
                prerequisites_of_calc=prerequisites)
            self._cap = self.DeclareVectorOutputPort(
                name="speed_limit", size=1, calc=self._calc_cap,
                prerequisites_of_calc=prerequisites)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._n, other._params, converter=converter)

        @property
        def n_objects(self) -> int:
            return self._n

        def get_input_port_V_WT_commanded(self):
            return self._command

        def get_input_port_X_WT(self):
            return self._pose

        def get_input_port_p_WObjects(self):
            return self._objects

        def get_input_port_suggestion_active(self):
            return self._suggestion

        def get_output_port_V_WT(self):
            return self._V

        def get_output_port_event_level(self):
            return self._level

        def get_output_port_speed_limit(self):
            return self._cap

        def _calc_law(self, context, value):
            suggestion = (self._suggestion.Eval(context)[0]
                          if self._suggestion.HasValue(context) else None)
            value.set_value(event_level_law(
                self._command.Eval(context), self._pose.Eval(context),
                self._objects.Eval(context), suggestion, self._params))

        def _calc_V(self, context, output):
            output.SetFromVector(np.array(self._law.Eval(context).V_WT, dtype=object
                                          if T is AutoDiffXd else float))

        def _calc_level(self, context, output):
            output.SetFromVector([self._law.Eval(context).event_level])

        def _calc_cap(self, context, output):
            output.SetFromVector(np.array([self._law.Eval(context).speed_limit],
                                          dtype=object if T is AutoDiffXd else float))

    return Impl


EventLevelGovernor = EventLevelGovernor_[None]
