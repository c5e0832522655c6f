"""Monte Carlo studies: many trials of a task scenario over a grid of conditions, on Dask.

A study file (``diagrams/<name>.study.yaml``, typed like a scenario) names the scenario and
the grid — assistance on/off, the HMI kind, the participant's well-tuned units, modulation
depth and visual delay — and how many trials each cell runs (the participant's recording
sessions ``first_seed`` …). :func:`run_study` runs them on Dask distributed (an in-process
``LocalCluster`` of worker processes, or an existing scheduler) and appends each finished
trial at once to ``trials.jsonl``; ``resume`` skips the trials already there, a trial that
raises becomes a ``failed`` line, and a trial whose worker died is retried once.

A cell whose participant differs from the one the scenario's decoder file was calibrated on
(other units, depth) gets its own decoder: calibrated once per cell (and per dimension:
assistance off drives in 3-D) before its trials, kept in ``decoders/`` beside the results.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import hashlib
import itertools
import json
import logging
import time
import typing
from pathlib import Path

from tqdm.auto import tqdm

from .. import __version__
from ..allocator import active_allocator
from ..build import build_diagram
from ..hmi import CalibrationParams, load_decoder, load_profile, profile_path, save_decoder
from ..resources import diagrams_dir
from ..scenario_files import load_scenario, scenario_path
from ..simulate import simulate
from ..tasks import TaskOptions, apply_options
from ..tasks.assistance import assistance_mode, library_of
from ..typed_yaml import load_typed
from ..validation import (ScenarioError, check_choice, check_number, check_schema,
                          read_yaml_mapping)
from .calibration import calibrate

__all__ = ["Study", "StudyGrid", "TrialSpec", "load_study", "read_results", "run_study",
           "run_trial", "study_path", "trial_specs"]

_SUFFIX = ".study.yaml"
#: Metrics every results line keeps (those the scenario's metrics have).
KEYS = ("success", "task_complete", "task_time_s", "phase_times_s", "assistive_fraction",
        "triggers", "ignored_triggers", "grasp_attempts", "failed_grasps", "dropped",
        "knocked_over", "final_mode", "bottle_upright_error_m", "object_tilt_deg",
        "max_wall_penetration_m", "sim_time_s", "assistance", "reach_s", "grasp_lift_s",
        "wrong_object_attempts", "wrong_object_grasps", "objects_pushed",
        "target_pushed_while_aligning", "max_push_m", "user_dominant_fraction",
        "user_share_mean", "path_length_m")


@dataclasses.dataclass(frozen=True)
class StudyGrid:
    """The conditions; a study runs every combination of the non-empty lists."""
    assistance: typing.List[typing.Union[bool, str]] = dataclasses.field(
        default_factory=lambda: [True])
    """true (the assistive planner's skills) and/or false (the trigger only toggles the hand),
    or assistances by name (``manual``, ``skills``, ``blend``, ``hindsight``,
    ``skills+blend``, ``skills+hindsight``); the cells say ``assistance=on|off`` for the
    booleans, the name otherwise."""
    scenario: typing.List[str] = dataclasses.field(default_factory=list)
    """Task scenarios (shipped names or paths relative to the study file; empty: the
    study's ``scenario``): the same conditions in several scenes."""
    hmi: typing.List[str] = dataclasses.field(default_factory=lambda: ["participant"])
    """``participant`` (the simulated BCI) and/or ``ideal`` (its intention itself)."""
    n_tuned: typing.List[int] = dataclasses.field(default_factory=list)
    """Well-tuned units of the participant (empty: the decoder file's participant)."""
    modulation_hz: typing.List[float] = dataclasses.field(default_factory=list)
    """Mean modulation depth of a tuned unit, Hz (empty: the decoder file's)."""
    visual_delay_s: typing.List[float] = dataclasses.field(default_factory=list)
    """How late the participant sees the hand, s (empty: the participant's own)."""
    participant: typing.List[str] = dataclasses.field(default_factory=list)
    """Participant profiles (``participants/<name>.yaml``; empty: the study's
    ``participant``, or the scenario's)."""


@dataclasses.dataclass(frozen=True)
class Study:
    description: str = ""
    scenario: str = "drinking"
    """A shipped scenario or a path (relative to the study file) to a task scenario."""
    grid: StudyGrid = dataclasses.field(default_factory=StudyGrid)
    trials_per_cell: int = 6
    first_seed: int = 0
    """The trials of a cell are the participant's recording sessions first_seed, … ."""
    duration: float = 0.0
    """Simulated seconds per trial at most (0: the scenario's; a trial stops when done)."""
    participant: str = ""
    """The participant profile of every cell (a shipped name or a path relative to the study
    file; empty: the scenario's). A cohort profile draws one participant per seed."""
    calibration_runs: int = 4
    """Closed-loop runs of a cell's calibration (``assistive-drake calibrate --runs``)."""
    name: str = ""
    source: str = ""

    def check(self, where: str) -> None:
        g = self.grid
        for value in g.hmi:
            check_choice(where, "grid.hmi", value, ("participant", "ideal"))
        for key, values, low, high in (("n_tuned", g.n_tuned, 1, 96),
                                       ("modulation_hz", g.modulation_hz, 0.0, 500.0),
                                       ("visual_delay_s", g.visual_delay_s, 0.0, 10.0)):
            for i, value in enumerate(values):
                check_number(where, f"grid.{key}[{i}]", value, low=low, high=high)
        for i, name in enumerate(g.participant + ([self.participant] if self.participant
                                                  else [])):
            try:
                load_profile(name, Path(self.source).parent if self.source else None)
            except ScenarioError as e:
                key = f"grid.participant[{i}]" if i < len(g.participant) else "participant"
                raise ScenarioError(f"{where}: {key}: {e}") from None
        if g.visual_delay_s and (g.participant or self.participant):
            raise ScenarioError(f"{where}: grid.visual_delay_s: not with a participant "
                                f"profile (set visual_delay_s in the profile)")
        for i, value in enumerate(g.assistance):
            assistance_mode(value, where, f"grid.assistance[{i}]")
        for key in ("assistance", "hmi"):
            if not getattr(g, key):
                raise ScenarioError(f"{where}: grid.{key}: expected at least one value")
        check_number(where, "trials_per_cell", self.trials_per_cell, low=1, high=100000)
        check_number(where, "first_seed", self.first_seed, low=0)
        check_number(where, "duration", self.duration, low=0.0, high=3600.0)
        check_number(where, "calibration_runs", self.calibration_runs, low=0, high=20)

    def cells(self) -> list[dict]:
        """The grid's combinations, in a fixed order (each a {condition: value} dict)."""
        axes = [(f.name, getattr(self.grid, f.name)) for f in dataclasses.fields(self.grid)]
        axes = [(k, [_assistance_cell(x) for x in v] if k == "assistance" else v)
                for k, v in axes if v]
        return [dict(zip([k for k, _ in axes], combo))
                for combo in itertools.product(*[v for _, v in axes])]


def _assistance_cell(value) -> str:
    """A cell's name for an assistance: on/off for the booleans, else the name."""
    if isinstance(value, bool):
        return "on" if value else "off"
    return value


@dataclasses.dataclass(frozen=True)
class TrialSpec:
    """One trial: what a worker needs to run it (picklable, no Drake objects)."""
    scenario: str
    cell: tuple
    seed: int
    duration: float
    decoder: str = ""
    """The decoder file calibrated for this cell's participant ('' : the scenario's)."""
    participant: str = ""
    """The study's participant profile ('' : the scenario's; a cell's own wins)."""

    @property
    def key(self) -> str:
        return " ".join([f"{k}={v}" for k, v in self.cell] + [f"seed={self.seed}"])


def study_path(name_or_path: str) -> Path:
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text:
        path = Path(text)
        if not path.is_file():
            raise ScenarioError(f"{path}: study file not found")
        return path
    path = diagrams_dir() / f"{text}{_SUFFIX}"
    if not path.is_file():
        known = sorted(p.name[:-len(_SUFFIX)] for p in diagrams_dir().glob("*" + _SUFFIX))
        raise ScenarioError(f"unknown study {text!r} (known: {', '.join(known) or 'none'})")
    return path


def load_study(name_or_path: str) -> Study:
    """A study file, checked (one-line :class:`ScenarioError` for any mistake)."""
    path = study_path(name_or_path)
    where = str(path)
    raw = read_yaml_mapping(path, "study", ("name", "source"), "load_study")
    check_schema(Study, raw, where, path="")
    study = dataclasses.replace(load_typed(Study, raw), source=where,
                                name=path.name.removesuffix(_SUFFIX).removesuffix(".yaml"))
    study.check(where)
    def resolved(name):  # a path: as the workers will see it
        return (str(profile_path(name, path.parent).resolve())
                if name.endswith((".yaml", ".yml")) else name)
    study = dataclasses.replace(study, participant=resolved(study.participant) if
                                study.participant else "",
                                grid=dataclasses.replace(study.grid, participant=[
                                    resolved(n) for n in study.grid.participant]))
    for i, name in enumerate(study.grid.scenario or [study.scenario]):
        key = f"grid.scenario[{i}]" if study.grid.scenario else "scenario"
        s = load_scenario(_scenario_source(study, name))
        if s.diagram != "assisted_task":
            raise ScenarioError(f"{where}: {key}: a study runs task scenarios (diagram "
                                f"assisted_task: drinking, pick_place, ...), got diagram "
                                f"{s.diagram!r}")
    return study


def _scenario_source(study: Study, name: str = "") -> str:
    name = name or study.scenario
    relative = Path(study.source).parent / name
    return str(relative) if relative.is_file() else name


def _participant(scenario, cell: dict):
    """The cell's participant (SimulatedParticipantParams) and whether it is the decoder
    file's own (None, False for the ideal HMI)."""
    if cell.get("hmi") == "ideal" or scenario.hmi.participant is None:
        return None, False
    c = scenario.hmi.participant
    base_dir = Path(scenario.source).parent
    path = Path(c.decoder) if Path(c.decoder).is_absolute() else base_dir / c.decoder
    params = c.participant or load_decoder(path).participant()
    population = params.population
    if "n_tuned" in cell:
        population = dataclasses.replace(population, n_tuned=int(cell["n_tuned"]))
    if "modulation_hz" in cell:
        population = dataclasses.replace(population, modulation_hz=float(cell["modulation_hz"]))
    changed = population != params.population
    return dataclasses.replace(params, population=population), changed


def _cell_scenario(spec: TrialSpec):
    """The scenario of one trial: the cell's conditions and seed applied (a new object)."""
    cell = dict(spec.cell)
    s = load_scenario(spec.scenario)
    if spec.participant or "participant" in cell:
        s = dataclasses.replace(s, participant=cell.get("participant", spec.participant))
    s = dataclasses.replace(s, simulation=dataclasses.replace(s.simulation, seed=spec.seed),
                            recording=dataclasses.replace(s.recording, html=False))
    participant, _ = _participant(s, cell)
    if participant is not None and s.hmi.participant is not None:
        if "visual_delay_s" in cell:
            participant = dataclasses.replace(participant, intent=dataclasses.replace(
                participant.intent, visual_delay_s=float(cell["visual_delay_s"])))
        hmi = dataclasses.replace(s.hmi.participant, participant=participant)
        if spec.decoder:
            hmi = dataclasses.replace(hmi, decoder=spec.decoder)
        s = dataclasses.replace(s, hmi=dataclasses.replace(s.hmi, participant=hmi))
    s = apply_options(s, TaskOptions(assistance=cell.get("assistance"), hmi=cell.get("hmi")))
    if cell.get("hmi") == "ideal" and "visual_delay_s" in cell:
        ideal = s.hmi.ideal
        s = dataclasses.replace(s, hmi=dataclasses.replace(s.hmi, ideal=dataclasses.replace(
            ideal, intent=dataclasses.replace(ideal.intent,
                                              visual_delay_s=float(cell["visual_delay_s"])))))
    return s


def run_trial(spec: TrialSpec) -> dict:
    """Runs one trial and returns its results line (a ``failed`` line if it raises)."""
    line = {"key": spec.key, "cell": dict(spec.cell), "seed": spec.seed,
            "participant": dict(spec.cell).get("participant", spec.participant) or None,
            "version": __version__, "scenario_hash": _hash(spec.scenario),
            "allocator": active_allocator()}
    start = time.perf_counter()
    try:
        scenario = _cell_scenario(spec)
        result = simulate(build_diagram(scenario), spec.duration or None, progress=False,
                          record=False)
        m = result.metrics
        line.update(status="ok", metrics={k: m.get(k) for k in KEYS if k in m})
    except Exception as e:  # a trial that raises is a result, not the study's end
        text = str(e).strip().splitlines()
        line.update(status="failed", error=f"{type(e).__name__}: {text[0] if text else ''}")
    line["wall_time_s"] = time.perf_counter() - start
    return line


def _hash(scenario: str) -> str:
    try:
        return hashlib.sha256(scenario_path(scenario).read_bytes()).hexdigest()[:12]
    except (OSError, ScenarioError):
        return ""


@dataclasses.dataclass(frozen=True)
class _Calibration:
    """A decoder to calibrate for a cell's participant (picklable)."""
    participant: typing.Any
    dims: int
    runs: int
    path: str


def _calibrate(job: _Calibration) -> str:
    params = CalibrationParams(dims=job.dims, closed_loop_runs=job.runs)
    result = calibrate(params, job.participant)
    tmp = Path(job.path).with_suffix(".tmp.npz")
    save_decoder(tmp, result.decoder, result.trigger,
                 {"participant": job.participant, "calibration": params, "seed": 0,
                  "history": result.history})
    tmp.replace(job.path)
    return job.path


def trial_specs(study: Study, out: Path, trials_per_cell: int | None = None):
    """(trial specs, calibrations they need) of the study, in its order."""
    n = trials_per_cell or study.trials_per_cell
    specs, jobs = [], {}
    for cell in study.cells():
        scenario = _scenario_source(study, cell.get("scenario", ""))
        base = load_scenario(scenario)
        decoder = ""
        participant, changed = _participant(base, cell)
        if changed:
            manual = library_of(assistance_mode(cell.get("assistance", "on"), "cell")) \
                == "manual"
            dims = 3 if manual else 2
            digest = hashlib.sha256(repr((participant, dims, study.calibration_runs))
                                    .encode()).hexdigest()[:12]
            decoder = str((out / "decoders" / f"decoder_{dims}d_{digest}.npz").resolve())
            jobs.setdefault(decoder, _Calibration(participant, dims, study.calibration_runs,
                                                  decoder))
        for seed in range(study.first_seed, study.first_seed + n):
            specs.append(TrialSpec(scenario, tuple(cell.items()), seed, study.duration,
                                   decoder, study.participant))
    return specs, list(jobs.values())


def read_results(path: Path) -> list[dict]:
    """The results lines of ``trials.jsonl`` (a line cut short by a kill is dropped)."""
    lines = []
    if path.is_file():
        for text in path.read_text().splitlines():
            try:
                lines.append(json.loads(text))
            except json.JSONDecodeError:
                continue
    return lines


def run_study(study: Study, out: Path, *, workers: int = 1, scheduler: str | None = None,
              resume: bool = False, trials_per_cell: int | None = None,
              progress: bool = True, trial=None) -> list[dict]:
    """Runs the study's trials on Dask, appending each finished one to ``out/trials.jsonl``;
    returns all its lines. ``resume``: keep the lines already there and run only the rest
    (otherwise an existing file is an error). ``trial``: what runs one
    :class:`TrialSpec` into its line on a worker (default :func:`run_trial`; a wrapper must
    be importable by the workers)."""
    # Dask's distributed takes 1.5 s to import: only a study's run needs it, not the CLI
    # that imports this module to load study files.
    import dask
    from distributed import Client, LocalCluster, as_completed
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = out / "trials.jsonl"
    done = read_results(results)
    if done and not resume:
        raise ScenarioError(f"{results}: exists ({len(done)} trials); --resume to go on, or "
                            f"another --out")
    if resume:  # rewrite without a line a kill may have cut short
        results.write_text("".join(json.dumps(line) + "\n" for line in done))
    specs, jobs = trial_specs(study, out, trials_per_cell)
    seen = {line["key"] for line in done}
    todo = [s for s in specs if s.key not in seen]
    jobs = [j for j in jobs if not Path(j.path).is_file()
            and any(s.decoder == j.path for s in todo)]
    (out / "decoders").mkdir(exist_ok=True)
    if not todo:
        return done
    # A worker that dies takes its trial with it: the scheduler gives the trial one more
    # worker, then reports it (KilledWorker), and the study records it as failed. So that a
    # death counts against the trial that died only, no trial waits on a worker: one is
    # submitted per worker thread, the next when one finishes, and each result is released
    # as soon as it is written (a result still held by a worker that dies later would be
    # computed again, and count as a failure of that trial).
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.WARNING)  # the scheduler's and nanny's INFO lines
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        if scheduler:
            client, cluster = Client(scheduler), None
        else:
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.WARNING)
            client = Client(cluster)
        try:
            if jobs:
                for future in tqdm(as_completed(client.map(_calibrate, jobs, pure=False)),
                                   total=len(jobs), desc="calibrating", disable=not progress):
                    future.result()
            pending, futures = list(reversed(todo)), {}
            running = as_completed()

            def top_up():
                threads = max(1, sum(client.nthreads().values()))
                while pending and len(futures) < threads:
                    spec = pending.pop()
                    future = client.submit(trial or run_trial, spec, pure=False,
                                           key=f"trial-{spec.key}")
                    futures[future] = spec
                    running.add(future)

            top_up()
            with results.open("a") as f:
                for future in tqdm(running, total=len(todo), desc=study.name or "study",
                                   unit="trial", disable=not progress):
                    spec = futures.pop(future)
                    try:
                        line = future.result()
                    except Exception as e:  # the worker died twice
                        line = {"key": spec.key, "cell": dict(spec.cell), "seed": spec.seed,
            "participant": dict(spec.cell).get("participant", spec.participant) or None,
                                "status": "failed",
                                "error": f"{type(e).__name__}: {str(e).splitlines()[0]}"}
                    future.release()
                    f.write(json.dumps(line) + "\n")
                    f.flush()
                    done.append(line)
                    top_up()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
            quiet.setLevel(level)
    return done
