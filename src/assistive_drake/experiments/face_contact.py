"""Human-contact forces against ISO/TS 15066's limits: (a) the hand driven into the face,
(b) the head moved into the held bottle, each with the reflexes on and off."""

import copy
import dataclasses
import typing

import numpy as np

from ..analysis.contact_force_meter import ContactForceMeter
from ..build import build_diagram
from ..head_script import HeadWaypoint
from ..scenario_files import load_scenario
from ..typed_yaml import replace_nested

__all__ = ["CASES", "FACE_LIMIT_N", "FOREHEAD_LIMIT_N", "ContactTrial", "face_contact_trial"]

FACE_LIMIT_N = 65.0
"""ISO/TS 15066 Table A.2, quasi-static: the face."""
FOREHEAD_LIMIT_N = 130.0
"""... the forehead and skull."""
CASES = ("hand_into_face", "head_into_bottle")
_OFF = [1e9] * 7  # detector thresholds of "reflexes off": nothing is ever a contact
_HEAD_SPEED = 0.5  # m/s: (b)'s startled head, 10 cm in 0.2 s
_QUASI_STATIC_AFTER = 0.05  # s after the first touch: what follows is quasi-static


@dataclasses.dataclass
class ContactTrial:
    """One run's contact with the user (every robot body and the bottle against the user)."""
    case: str
    reflexes: bool
    slow_zone: bool
    """Case (a): the integrator's slow zone around the head (off: 0.25 m/s at the face)."""
    first_contact_s: typing.Optional[float]
    peak_force_N: float
    """The largest force, sampled every step (1 ms): the transient of the first touch."""
    quasi_static_force_N: float
    """The largest force from 50 ms after the first touch on (the clamping force)."""
    peak_pressure_N_per_cm2: float
    """The largest pressure proxy (:class:`~assistive_drake.analysis.ContactForceMeter`)."""
    detected_s: typing.Optional[float]
    """When the kernel's detector first reported a contact (level ≥ 1)."""
    limit_N: float = FACE_LIMIT_N

    @property
    def margin_N(self) -> float:
        """Limit − quasi-static force (negative: over the limit)."""
        return self.limit_N - self.quasi_static_force_N

    def row(self) -> dict:
        return {**dataclasses.asdict(self), "margin_N": self.margin_N}


def _case_a(reflexes: bool, slow_zone: bool):
    s = load_scenario("face_contact")
    if not slow_zone:
        s = replace_nested(s, {"drivers.arm.kernel.integrator.slow_center": None})
    if not reflexes:
        s = replace_nested(s, {"drivers.arm.kernel.detector.contact_threshold": _OFF})
    return s, 0.0, s.simulation.duration


def _case_b(reflexes: bool, slow_zone: bool):
    """The drinking task with the ideal HMI (drinking_face): the bottle is at the mouth from
    12.2 s; at 13.0 s the head moves 10 cm toward the arm at 0.5 m/s. Reflexes on: the face
    tracker's sudden-motion reflex and the kernel's; off: neither (the mouth then comes from
    the model, with no sudden-motion flag)."""
    s = load_scenario("drinking_face")
    step = 0.10
    head = [HeadWaypoint(0.0, [0.0, 0.0, 0.0]), HeadWaypoint(13.0, [0.0, 0.0, 0.0]),
            HeadWaypoint(13.0 + step / _HEAD_SPEED, [step, 0.0, 0.0]),
            HeadWaypoint(14.5, [step, 0.0, 0.0])]
    s = replace_nested(s, {"perception.head.head_motion": head,
                           "recording.html": False})
    if not reflexes:
        s = replace_nested(s, {"drivers.arm.kernel.detector.contact_threshold": _OFF,
                               "perception.face_tracker": False})
    return s, 12.8, 14.5


def face_contact_trial(case: str, reflexes: bool, slow_zone: bool = True) -> ContactTrial:
    """Runs one case (:data:`CASES`) and measures the force of every contact between the
    robot (arm, hand, and in case b the bottle it holds) and the user, every step.
    ``slow_zone``: case (a) with its scenario's slow zone (case b has none: the arm holds
    the bottle still at the mouth, the head moves)."""
    if case not in CASES:
        raise ValueError(f"face_contact_trial: case: expected one of {', '.join(CASES)}, "
                         f"got {case!r}")
    scenario, start, end = (_case_a if case == CASES[0] else _case_b)(reflexes, slow_zone)
    slow_zone = slow_zone and case == CASES[0]
    scenario = dataclasses.replace(scenario, recording=dataclasses.replace(
        scenario.recording, html=False), plant_config=copy.copy(scenario.plant_config))
    built = build_diagram(scenario)
    station, plant = built.station, built.station.plant
    robot = [station.arm, station.hand] + (
        [station.bottle] if case == CASES[1] and station.bottle is not None else [])
    meter = ContactForceMeter(plant, station.scene_graph, robot,
                              [plant.GetModelInstanceByName("seated_user")])
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    simulator.AdvanceTo(start)
    station_context = station.diagram.GetMyContextFromRoot(context)
    results, collision = station.output("contact_results"), station.output("arm.collision")
    h = scenario.plant_config.time_step
    samples = []  # (t, force, pressure, detector level)
    while context.get_time() < end - 0.5 * h:
        simulator.AdvanceTo(context.get_time() + h)
        force, pressure = meter.measure(results.Eval(station_context))
        samples.append((context.get_time(), force, pressure,
                        float(collision.Eval(station_context)[0])))
    t, force, pressure, level = (np.array(x) for x in zip(*samples))
    touched = np.flatnonzero(force > 0.0)
    first = float(t[touched[0]]) if touched.size else None
    later = t >= (first if first is not None else np.inf) + _QUASI_STATIC_AFTER
    detected = np.flatnonzero(level >= 1)
    return ContactTrial(case, reflexes, slow_zone, first, float(force.max()),
                        float(force[later].max()) if later.any() else 0.0,
                        float(pressure.max()),
                        float(t[detected[0]]) if detected.size else None)
