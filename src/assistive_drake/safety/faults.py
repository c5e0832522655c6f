"""Fault injection: a scenario's ``faults:`` list, and the systems that put the faults
between the plant and the control kernel (encoders, motors, torque sensors), between the
HMI and the planner (the link) and behind a camera."""

# No `from __future__ import annotations`: the typed loader reads the real field types.
import dataclasses
import typing

import numpy as np
from pydrake.common.value import AbstractValue, Value
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from ..noise import draws_at
from ..validation import ScenarioError, check_choice, check_number

__all__ = ["ActuatorFaults", "CameraBlackout", "EncoderFaults", "FAULT_KINDS", "FaultConfig",
           "HmiLinkFaults", "TorqueSensorFaults", "check_applied", "check_faults"]

ENCODER_KINDS = ("encoder_freeze", "encoder_offset")
ACTUATOR_KINDS = ("actuator_limp", "torque_loss")
ARM_KINDS = ENCODER_KINDS + ACTUATOR_KINDS + ("torque_bias",)
FAULT_KINDS = ARM_KINDS + ("hmi_loss", "camera_blackout")
"""Every fault kind (this module's systems put them in)."""
SYSTEM_OF_KIND = {"encoder_freeze": "encoder_faults", "encoder_offset": "encoder_faults",
                  "actuator_limp": "actuator_faults", "torque_loss": "actuator_faults",
                  "torque_bias": "torque_sensor_faults", "hmi_loss": "hmi_link"}
"""The system (in the station, or for ``hmi_loss`` in the diagram) that applies a kind; a
camera's blackout is ``<camera>_blackout``."""


@dataclasses.dataclass(frozen=True)
class FaultConfig:
    """One entry of ``faults:``: what breaks, where, and when."""
    kind: str = ""
    """``encoder_freeze`` (the joint's encoder reads ``value``, or what it read at ``at``,
    and a zero rate), ``encoder_offset`` (it reads ``value`` rad more), ``actuator_limp``
    (the joint's motor gives no torque), ``torque_loss`` (it gives ``1 − value`` of the
    commanded torque), ``torque_bias`` (its torque sensor reads ``value`` N·m more: what
    the observer and the health monitor see), ``hmi_loss`` (the HMI's packets are lost,
    each with probability ``value``, default all: the planner gets the last one, then,
    after ``timeout_s``, nothing — a stale link), ``camera_blackout`` (``camera`` sees
    black)."""
    joint: typing.Optional[int] = None
    """The arm joint, 0-based (required for the arm's kinds)."""
    at: typing.Optional[float] = None
    """When it starts, s (required)."""
    until: typing.Optional[float] = None
    """When it ends, s (none: for good)."""
    value: typing.Optional[float] = None
    """The frozen reading (rad), the offset (rad), the fraction lost (0..1), the bias
    (N·m) or the packets' loss probability (0..1)."""
    camera: str = ""
    """``camera_blackout``: the camera (a ``drivers.cameras`` name; empty: every one)."""
    timeout_s: float = 0.25
    """``hmi_loss``: how long the last packet is still used, s."""

    def active(self, t: float) -> bool:
        return self.at <= t and (self.until is None or t < self.until)

    @property
    def has_joint(self) -> bool:
        """Whether the kind breaks one arm joint (and so needs ``joint``)."""
        return self.kind in ARM_KINDS


def check_faults(faults: list, where: str, n_joints: typing.Optional[int] = None) -> None:
    """One-line :class:`ScenarioError` for a malformed ``faults:`` entry (``n_joints``: the
    arm's, once the station knows it)."""
    for i, f in enumerate(faults):
        key = f"faults[{i}]"
        check_choice(where, f"{key}.kind", f.kind, FAULT_KINDS)
        if f.at is None:
            raise ScenarioError(f"{where}: {key}.at: {f.kind} needs the time it starts, s")
        if f.has_joint and f.joint is None:
            raise ScenarioError(f"{where}: {key}.joint: {f.kind} needs the arm joint it "
                                f"breaks (0-based)")
        if not f.has_joint and f.joint is not None:
            raise ScenarioError(f"{where}: {key}.joint: {f.kind} breaks no arm joint")
        if f.joint is not None and (isinstance(f.joint, bool) or f.joint < 0):
            raise ScenarioError(f"{where}: {key}.joint: expected a joint index >= 0, got "
                                f"{f.joint}")
        if n_joints is not None and f.joint is not None and f.joint >= n_joints:
            raise ScenarioError(f"{where}: {key}.joint: expected 0..{n_joints - 1} (the arm's "
                                f"joints), got {f.joint}")
        check_number(where, f"{key}.at", f.at, low=0.0)
        if f.until is not None:
            check_number(where, f"{key}.until", f.until, low=f.at, low_open=True)
        if f.kind in ("encoder_offset", "torque_loss", "torque_bias") and f.value is None:
            raise ScenarioError(f"{where}: {key}.value: {f.kind} needs a value")
        if f.value is not None:
            if f.kind in ("torque_loss", "hmi_loss"):
                check_number(where, f"{key}.value", f.value, low=0.0, high=1.0)
            elif f.kind in ("actuator_limp", "camera_blackout"):
                raise ScenarioError(f"{where}: {key}.value: {f.kind} takes no value")
            else:
                check_number(where, f"{key}.value", f.value)
        if f.camera and f.kind != "camera_blackout":
            raise ScenarioError(f"{where}: {key}.camera: only camera_blackout names a camera")
        check_number(where, f"{key}.timeout_s", f.timeout_s, low=0.0)


def check_applied(faults: list, diagram, station_diagram, where: str) -> None:
    """One-line :class:`ScenarioError` for a fault the built diagram has nowhere to put
    (no HMI, no such camera, an arm without the kernel): never a run without its fault."""
    for i, f in enumerate(faults):
        if f.kind == "camera_blackout":
            names = [f"{f.camera}_blackout"] if f.camera else []
            if not f.camera and not any(s.get_name().endswith("_blackout")
                                        for s in station_diagram.GetSystems()):
                names = ["(a camera)"]
        else:
            names = [SYSTEM_OF_KIND[f.kind]]
        owner = diagram if f.kind == "hmi_loss" else station_diagram
        missing = [n for n in names if not owner.HasSubsystemNamed(n)]
        if missing:
            what = {"hmi_loss": "an HMI (the assisted-task diagrams)",
                    "camera_blackout": f"the camera {f.camera!r}" if f.camera else "a camera"
                    }.get(f.kind, "the arm's control kernel (drivers.arm.kernel)")
            raise ScenarioError(f"{where}: faults[{i}]: {f.kind} needs {what}; this "
                                f"diagram has none")


class _FaultsParameter:
    """The faults of one family as an abstract parameter of the context (the constructor's
    list by default): the same diagram runs another fault of the family, from a context
    cloned before it starts (a fault matrix shares one prefix per family)."""

    KINDS: tuple = ()

    def _declare_faults(self, faults: list) -> list:
        mine = [f for f in faults if f.kind in self.KINDS]
        self._faults_parameter = self.DeclareAbstractParameter(model_value=Value[object](mine))
        return mine

    def faults(self, context) -> list:
        """The faults this system applies in ``context``."""
        return context.get_abstract_parameter(self._faults_parameter).get_value()

    def set_faults(self, context, faults: list) -> None:
        """Applies ``faults`` (those of this system's kinds) in ``context``, in place of the
        constructor's; a system with state per fault keeps their number."""
        mine = [f for f in faults if f.kind in self.KINDS]
        self._check_count(mine)
        context.get_mutable_abstract_parameter(self._faults_parameter).set_value(mine)

    def _check_count(self, faults: list) -> None:
        pass


class EncoderFaults(_FaultsParameter, LeafSystem):
    """The arm's encoders with faults: the true state in, what the controller reads out.

    .. pydrake_system::

        name: EncoderFaults
        input_ports:
        - state
        output_ports:
        - encoder_state

    While an ``encoder_freeze`` is active its joint reads its frozen value and a zero rate;
    an ``encoder_offset`` adds its value. The frozen value is the fault's ``value`` or the
    reading of the last step before ``at`` (kept in the state, updated every ``period``).
    """

    KINDS = ENCODER_KINDS

    def __init__(self, faults: list, n_joints: int, period: float):
        LeafSystem.__init__(self)
        self._count = len(self._declare_faults(faults))
        self._n = n_joints
        self._state = self.DeclareVectorInputPort(name="state", size=2 * n_joints)
        self._held = self.DeclareDiscreteState(num_state_variables=max(1, self._count))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._hold)
        self.DeclareVectorOutputPort(name="encoder_state", size=2 * n_joints, calc=self._calc)

    def get_input_port_state(self):
        return self._state

    def get_output_port_encoder_state(self):
        return self.GetOutputPort("encoder_state")

    def _check_count(self, faults: list) -> None:
        if len(faults) != self._count:
            raise ValueError(f"EncoderFaults: built for {self._count} encoder faults, got "
                             f"{len(faults)}")

    def _hold(self, context, discrete_state):
        t, x = context.get_time(), self._state.Eval(context)
        held = context.get_discrete_state(self._held).value().copy()
        for i, f in enumerate(self.faults(context)):
            if t < f.at:
                held[i] = x[f.joint]
        discrete_state.get_mutable_vector(self._held).SetFromVector(held)

    def _calc(self, context, output):
        t, x = context.get_time(), self._state.Eval(context).copy()
        held = context.get_discrete_state(self._held).value()
        for i, f in enumerate(self.faults(context)):
            if not f.active(t):
                continue
            if f.kind == "encoder_freeze":
                x[f.joint] = held[i] if f.value is None else f.value
                x[self._n + f.joint] = 0.0
            else:
                x[f.joint] += f.value
        output.SetFromVector(x)


class ActuatorFaults(_FaultsParameter, LeafSystem):
    """The arm's motors with faults: the commanded torque in, what the joints get out.

    .. pydrake_system::

        name: ActuatorFaults
        input_ports:
        - commanded
        output_ports:
        - applied

    While an ``actuator_limp`` is active its joint gets no torque; a ``torque_loss`` scales
    it by 1 − value (actuation order = the arm's joint order).
    """

    KINDS = ACTUATOR_KINDS

    def __init__(self, faults: list, n_joints: int):
        LeafSystem.__init__(self)
        self._declare_faults(faults)
        self._commanded = self.DeclareVectorInputPort(name="commanded", size=n_joints)
        self.DeclareVectorOutputPort(name="applied", size=n_joints, calc=self._calc)

    def get_input_port_commanded(self):
        return self._commanded

    def get_output_port_applied(self):
        return self.GetOutputPort("applied")

    def _calc(self, context, output):
        t, u = context.get_time(), self._commanded.Eval(context).copy()
        for f in self.faults(context):
            if f.active(t):
                u[f.joint] *= 0.0 if f.kind == "actuator_limp" else 1.0 - f.value
        output.SetFromVector(u)


class TorqueSensorFaults(_FaultsParameter, LeafSystem):
    """The arm's joint-torque sensors with faults: the applied torque in, the reading out.

    .. pydrake_system::

        name: TorqueSensorFaults
        input_ports:
        - applied
        output_ports:
        - measured

    While a ``torque_bias`` is active its joint reads ``value`` N·m more (actuation order).
    """

    KINDS = ("torque_bias",)

    def __init__(self, faults: list, n_joints: int):
        LeafSystem.__init__(self)
        self._declare_faults(faults)
        self._applied = self.DeclareVectorInputPort(name="applied", size=n_joints)
        self.DeclareVectorOutputPort(name="measured", size=n_joints, calc=self._calc)

    def get_input_port_applied(self):
        return self._applied

    def get_output_port_measured(self):
        return self.GetOutputPort("measured")

    def _calc(self, context, output):
        t, u = context.get_time(), self._applied.Eval(context).copy()
        for f in self.faults(context):
            if f.active(t):
                u[f.joint] += f.value
        output.SetFromVector(u)


class HmiLinkFaults(LeafSystem):
    """The link from the HMI to the planner, with packet loss.

    .. pydrake_system::

        name: HmiLinkFaults
        input_ports:
        - velocity
        - trigger
        output_ports:
        - velocity
        - trigger
        - stale
        - link_stats

    Every ``period`` the HMI sends one packet (its velocity and trigger). While an
    ``hmi_loss`` is active each is lost with probability ``value`` (default 1: all), a
    draw keyed by (seed, packet number): the same diagram simulated twice loses the same
    packets. The planner gets the last packet that came through while it is
    at most ``timeout_s`` old, and after that zero velocity, no trigger and ``stale`` 1
    (the receiver's rule: a stale link stops the arm). ``link_stats``: [packets lost,
    periods stale].
    """

    def __init__(self, faults: list, dims: int, period: float, seed: int = 0):
        super().__init__()
        self._faults = [f for f in faults if f.kind == "hmi_loss"]
        self._timeout = min(f.timeout_s for f in self._faults) if self._faults else 0.25
        self._dims, self._seed, self._period = dims, int(seed), float(period)
        self._velocity = self.DeclareVectorInputPort(name="velocity", size=dims)
        self._trigger = self.DeclareVectorInputPort(name="trigger", size=1)
        # [last velocity (dims), last trigger, time of the last packet, stale now,
        #  packets lost, periods stale]
        self._x = self.DeclareDiscreteState(dims + 5)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._receive)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._receive)
        d = dims
        for name, size, calc in (("velocity", d, lambda x: x[:d] * (1.0 - x[d + 2])),
                                 ("trigger", 1, lambda x: x[d:d + 1] * (1.0 - x[d + 2])),
                                 ("stale", 1, lambda x: x[d + 2:d + 3]),
                                 ("link_stats", 2, lambda x: x[d + 3:d + 5])):
            self.DeclareVectorOutputPort(
                name=name, size=size, prerequisites_of_calc={self.xd_ticket()},
                calc=lambda context, out, calc=calc: out.SetFromVector(
                    calc(context.get_discrete_state(self._x).value())))

    def get_input_port_velocity(self):
        return self._velocity

    def get_input_port_trigger(self):
        return self._trigger

    def get_output_port_velocity(self):
        return self.GetOutputPort("velocity")

    def get_output_port_trigger(self):
        return self.GetOutputPort("trigger")

    def get_output_port_stale(self):
        return self.GetOutputPort("stale")

    def get_output_port_link_stats(self):
        return self.GetOutputPort("link_stats")

    def _receive(self, context, discrete_state):
        d, t = self._dims, context.get_time()
        x = context.get_discrete_state(self._x).value().copy()
        packet = int(round(t / self._period))
        if any(f.active(t) and draws_at(self._seed, packet).random()
               < (1.0 if f.value is None else f.value) for f in self._faults):
            x[d + 3] += 1
        else:
            x[:d], x[d], x[d + 1] = self._velocity.Eval(context), \
                self._trigger.Eval(context)[0], t
        x[d + 2] = 1.0 if t - x[d + 1] > self._timeout else 0.0
        x[d + 4] += x[d + 2]
        discrete_state.get_mutable_vector(self._x).SetFromVector(x)


class CameraBlackout(LeafSystem):
    """A camera's image with a blackout: while a ``camera_blackout`` is active the image is
    black (RGB 0, opaque), the same size.

    .. pydrake_system::

        name: CameraBlackout
        input_ports:
        - image
        output_ports:
        - image
    """

    def __init__(self, faults: list):
        super().__init__()
        self._faults = list(faults)
        self._image = self.DeclareAbstractInputPort("image", AbstractValue.Make(ImageRgba8U()))
        self.DeclareAbstractOutputPort("image", lambda: AbstractValue.Make(ImageRgba8U()),
                                       self._calc)

    def get_input_port_image(self):
        return self._image

    def get_output_port_image(self):
        return self.get_output_port(0)

    def _calc(self, context, output):
        image = self._image.Eval(context)
        if not any(f.active(context.get_time()) for f in self._faults):
            output.set_value(image)
            return
        black = ImageRgba8U(image.width(), image.height())
        black.mutable_data[:, :, 3] = 255
        output.set_value(black)
