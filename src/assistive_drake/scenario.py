"""Typed scenario files: ``diagrams/<name>.scenario.yaml`` → :class:`Scenario`.

A scenario says which models make up the scene (Drake model directives), how the plant is
configured, the parameters of every system, and how long to simulate and what to record.
Files are built into frozen dataclasses by :func:`~assistive_drake.typed_yaml.load_typed`
after a validation pass that turns every mistake (unknown key, wrong type, missing model file,
bad number) into a one-line :class:`ScenarioError` naming the file, the key and what was
expected. A loaded scenario is never changed: derive another with ``dataclasses.replace``.
"""


# No `from __future__ import annotations` here: yaml_load_typed reads the real field types.
import dataclasses
import typing
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load
from pydrake.multibody.parsing import ModelDirective, PackageMap
from pydrake.multibody.plant import MultibodyPlantConfig

from .drivers import Drivers
from .safety import FaultConfig, JointHealthParams, check_faults
from .resources import diagrams_dir, package_xml
from .typed_yaml import load_typed
from .validation import ScenarioError, check_choice, check_number, check_schema

__all__ = [
    "BottleConfig", "RecordingConfig", "Scenario", "ScenarioError", "SimulationConfig",
    "available_scenarios", "load_scenario", "scenario_path",
]

#: Liquid fill of the 0.5 L bottle → total mass in kg (PET shell with cap: 0.05 kg).
BOTTLE_FILL_MASS_KG = {"empty": 0.05, "half": 0.30, "full": 0.55}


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
    """Required: which module of :mod:`assistive_drake.scenarios` defines the schema and
    wires the diagram (``drinking`` → ``assistive_drake/scenarios/drinking.py``)."""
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
    """Path of the file it was loaded from (set by :func:`load_scenario`, not in the file)."""

    def rng(self) -> np.random.Generator:
        """The run's random generator, seeded by ``simulation.seed``."""
        return np.random.default_rng(self.simulation.seed)


_SUFFIX = ".scenario.yaml"


def available_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``diagrams/``."""
    return sorted(p.name[:-len(_SUFFIX)] for p in diagrams_dir().glob("*" + _SUFFIX))


def scenario_path(name_or_path: str | Path) -> Path:
    """The file of a scenario given by name (``drinking``) or by path."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text or Path(text).is_file():
        path = Path(text)
        if not path.is_file():
            raise ScenarioError(f"{path}: scenario file not found")
        return path
    path = diagrams_dir() / f"{text}{_SUFFIX}"
    if not path.is_file():
        known = ", ".join(available_scenarios()) or "none"
        raise ScenarioError(f"unknown scenario '{text}' (known: {known})")
    return path


def _merge(base: dict, over: dict) -> dict:
    """``over`` on top of ``base``: mappings merge key by key, anything else replaces, and a
    key set to null is removed (e.g. ``hand: {cascade: null, hold: {}}``)."""
    out = dict(base)
    for key, value in over.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def _read_raw(path: Path, chain: tuple = ()) -> tuple[dict, bool]:
    """The file's mapping, on top of its ``base:`` scenario's (recursively); and whether a
    base was merged."""
    where = str(path)
    try:
        raw = yaml_load(data=path.read_text())
    except Exception as e:  # the YAML parser's messages span several lines
        first = " ".join(str(e).split())
        raise ScenarioError(f"{where}: not valid YAML: {first}") from None
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: expected a mapping of scenario keys at the top level")
    if "base" not in raw:
        return raw, False
    base = raw.pop("base")
    check_schema(str, base, where, path="base")
    relative = path.parent / base
    try:
        base_path = scenario_path(relative if relative.is_file() else base)
    except ScenarioError as e:
        raise ScenarioError(f"{where}: base: {e}") from None
    if base_path.resolve() in chain + (path.resolve(),):
        raise ScenarioError(f"{where}: base: {base!r} leads back to this file")
    base_raw, _ = _read_raw(base_path, chain + (path.resolve(),))
    for key in ("name", "description"):
        base_raw.pop(key, None)
    return _merge(base_raw, raw), True


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Loads and validates a scenario by name (``"drinking"``) or file path.

    A file may start from another scenario: ``base: drinking`` (a shipped name, or a path
    relative to the file) takes that file's keys and puts this file's on top (mappings
    merge key by key, lists and numbers replace, ``null`` removes a key; relative paths in
    either resolve against this file's folder).

    Raises:
        ScenarioError: one line naming the file, the key and what was expected.
    """
    path = scenario_path(name_or_path)
    where = str(path)
    raw, _ = _read_raw(path)
    if "source" in raw:
        raise ScenarioError(f"{where}: source: set by load_scenario, not allowed in the file")
    if "diagram" not in raw:
        from .scenarios import available_diagrams
        raise ScenarioError(f"{where}: diagram: required (one of "
                            f"{', '.join(available_diagrams())})")
    diagram = raw["diagram"]
    check_schema(str, diagram, where, path="diagram")
    from .scenarios import diagram_module  # the per-diagram modules import this one
    module = diagram_module(diagram, where)
    schema = module.SCHEMA
    check_schema(schema, raw, where, path="")
    try:
        scenario = load_typed(schema, raw)
    except Exception as e:
        raise ScenarioError(f"{where}: {' '.join(str(e).split())}") from None
    name = scenario.name or (path.name[:-len(_SUFFIX)] if path.name.endswith(_SUFFIX)
                             else path.stem)
    scenario = dataclasses.replace(scenario, source=where, name=name)
    _check_values(scenario, where)
    check = getattr(module, "check", None)
    if check is not None:
        check(scenario, where)
    return scenario


def _check_values(s: Scenario, where: str) -> None:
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


def package_map() -> PackageMap:
    """A PackageMap that resolves ``package://assistive_drake/...`` to our models."""
    packages = PackageMap.MakeEmpty()  # no remote packages: nothing is downloaded at run time
    packages.AddPackageXml(str(package_xml()))
    return packages


def resolve_url(url: str, base_dir: Path) -> Path:
    """Resolves ``package://``, ``file://`` or a path relative to ``base_dir``."""
    if url.startswith("package://"):
        package, _, rest = url[len("package://"):].partition("/")
        packages = package_map()
        if not packages.Contains(package):
            raise FileNotFoundError(f"unknown package '{package}' (only assistive_drake's own "
                                    f"models are available, nothing is downloaded)")
        return Path(packages.GetPath(package)) / rest
    if url.startswith("file://"):
        return Path(url[len("file://"):])
    return (base_dir / url).resolve()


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

