"""A scenario's ``faults:`` list: the fault kinds, one entry's fields, their checks, and the
parameter through which a fault system reads its faults from the context."""

# No `from __future__ import annotations`: the typed loader reads the real field types.
import dataclasses
import typing

from pydrake.common.value import Value

from ..validation import ScenarioError, check_choice, check_number

__all__ = ["ACTUATOR_KINDS", "ARM_KINDS", "ENCODER_KINDS", "FAULT_KINDS", "FaultConfig",
           "FaultsParameter", "SYSTEM_OF_KIND", "check_applied", "check_faults"]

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


class FaultsParameter:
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
