"""``hmi:`` of a scenario file: which human–machine interface drives the diagram.

Exactly one kind: ``participant`` (simulated intracortical participant + Kalman decoder + LDA
trigger from a decoder file), ``ideal`` (the participant's intention itself), ``scripted``, ``switch`` (sip-and-puff), ``voice`` (fuzzy
command interpreter) or ``udp`` (a real decoder or joystick process over the network).
:func:`assistive_drake.parts.add_hmi` adds it.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import typing

from .drivers.common import one_kind
from .hmi import (FuzzyParams, ParticipantParams, SimulatedParticipantParams, SwitchParams,
                  UdpHmiParams)
from .validation import ScenarioError, check_number

__all__ = ["HmiConfig", "IdealHmi", "ParticipantHmi", "ScriptedHmi", "ScriptedHmiEntry"]


@dataclasses.dataclass(frozen=True)
class ParticipantHmi:
    decoder: str = ""
    """The decoder file (``assistive-drake calibrate``), a path relative to the scenario file
    or absolute; required."""
    steady_state: bool = False
    """Use the Kalman filter's steady-state gain (DARE) instead of the full filter."""
    participant: typing.Optional[SimulatedParticipantParams] = None
    """The participant; default: the one the decoder was calibrated on."""
    retry_after_s: typing.Optional[float] = None
    """Sets the participant's ``intent.retry_after_s`` (a stuck hand: back off and try
    again after this long; 0: never); None: the participant's own."""


@dataclasses.dataclass(frozen=True)
class IdealHmi:
    """The simulated participant's intention itself, without neurons or decoder: an ideal
    HMI that commands exactly what the participant means (the scripted reference of a
    task)."""
    intent: ParticipantParams = dataclasses.field(default_factory=ParticipantParams)
    dims: int = 2
    """Velocity components passed on: 2 (x, y) or 3."""


@dataclasses.dataclass(frozen=True)
class ScriptedHmiEntry:
    t: float = 0.0
    velocity: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0])
    trigger: bool = False


@dataclasses.dataclass(frozen=True)
class ScriptedHmi:
    entries: typing.List[ScriptedHmiEntry] = dataclasses.field(default_factory=list)
    bin_s: float = 0.02


@dataclasses.dataclass(frozen=True)
class HmiConfig:
    participant: typing.Optional[ParticipantHmi] = None
    ideal: typing.Optional[IdealHmi] = None
    scripted: typing.Optional[ScriptedHmi] = None
    switch: typing.Optional[SwitchParams] = None
    voice: typing.Optional[FuzzyParams] = None
    udp: typing.Optional[UdpHmiParams] = None

    KINDS = ("participant", "ideal", "scripted", "switch", "voice", "udp")

    def kind(self, where: str = "", key: str = "hmi") -> str:
        return one_kind(self, self.KINDS, where, key)

    def check(self, where: str, key: str = "hmi") -> None:
        kind = self.kind(where, key)
        if kind == "participant" and self.participant.retry_after_s is not None:
            check_number(where, f"{key}.participant.retry_after_s",
                         self.participant.retry_after_s, low=0.0, high=60.0)
        if kind == "participant" and not self.participant.decoder:
            raise ScenarioError(f"{where}: {key}.participant.decoder: expected the path of a "
                                f"decoder file (assistive-drake calibrate --out FILE)")
        if kind == "ideal":
            if self.ideal.dims not in (2, 3):
                raise ScenarioError(f"{where}: {key}.ideal.dims: expected 2 or 3, got "
                                    f"{self.ideal.dims}")
            self.ideal.intent.check(where, f"{key}.ideal.intent")
        if kind == "scripted":
            dims = {len(e.velocity) for e in self.scripted.entries}
            if not self.scripted.entries or len(dims) != 1 or dims - {2, 3}:
                raise ScenarioError(f"{where}: {key}.scripted.entries: expected at least one "
                                    f"entry, all with 2 or all with 3 velocity components")
            for i, e in enumerate(self.scripted.entries):
                check_number(where, f"{key}.scripted.entries[{i}].t", e.t, low=0.0)
            check_number(where, f"{key}.scripted.bin_s", self.scripted.bin_s, low=0.0,
                         low_open=True)
