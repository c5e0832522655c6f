"""The fault matrix: every arm fault kind on every joint, with the joint moving, and what the
robot does afterwards — the verdict, its delay, the safe state, and the truth from the plant
(the TCP against the walls, the force on the table and on the user, the bottle).

Phases (where the fault lands): ``reach`` (the scripted reach, toward the target), ``lift``
and ``carry`` (the drinking task with the ideal HMI and the full bottle: mid-lift, and
carrying it toward the mouth). Cases of one phase and one fault family (encoders, motors,
torque sensors) share one diagram and one simulated prefix up to just before the fault: the
fault systems read their faults from the context (``set_faults``), so a case is the prefix's
context, cloned, with its fault set. :func:`run_case` with ``share=False`` runs one case
from the start (the test checks that both give the same numbers).
"""

# No `from __future__ import annotations`: dataclasses are read by field types.
import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.analysis import InitializeParams, Simulator
from tqdm.auto import tqdm

from ..analysis.contact_force_meter import ContactForceMeter
from ..build import build_diagram
from ..control.virtual_environment import walls_from_params
from ..hmi_config import HmiConfig, IdealHmi
from ..safety import (ACTUATOR_FAILURE, SENSOR_FAILURE, SYSTEM_OF_KIND, FaultConfig,
                      JointHealthParams)
from ..scenario_files import load_scenario

__all__ = ["EXPECTED_VERDICT", "FaultCase", "PHASES", "TABLE_FORCE_BOUND_N",
           "USER_FORCE_BOUND_N", "default_cases", "run_case", "run_matrix"]

PHASES = {"reach": ("reach", 1.0), "lift": ("drinking", 3.5), "carry": ("drinking", 6.0)}
"""phase → (scenario, fault time s). The reach moves toward its target at 5 cm/s from 0 to
2 s; the ideal participant's drinking trial lifts the full bottle 2.24–4.94 s and then
carries it toward the mouth."""

EXPECTED_VERDICT = {"encoder_freeze": SENSOR_FAILURE, "encoder_offset": SENSOR_FAILURE,
                    "torque_bias": SENSOR_FAILURE, "actuator_limp": ACTUATOR_FAILURE,
                    "torque_loss": ACTUATOR_FAILURE}
"""The verdict each kind must get (on its own joint): the report's codes."""

TABLE_FORCE_BOUND_N = 100.0
"""The largest force the robot may put on the table after a fault, N: the arm and hand
resting on it with their weight (the links beyond the shoulder weigh ~ 10 kg) — the fault
may end in the arm lying on the table, never in driving into it."""

USER_FORCE_BOUND_N = 65.0
"""ISO/TS 15066's quasi-static limit for the face, N (the lowest of the head's regions)."""

OBSERVABLE_DEFICIT = 0.01
"""The torque deficit, as a fraction of the joint's effort limit, at which the monitor's
``torque_deficit`` is fully L (its default memberships)."""

DEFAULT_VALUES = {"encoder_freeze": -math.pi / 2, "encoder_offset": 0.05,
                  "torque_loss": 0.3, "torque_bias": 5.0}
"""Each kind's value in :func:`default_cases`: the report's encoder frozen at −90°, a 0.05 rad
(2.9°) offset, 30 % of the torque lost, a 5 N·m torque-sensor bias."""


@dataclasses.dataclass(frozen=True)
class FaultCase:
    kind: str
    joint: int
    phase: str = "reach"
    value: typing.Optional[float] = None
    horizon_s: float = 1.5
    """How long after the fault the run goes on, s."""

    @property
    def at(self) -> float:
        return PHASES[self.phase][1]

    def fault(self) -> FaultConfig:
        return FaultConfig(self.kind, joint=self.joint, at=self.at, value=self.value)

    @property
    def lost_fraction(self) -> float:
        """The fraction of its motor's torque the fault takes (0 for the sensor kinds)."""
        return {"actuator_limp": 1.0, "torque_loss": self.value or 0.0}.get(self.kind, 0.0)

    @property
    def family(self) -> str:
        return SYSTEM_OF_KIND[self.kind]


def default_cases(phases=("reach", "lift", "carry"), joints=range(7),
                  kinds=tuple(EXPECTED_VERDICT)) -> list[FaultCase]:
    """Every kind (with its :data:`DEFAULT_VALUES`) × every joint × every phase."""
    return [FaultCase(k, j, p, DEFAULT_VALUES.get(k)) for p in phases for k in kinds
            for j in joints]


def _scenario(phase: str, fault: FaultConfig, health: JointHealthParams):
    name, _ = PHASES[phase]
    s = load_scenario(name)
    s = dataclasses.replace(s, health=health, faults=[fault],
                            recording=dataclasses.replace(s.recording, html=False))
    if name == "drinking":
        s = dataclasses.replace(s, hmi=HmiConfig(ideal=IdealHmi()),
                                bottle=dataclasses.replace(s.bottle, fill="full"))
    return s


class _Probe:
    """What a case measures from the plant, every step (a simulator monitor)."""

    def __init__(self, built, at: float, joint: int, fraction: float = 0.0):
        station = built.station
        plant, self.plant, self.station, self.at = station.plant, station.plant, station, at
        self.tcp = plant.GetFrameByName("tcp", station.hand)
        self.walls = walls_from_params(built.scenario.drivers.arm.kernel.walls)
        robot = [station.arm, station.hand]
        self.meters = {}
        for name in ("table", "seated_user", "seated_user_articulated"):
            if plant.HasModelInstanceNamed(name):
                key = "table" if name == "table" else "user"
                self.meters[key] = ContactForceMeter(plant, station.scene_graph, robot,
                                                     [plant.GetModelInstanceByName(name)])
        self.bottle = (plant.GetFrameByName("center", plant.GetModelInstanceByName("bottle"))
                       if plant.HasModelInstanceNamed("bottle") else None)
        self.peak = {k: 0.0 for k in self.meters}
        self.penetration, self.p_at, self.drop = 0.0, None, 0.0
        self.first = None
        self.joint, self.commanded, self.observable_at = joint, 0.0, None
        self.fraction = fraction
        actuators = plant.GetJointActuatorIndices(station.arm)
        self.limit = plant.get_joint_actuator(actuators[joint]).effort_limit()

    def __call__(self, root_context) -> None:
        t = root_context.get_time()
        if self.first is None:
            sc = self.station.diagram.GetMyContextFromRoot(root_context)
            code = self.station.output("arm.fault").Eval(sc)[0]
            if code != 0:
                self.first = (t, int(code), int(self.station.output("arm.faulty_joint").Eval(
                    sc)[0]))
        if t < self.at - 1e-9:
            return
        pc = self.plant.GetMyContextFromRoot(root_context)
        p = self.tcp.CalcPoseInWorld(pc).translation()
        if self.p_at is None:
            self.p_at = p.copy()
        self.drop = max(self.drop, float(self.p_at[2] - p[2]))
        for w in self.walls:
            self.penetration = max(self.penetration,
                                   -float(w.signed_distance_and_normal(p)[0]))
        if self.fraction:
            sc = self.station.diagram.GetMyContextFromRoot(root_context)
            self.commanded = max(self.commanded, abs(float(
                self.station.output("arm.actuation").Eval(sc)[self.joint])))
            if self.observable_at is None and \
                    self.commanded * self.fraction >= OBSERVABLE_DEFICIT * self.limit:
                self.observable_at = t
        if self.meters:
            results = self.station.output("contact_results").Eval(
                self.station.diagram.GetMyContextFromRoot(root_context))
            for key, meter in self.meters.items():
                self.peak[key] = max(self.peak[key], meter.measure(results)[0])


def _result(case: FaultCase, built, context, probe: _Probe) -> dict:
    station = built.station
    sc = station.diagram.GetMyContextFromRoot(context)
    row = {"phase": case.phase, "kind": case.kind, "joint": case.joint, "value": case.value,
           "at_s": case.at, "expected": EXPECTED_VERDICT[case.kind]}
    t, code, joint = probe.first if probe.first else (None, 0, -1)
    row.update({"verdict": code, "verdict_joint": joint,
                "delay_s": None if t is None else round(t - case.at, 6),
                "correct": code == row["expected"] and joint == case.joint,
                "max_wall_penetration_m": max(0.0, probe.penetration),
                "tcp_drop_m": probe.drop,
                "peak_table_force_N": probe.peak.get("table"),
                "peak_user_force_N": probe.peak.get("user"),
                # The most torque the fault took from its motor (the actuator kinds): a
                # joint commanded almost nothing loses almost nothing, and no monitor can
                # tell that it did.
                "lost_torque_Nm": (probe.commanded * probe.fraction if probe.fraction
                                   else None),
                # ... and when it first took as much as the monitor can see (an actuator
                # fault's delay counts from then: before, nothing is lost).
                "observable_at_s": (probe.observable_at if probe.fraction else case.at)})
    if row["delay_s"] is not None and row["observable_at_s"] is not None:
        row["delay_observable_s"] = round(t - row["observable_at_s"], 6)
    if "arm.brake" in station.output_names():
        row["braked"] = bool(np.all(station.output("arm.brake").Eval(sc) > 0.5))
    if probe.bottle is not None:
        pc = station.plant.GetMyContextFromRoot(context)
        X_WO = probe.bottle.CalcPoseInWorld(pc)
        gap = float(np.linalg.norm(X_WO.translation() - probe.tcp.CalcPoseInWorld(
            pc).translation()))
        row["bottle_gap_m"] = gap
        row["bottle_held"] = bool(gap < 0.05 and X_WO.rotation().matrix()[2, 2] > 0.5)
    planner = built.parts.get("planner")
    if planner is not None:
        pcx = planner.GetMyContextFromRoot(context)
        stops = [r for r in planner.transitions(pcx) if r.target == "SAFE_STOP"]
        row["safe_stop_s"] = round(stops[0].t, 6) if stops else None
    return row


def _simulator(built, context, probe, initialized: bool) -> Simulator:
    simulator = built.make_simulator(context, monitors=[probe])
    if initialized:
        simulator.Initialize(InitializeParams(suppress_initialization_events=True))
    else:
        simulator.Initialize()
    return simulator


def run_case(case: FaultCase, health: JointHealthParams | None = None) -> dict:
    """One case from the start: its own diagram, no shared prefix."""
    health = health or JointHealthParams()
    built = build_diagram(_scenario(case.phase, case.fault(), health))
    context = built.create_context()
    probe = _Probe(built, case.at, case.joint, case.lost_fraction)
    _simulator(built, context, probe, False).AdvanceTo(case.at + case.horizon_s)
    return _result(case, built, context, probe)


def run_matrix(cases: list[FaultCase], health: JointHealthParams | None = None, *,
               progress: bool = True) -> list[dict]:
    """Every case, one row each (in the order given); one diagram and one simulated prefix
    per (phase, family)."""
    health = health or JointHealthParams()
    groups: dict = {}
    for i, case in enumerate(cases):
        groups.setdefault((case.phase, case.family, case.horizon_s), []).append((i, case))
    rows: list = [None] * len(cases)
    with tqdm(total=len(cases), desc="fault matrix", disable=not progress) as bar:
        for (phase, family, _), members in groups.items():
            first = members[0][1]
            built = build_diagram(_scenario(phase, first.fault(), health))
            prefix = built.create_context()
            simulator = built.make_simulator(prefix)
            simulator.Initialize()
            # A few steps before the fault: the encoder faults' held reading is taken from
            # each case's own joint in the steps left.
            simulator.AdvanceTo(first.at - 0.005)
            system = built.station.system(family)
            for i, case in members:
                context = prefix.Clone()
                system.set_faults(system.GetMyMutableContextFromRoot(context), [case.fault()])
                probe = _Probe(built, case.at, case.joint, case.lost_fraction)
                _simulator(built, context, probe, True).AdvanceTo(case.at + case.horizon_s)
                rows[i] = _result(case, built, context, probe)
                bar.update(1)
    return rows
