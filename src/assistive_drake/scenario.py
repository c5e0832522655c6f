"""The scenario schema: what every scenario file has, as a frozen dataclass (:class:`Scenario`).

A scenario says which models make up the scene (Drake model directives), how the plant is
configured, what drives each model instance, the faults, and how long to simulate and what to
record; a diagram's schema derives from :class:`Scenario` and adds its own keys. Reading the
files (``base:`` merging, the typed load) is :mod:`assistive_drake.scenario_files`;
:func:`check_scenario` is the value check every scenario takes. A loaded scenario is never
changed: derive another with ``dataclasses.replace``.
"""


# No `from __future__ import annotations` here: yaml_load_typed reads the real field types.
import dataclasses
import typing
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig

from .drivers import Drivers
from .safety import FaultConfig, JointHealthParams, check_faults
from .bottle import BOTTLE_FILL_MASS_KG
from .resources import resolve_url
from .validation import ScenarioError, check_choice, check_number

__all__ = [
    "BottleConfig", "RecordingConfig", "Scenario", "ScenarioError", "SimulationConfig",
    "check_scenario",
]



@dataclasses.dataclass(frozen=True)
class SimulationConfig:
    duration: float = 10.0
    """Simulated time in seconds."""
    seed: int = 0
    """Seed of every random generator of the run (a run is reproducible bit for bit)."""
    target_realtime_rate: float = 0.0
    """0 runs as fast as possible; 1 paces the simulation to wall-clock time."""


@dataclasses.dataclass(frozen=True)
class RecordingConfig:
    html: bool = True
    """Record the run in Meshcat and write it as a self-contained HTML replay."""
    publish_period: float = 0.04
    """Seconds between recorded animation frames."""


@dataclasses.dataclass(frozen=True)
class BottleConfig:
    model_instance: str = "bottle"
    """Name of the bottle's model instance in the directives."""
    fill: str = "half"
    """``empty``, ``half`` or ``full`` (0.05, 0.30, 0.55 kg; 0.5 L bottle)."""


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=0.001, discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback")


@dataclasses.dataclass(frozen=True)
class Scenario:
    name: str = ""
    """Defaults to the file's stem (``drinking`` for ``drinking.scenario.yaml``)."""
    description: str = ""
    diagram: str = ""
    """Required: the diagram that defines the schema and wires it
    (:func:`assistive_drake.scenario_files.available_diagrams`: ``assisted_task``, ``reach``,
    ``grasp``, ...)."""
    directives: typing.List[ModelDirective] = dataclasses.field(default_factory=list)
    plant_config: MultibodyPlantConfig = dataclasses.field(
        default_factory=_default_plant_config)
    drivers: Drivers = dataclasses.field(default_factory=Drivers)
    """What drives each model instance (the station's drivers, DESIGN §2)."""
    bottle: BottleConfig = dataclasses.field(default_factory=BottleConfig)
    simulation: SimulationConfig = dataclasses.field(default_factory=SimulationConfig)
    recording: RecordingConfig = dataclasses.field(default_factory=RecordingConfig)
    faults: typing.List[FaultConfig] = dataclasses.field(default_factory=list)
    """Faults to inject into the arm (:mod:`assistive_drake.safety`: encoder freeze or
    offset, actuator limp or torque loss)."""
    health: typing.Optional[JointHealthParams] = None
    """The arm's joint health monitor in the station (none: no monitor)."""
    source: str = ""
    """Path of the file it was loaded from (set by
    :func:`~assistive_drake.scenario_files.load_scenario`, not in the file)."""

    def rng(self) -> np.random.Generator:
        """The run's random generator, seeded by ``simulation.seed``."""
        return np.random.default_rng(self.simulation.seed)


def check_scenario(s: Scenario, where: str) -> None:
    """The value checks every scenario takes (one-line ScenarioError), whatever its diagram."""
    check_number(where, "simulation.duration", s.simulation.duration, low=0.0, low_open=True)
    check_number(where, "simulation.target_realtime_rate", s.simulation.target_realtime_rate,
                 low=0.0)
    check_number(where, "recording.publish_period", s.recording.publish_period,
                 low=0.0, low_open=True)
    check_faults(s.faults, where)
    if s.health is not None:
        s.health.check(where, "health")
    pc = s.plant_config
    check_number(where, "plant_config.time_step", pc.time_step, low=0.0, low_open=True,
                 high=0.1)
    check_choice(where, "plant_config.discrete_contact_approximation",
                 pc.discrete_contact_approximation, ("sap", "tamsi", "similar", "lagged"))
    check_choice(where, "plant_config.contact_model", pc.contact_model,
                 ("point", "hydroelastic", "hydroelastic_with_fallback"))
    check_choice(where, "bottle.fill", s.bottle.fill, tuple(BOTTLE_FILL_MASS_KG))
    s.drivers.check(where)
    if not s.directives:
        raise ScenarioError(f"{where}: directives: expected at least one model directive")
    _check_directive_files(s.directives, where, Path(where).parent)


def _check_directive_files(directives, where: str, base_dir: Path) -> None:
    for i, d in enumerate(directives):
        for kind in ("add_model", "add_directives"):
            item = getattr(d, kind)
            if item is None:
                continue
            key = f"directives[{i}].{kind}.file"
            if not item.file:
                raise ScenarioError(f"{where}: {key}: expected a model file URL")
            try:
                path = resolve_url(item.file, base_dir)
            except FileNotFoundError as e:
                raise ScenarioError(f"{where}: {key}: {e} in '{item.file}'") from None
            if not path.is_file():
                raise ScenarioError(
                    f"{where}: {key}: model file '{item.file}' not found (looked at {path})")
        add_model = d.add_model
        if add_model is not None:
            for joint, value in add_model.default_joint_positions.items():
                values = np.asarray(value, dtype=float).ravel()
                if not np.all(np.isfinite(values)):
                    raise ScenarioError(
                        f"{where}: directives[{i}].add_model.default_joint_positions.{joint}: "
                        f"expected finite numbers, got {values.tolist()}")

