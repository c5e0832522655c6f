"""AssistivePlanner alone, with fixed inputs, stepped one period at a time: the ports, every
transition of the assisted library (and their causes), the payload ramp, release_block, the
suggestion, triggers where no skill applies, hostile decoder output (NaN), the trigger's rising
edge, the manual library, and a library with an added skill (no planner code changes)."""

import math

import numpy as np
import pytest
from pydrake.math import RotationMatrix
from pydrake.systems.analysis import Simulator

from assistive_drake.hand import GraspState, HandMode
from assistive_drake.planner import (AssistivePlanner, PlannerEvent, PlannerParams,
                                     Transition, load_library)
from assistive_drake.planner.skills import library_path

# The hand's orientation at the grasp: x up, z the approach (world +x), y = z × x.
R_UP = RotationMatrix(np.array([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]))
P_OBJECT = np.array([0.55, -0.20, 0.80])   # the object's grasp point
MOUTH = np.array([0.75, 0.35, 1.15])
DRINK_OFFSET = [-0.14, 0.0, -0.11]
DRINK_POSE = MOUTH + DRINK_OFFSET          # [0.61, 0.35, 1.04]
PLACE = np.array([0.45, -0.30, 0.80])
MASS = 0.6
PERIOD = 0.02
PARAMS = PlannerParams(dims=2, place=list(PLACE), drink_offset=DRINK_OFFSET,
                       payload_ramp_s=0.3, orientation_gain=2.0, position_tolerance=0.003,
                       period=PERIOD)

# Mode indices of the assisted library: 0 MOVE, 1 MOVE_WITH_OBJECT, 2 + the skill's index.
ASSISTED = ["MOVE", "MOVE_WITH_OBJECT", "grasp", "open_failed", "lift", "drink_tilt", "drink",
            "drink_untilt", "back_off", "release", "open", "retract", "SAFE_STOP"]


def tilted(deg, R=R_UP):
    """R turned ``deg`` about world +y (the drink's tilt axis)."""
    return RotationMatrix.MakeYRotation(math.radians(deg)).multiply(R)


def pose(p, R=R_UP):
    return np.r_[R.ToQuaternion().wxyz(), np.asarray(p, dtype=float)]


class Run:
    """The planner alone; inputs are fixed and stay as set until changed. ``step`` runs the
    periodic update at k·period, k = 0, 1, …"""

    def __init__(self, library="assisted", params=PARAMS, mass=MASS, mouth=True,
                 sudden=True, **inputs):
        library = load_library(library) if isinstance(library, str) else library
        self.planner = AssistivePlanner(library, params, mass)
        self.period = params.period
        self.simulator = Simulator(self.planner)
        self.context = self.simulator.get_mutable_context()
        self.k = 0  # the index of the next update
        values = dict(velocity=np.full(params.dims, 0.05), trigger=[0.0],
                      X_WT=pose(P_OBJECT + [0.0, 0.0, 0.10]), contact=[0.0],
                      grasp_state=[float(GraspState.NO_CONTACT)], p_WObject=P_OBJECT)
        if mouth:
            values["p_WMouth"] = MOUTH
        if sudden:
            values["sudden_motion"] = [0.0]
        values.update(inputs)
        self.set(**values)

    def set(self, **inputs):
        for name, value in inputs.items():
            self.planner.GetInputPort(name).FixValue(self.context,
                                                     np.asarray(value, dtype=float))

    def step(self, n=1, **inputs):
        self.set(**inputs)
        for _ in range(n):
            self.simulator.AdvanceTo(self.k * self.period + 1e-6)  # the update at k·period
            self.k += 1

    def pulse(self, **inputs):
        """One period with the trigger up, then down again."""
        self.step(1, trigger=[1.0], **inputs)
        self.set(trigger=[0.0])

    @property
    def t(self):
        """The time of the last update."""
        return (self.k - 1) * self.period

    def out(self, name, context=None):
        port = self.planner.GetOutputPort(name)
        return port.Eval(context if context is not None else self.context).copy()

    def payload_at(self, t, mass=None):
        """payload_kg held over [t − period, t) (t on the planner's grid, after the last
        update), inputs as they are now: the update at t − period sets it to the ramp's value
        at t (the period ahead), simulated on a copy of the context."""
        context = self.context.Clone()
        if mass is not None:
            self.planner.object_mass_parameter(context).SetAtIndex(0, mass)
        update = round((t - self.period) / self.period)
        if update >= self.k:
            Simulator(self.planner, context).AdvanceTo(update * self.period + 1e-6)
        return self.out("payload_kg", context)[0]

    @property
    def mode(self):
        name = self.planner.mode(self.context)
        assert self.planner.mode_names[int(self.out("mode")[0])] == name
        return name

    @property
    def transitions(self):
        return self.planner.transitions(self.context)

    @property
    def last(self) -> Transition:
        return self.transitions[-1]

    @property
    def suggestion(self):
        index = int(self.out("suggestion")[0])
        name = self.planner.suggestion(self.context)
        assert name == (self.planner.library.names[index] if index >= 0 else None)
        return name

    @property
    def counters(self):
        return self.planner.counters(self.context)


# Bringing a run to a mode ---------------------------------------------------------------------
def to_grasp(run):
    run.step(2, X_WT=pose(P_OBJECT + [0.03, 0.03, 0.05]))
    run.pulse()
    assert run.mode == "grasp"


def to_lift(run):
    to_grasp(run)
    run.step(40, grasp_state=[float(GraspState.VALID)])
    assert run.mode == "lift"


def to_holding(run):
    to_lift(run)
    run.step(1, X_WT=pose(P_OBJECT + [0.03, 0.03, 0.05 + 0.2]))
    assert run.mode == "MOVE_WITH_OBJECT"


def to_drink(run):
    to_holding(run)
    run.step(2, X_WT=pose(DRINK_POSE + [0.03, -0.03, 0.0]))
    run.pulse()
    assert run.mode == "drink_tilt"
    run.step(1, X_WT=pose(DRINK_POSE + [0.03, -0.03, 0.0], tilted(50.0)))
    assert run.mode == "drink"


# Ports ----------------------------------------------------------------------------------------
def test_ports():
    planner = AssistivePlanner(load_library("assisted"), PARAMS, MASS)
    inputs = [(planner.get_input_port(i).get_name(), planner.get_input_port(i).size())
              for i in range(planner.num_input_ports())]
    assert inputs == [("velocity", 2), ("trigger", 1), ("X_WT", 7), ("contact", 1),
                      ("grasp_state", 1), ("p_WObject", 3), ("p_WMouth", 3),
                      ("sudden_motion", 1), ("fault", 1), ("reset", 1), ("hmi_stale", 1)]
    outputs = [(planner.get_output_port(i).get_name(), planner.get_output_port(i).size())
               for i in range(planner.num_output_ports())]
    assert outputs == [("V_WT_commanded", 6), ("hand_command", 2), ("payload_kg", 1),
                       ("release_block", 1), ("suggestion", 1), ("mode", 1), ("targets", 9)]
    for name, _ in inputs:
        assert getattr(planner, f"get_input_port_{name}")().get_name() == name
    for name, _ in outputs:
        assert getattr(planner, f"get_output_port_{name}")().get_name() == name
    assert planner.mode_names == ASSISTED
    assert AssistivePlanner(load_library("assisted"), PlannerParams(dims=3)) \
        .get_input_port_velocity().size() == 3


def test_initial_outputs_and_targets():
    run = Run()
    run.step()
    assert run.mode == "MOVE"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.OPEN, 0.0])
    assert run.out("payload_kg")[0] == 0.0
    assert run.out("release_block")[0] == 0.0
    np.testing.assert_allclose(run.out("targets"), np.r_[P_OBJECT, DRINK_POSE, PLACE],
                               atol=1e-15)
    assert run.transitions == () and run.planner.events(run.context) == ()
    assert run.counters == {"ignored_triggers": 0, "rejected_velocities": 0}
    # Without a face tracker the drink pose is unknown: NaN, and no skill can be near it.
    run = Run(mouth=False)
    run.step()
    targets = run.out("targets")
    assert np.all(np.isnan(targets[3:6]))
    np.testing.assert_array_equal(targets[[0, 1, 2, 6, 7, 8]], np.r_[P_OBJECT, PLACE])


# The assisted library, transition by transition ----------------------------------------------
def test_trigger_near_the_object_starts_the_grasp():
    run = Run(X_WT=pose(P_OBJECT + [0.04, 0.04, 0.05]))  # 5.66 cm away horizontally
    run.step(2)
    assert run.suggestion is None
    np.testing.assert_array_equal(run.out("suggestion"), [-1.0])
    # 4.24 cm horizontally (radius 5 cm), 30 cm above: the horizontal distance counts.
    run.step(1, X_WT=pose(P_OBJECT + [0.03, -0.03, 0.30]))
    assert run.suggestion == "grasp"
    np.testing.assert_array_equal(run.out("suggestion"), [0.0])  # the library's skill 0
    run.pulse(velocity=[0.1, -0.2])
    assert run.mode == "grasp"
    assert run.last == Transition(run.t, "MOVE", "grasp", "user: trigger")
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))  # the arm stops
    assert run.out("release_block")[0] == 0.0
    assert run.out("payload_kg")[0] == 0.0
    assert run.suggestion is None  # the grasp has no trigger exit


def test_valid_grasp_lifts_after_the_check_time_and_the_payload_ramps():
    run = Run()
    to_grasp(run)
    t_grasp = run.t
    run.step(39, grasp_state=[float(GraspState.VALID)])  # elapsed 0.78 s: too early
    assert run.mode == "grasp"
    run.step(1)  # elapsed 0.80 s
    assert run.mode == "lift"
    assert run.last.t == pytest.approx(t_grasp + 0.8, abs=1e-9)
    assert (run.last.source, run.last.target) == ("grasp", "lift")
    assert run.last.cause.startswith("sensor: grasp_valid")
    assert run.last.cause == "sensor: grasp_valid (VALID)"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])  # kept
    assert run.out("release_block")[0] == 1.0
    # The lift: straight up at 8 cm/s, decoded velocity not passed.
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0, 0, 0.08], atol=1e-15)
    # Payload: 0 → 0.6 kg over 0.3 s from the lift's start, linearly, held per 20 ms period
    # (each update sets the value for the period ahead: 0.02 s in, 0.6·0.02/0.3).
    t = run.last.t
    assert run.out("payload_kg")[0] == pytest.approx(0.04)
    assert run.payload_at(t + 0.06) == pytest.approx(0.12)
    assert run.payload_at(t + 0.16) == pytest.approx(0.32)
    assert run.payload_at(t + 0.3) == pytest.approx(0.6)
    assert run.payload_at(t + 2.0) == pytest.approx(0.6)
    # The mass is a numeric parameter (the fill is a run-time choice): 1 kg, 0.16/0.3 of it.
    assert run.payload_at(t + 0.16, mass=1.0) == pytest.approx(0.16 / 0.3)
    run.step(20)
    assert run.mode == "lift" and run.out("release_block")[0] == 1.0
    assert run.out("payload_kg")[0] == pytest.approx(MASS)


def test_lift_exits_on_position_into_move_with_object():
    run = Run()
    to_lift(run)
    p_start = P_OBJECT + [0.03, 0.03, 0.05]
    run.step(3, X_WT=pose(p_start + [0.0, 0.0, 0.196]))  # < 0.2 - 0.003
    assert run.mode == "lift"
    run.step(1, X_WT=pose(p_start + [0.0, 0.0, 0.198]))
    assert run.mode == "MOVE_WITH_OBJECT"
    assert (run.last.source, run.last.target) == ("lift", "MOVE_WITH_OBJECT")
    assert run.last.cause == "sensor: position (0.198 m, 0.0°)"
    assert run.out("release_block")[0] == 0.0
    # The ramp goes on across the mode change: the period ahead ends 0.1 s into its 0.3 s,
    # 0.6·0.1/0.3 = 0.2 kg.
    assert run.out("payload_kg")[0] == pytest.approx(0.2, abs=1e-5)
    assert run.payload_at(run.t + 1.0) == pytest.approx(MASS)
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    # Free control again: the decoded velocity passes.
    run.step(1, velocity=[0.1, -0.05])
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0.1, -0.05, 0])


def test_lift_times_out_without_reaching_its_height():
    run = Run()
    to_lift(run)
    t_lift = run.t
    run.step(299)  # 5.98 s
    assert run.mode == "lift"
    run.step(1)
    assert run.mode == "MOVE_WITH_OBJECT"
    assert run.last.t == pytest.approx(t_lift + 6.0, abs=1e-9)
    assert run.last.cause == "sensor: timeout after 6.00 s"


def test_drink_tilt_drink_untilt():
    run = Run()
    to_holding(run)
    # 5.66 cm from the drink pose horizontally: nothing applies.
    run.step(1, X_WT=pose(DRINK_POSE + [0.04, 0.04, 0.0]))
    assert run.suggestion is None
    # 4.24 cm horizontally from mouth + drink_offset, 20 cm off in height: the drink.
    here = DRINK_POSE + [0.03, -0.03, 0.20]
    run.step(1, X_WT=pose(here))
    assert run.suggestion == "drink_tilt"
    run.pulse()
    assert run.mode == "drink_tilt"
    assert run.last == Transition(run.t, "MOVE_WITH_OBJECT", "drink_tilt",
                                         "user: trigger")
    # Goal: the upright (grasp) orientation turned 50° about +y; error 0.873 rad, so
    # ω = min(2·0.873, 0.6) = 0.6 rad/s about +y. No translation.
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0.6, 0, 0, 0, 0], atol=1e-12)
    # 45° of the 50°: 5° left, ω = 2·(5π/180) = 0.1745 rad/s, not within 2° yet.
    run.step(1, X_WT=pose(here, tilted(45.0)))
    assert run.mode == "drink_tilt"
    np.testing.assert_allclose(run.out("V_WT_commanded"),
                               [0, 2.0 * math.radians(5.0), 0, 0, 0, 0], atol=1e-9)
    run.step(1, X_WT=pose(here, tilted(47.5)))  # 2.5° left
    assert run.mode == "drink_tilt"
    run.step(1, X_WT=pose(here, tilted(48.5)))  # 1.5° left: the goal is reached
    assert run.mode == "drink"
    assert run.last.cause == "sensor: position (0.000 m, 1.5°)"
    np.testing.assert_allclose(run.out("V_WT_commanded"), np.zeros(6), atol=1e-15)
    assert run.suggestion == "drink_untilt"
    run.step(50)
    assert run.mode == "drink"  # until the user triggers
    run.pulse()
    assert run.mode == "drink_untilt"
    assert run.last == Transition(run.t, "drink", "drink_untilt", "user: trigger")
    # Back to the grasp orientation: 48.5° about −y, ω = 0.6 rad/s about −y.
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, -0.6, 0, 0, 0, 0], atol=1e-12)
    run.step(1, X_WT=pose(here, tilted(1.0)))
    assert run.mode == "MOVE_WITH_OBJECT"
    assert run.last.cause == "sensor: position (0.000 m, 1.0°)"
    assert run.out("payload_kg")[0] == pytest.approx(MASS)


def test_drink_tilt_times_out_into_drink():
    run = Run()
    to_holding(run)
    run.step(1, X_WT=pose(DRINK_POSE))
    run.pulse()
    t = run.t
    run.step(249)
    assert run.mode == "drink_tilt"
    run.step(1)
    assert run.mode == "drink" and run.last.t == pytest.approx(t + 5.0, abs=1e-9)
    assert run.last.cause == "sensor: timeout after 5.00 s"


def test_release_open_retract():
    run = Run()
    to_holding(run)
    above = PLACE + [0.02, -0.02, 0.15]
    run.step(1, X_WT=pose(above))
    assert run.suggestion == "release"
    run.pulse()
    assert run.mode == "release"
    assert run.last == Transition(run.t, "MOVE_WITH_OBJECT", "release", "user: trigger")
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0, 0, -0.04], atol=1e-15)
    t_release = run.t
    run.step(1, X_WT=pose(above - [0, 0, 0.01]))
    run.step(9, contact=[1.0])  # elapsed 0.2 s at the last: the contact exit is checked
    assert run.mode == "open"
    assert run.last.t == pytest.approx(t_release + 0.2, abs=1e-9)
    assert run.last.cause == "sensor: contact"
    # Open: the hand opens, the mass leaves the payload over 0.3 s.
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.OPEN, 0.0])
    np.testing.assert_allclose(run.out("V_WT_commanded"), np.zeros(6), atol=1e-15)
    t_open = run.last.t
    assert run.out("payload_kg")[0] == pytest.approx(MASS * (1 - 0.02 / 0.3))  # period ahead
    assert run.payload_at(t_open + 0.16) == pytest.approx(0.6 * (1 - 0.16 / 0.3))
    assert run.payload_at(t_open + 0.3) == pytest.approx(0.0, abs=1e-12)
    run.set(contact=[0.0])
    run.step(39)
    assert run.mode == "open"
    run.step(1)
    assert run.mode == "retract"
    assert run.last.cause == "sensor: timeout after 0.80 s"
    assert run.last.t == pytest.approx(t_open + 0.8, abs=1e-9)
    # Retract in the hand's axes (x up, z the approach = world +x): 0.03 x_T − 0.06 z_T =
    # world (−0.06, 0, +0.03).
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, -0.06, 0, 0.03],
                               atol=1e-12)
    start = above - [0, 0, 0.01]
    run.step(1, X_WT=pose(start + [-0.09, 0.0, 0.0]))
    assert run.mode == "retract"
    run.step(1, X_WT=pose(start + [-0.09, 0.0, 0.045]))  # 0.1006 m
    assert run.mode == "MOVE"
    assert run.last.cause.startswith("sensor: position")
    assert run.out("payload_kg")[0] == 0.0
    assert [(r.source, r.target) for r in run.transitions][-4:] == [
        ("MOVE_WITH_OBJECT", "release"), ("release", "open"), ("open", "retract"),
        ("retract", "MOVE")]


def test_the_whole_drinking_task_and_its_causes():
    run = Run()
    to_drink(run)
    run.pulse()
    run.step(1, X_WT=pose(DRINK_POSE + [0.03, -0.03, 0.0]))
    run.step(1, X_WT=pose(PLACE + [0.0, 0.0, 0.1]))
    run.pulse()
    run.step(10, contact=[1.0])
    run.step(40, contact=[0.0])
    run.step(1, X_WT=pose(PLACE + [-0.1, 0.0, 0.1]))
    assert run.mode == "MOVE"
    assert [(r.source, r.target, r.cause.split(":")[0]) for r in run.transitions] == [
        ("MOVE", "grasp", "user"), ("grasp", "lift", "sensor"),
        ("lift", "MOVE_WITH_OBJECT", "sensor"), ("MOVE_WITH_OBJECT", "drink_tilt", "user"),
        ("drink_tilt", "drink", "sensor"), ("drink", "drink_untilt", "user"),
        ("drink_untilt", "MOVE_WITH_OBJECT", "sensor"), ("MOVE_WITH_OBJECT", "release", "user"),
        ("release", "open", "sensor"), ("open", "retract", "sensor"),
        ("retract", "MOVE", "sensor")]
    times = [r.t for r in run.transitions]
    assert times == sorted(times)
    assert run.counters == {"ignored_triggers": 0, "rejected_velocities": 0}


def test_contact_during_release():
    run = Run()
    to_holding(run)
    run.step(1, X_WT=pose(PLACE + [0.0, 0.0, 0.1]))
    run.pulse()
    t = run.t
    # A contact right at the start (the aligning push's echo) is not the table: after_s 0.2.
    run.step(5, contact=[1.0])
    assert run.mode == "release"
    run.step(5, contact=[0.0])
    assert run.mode == "release"
    run.step(1, contact=[1.0])
    assert run.mode == "open" and run.last.t == pytest.approx(t + 0.22, abs=1e-9)
    # Without any contact the release ends after 8 s.
    run = Run()
    to_holding(run)
    run.step(1, X_WT=pose(PLACE + [0.0, 0.0, 0.1]))
    run.pulse()
    t = run.t
    run.step(399)
    assert run.mode == "release"
    run.step(1)
    assert run.mode == "open" and run.last.t == pytest.approx(t + 8.0, abs=1e-9)
    assert run.last.cause == "sensor: timeout after 8.00 s"


@pytest.mark.parametrize("during", ["drink_tilt", "drink"])
def test_sudden_motion_backs_off(during):
    run = Run()
    to_holding(run)
    here = DRINK_POSE + [0.0, 0.0, 0.0]
    run.step(1, X_WT=pose(here))
    run.pulse()
    R = tilted(30.0)
    if during == "drink":
        run.step(1, X_WT=pose(here, tilted(50.0)))
        R = tilted(50.0)
    assert run.mode == during
    run.step(1, X_WT=pose(here, R), sudden_motion=[1.0])
    assert run.mode == "back_off"
    assert run.last == Transition(run.t, during, "back_off", "sensor: sudden_motion")
    # Away from the user (−x) at 10 cm/s and upright again: error 30° (50°) about −y,
    # ω = min(2·0.524, 1.2) = 1.047 (min(2·0.873, 1.2) = 1.2) rad/s.
    angle = math.radians(30.0 if during == "drink_tilt" else 50.0)
    np.testing.assert_allclose(run.out("V_WT_commanded"),
                               [0, -min(2.0 * angle, 1.2), 0, -0.10, 0, 0], atol=1e-9)
    run.set(sudden_motion=[0.0])
    run.step(1, X_WT=pose(here + [-0.08, 0.0, 0.0], R))  # far enough, not upright
    assert run.mode == "back_off"
    run.step(1, X_WT=pose(here + [-0.08, 0.0, 0.0]))
    assert run.mode == "MOVE_WITH_OBJECT"
    assert run.last.cause == "sensor: position (0.080 m, 0.0°)"


def test_without_a_face_tracker_there_is_no_drink_and_no_back_off():
    run = Run(mouth=False, sudden=False)
    to_holding(run)
    run.step(1, X_WT=pose(DRINK_POSE))
    assert run.suggestion is None
    run.pulse()
    assert run.mode == "MOVE_WITH_OBJECT" and run.counters["ignored_triggers"] == 1
    # The drink's sudden_motion exit never holds when the port is not connected.
    run = Run(sudden=False)
    to_drink(run)
    run.step(20)
    assert run.mode == "drink"


def test_invalid_grasp_opens_and_returns_to_move():
    run = Run()
    to_grasp(run)
    t = run.t
    run.step(40, grasp_state=[float(GraspState.NOT_ENCLOSED)])
    assert run.mode == "open_failed"
    assert run.last.t == pytest.approx(t + 0.8, abs=1e-9)
    assert run.last.cause == "sensor: grasp_invalid (NOT_ENCLOSED)"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.OPEN, 0.0])
    assert run.out("payload_kg")[0] == 0.0
    run.step(39)
    assert run.mode == "open_failed"
    run.step(1)
    assert run.mode == "MOVE" and run.last.cause == "sensor: timeout after 0.80 s"
    assert run.out("payload_kg")[0] == 0.0
    assert run.suggestion == "grasp"  # still near the object: the user can try again
    # A NaN grasp state is not a valid grasp either.
    run = Run()
    to_grasp(run)
    run.step(40, grasp_state=[np.nan])
    assert run.mode == "open_failed" and run.last.cause == "sensor: grasp_invalid (nan)"


def test_a_trigger_where_no_skill_applies_does_nothing():
    run = Run(X_WT=pose(P_OBJECT + [0.3, 0.0, 0.1]))
    run.step(2)
    assert run.suggestion is None
    np.testing.assert_array_equal(run.out("suggestion"), [-1.0])
    run.pulse()
    assert run.mode == "MOVE"
    assert run.transitions == ()
    assert run.planner.events(run.context) == (
        PlannerEvent(run.t, "MOVE", "trigger ignored: no skill applies in MOVE"),)
    assert run.counters == {"ignored_triggers": 1, "rejected_velocities": 0}
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.OPEN, 0.0])
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0.05, 0.05, 0])
    # Near the object the suggestion names the grasp.
    run.step(1, X_WT=pose(P_OBJECT + [0.01, 0.0, 0.1]))
    assert run.suggestion == "grasp"
    assert run.counters["ignored_triggers"] == 1


def test_nan_decoder_output():
    run = Run()
    to_lift(run)
    # Mid-skill: the skill's motion is unaffected and nothing is counted.
    run.step(3, velocity=[np.nan, 0.1])
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0, 0, 0.08], atol=1e-15)
    assert run.counters["rejected_velocities"] == 0
    # A NaN trigger is not a trigger (the lift has no trigger exit; try it in free control).
    run = Run()
    run.step(2, X_WT=pose(P_OBJECT))
    run.step(3, trigger=[np.nan])
    assert run.mode == "MOVE" and run.counters["ignored_triggers"] == 0
    assert run.planner.events(run.context) == ()
    run.pulse()  # a NaN trigger counts as low: the next 1 is a rising edge
    assert run.mode == "grasp"
    # In free control a non-finite velocity commands zero and is counted, every period.
    run = Run()
    run.step(2)
    run.step(3, velocity=[np.nan, 0.1])
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    assert run.counters["rejected_velocities"] == 3
    run.step(2, velocity=[0.02, np.inf])
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    assert run.counters["rejected_velocities"] == 5
    run.step(1, velocity=[0.02, 0.03])
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0.02, 0.03, 0])
    assert run.counters["rejected_velocities"] == 5


def test_decoded_velocity_passes_only_in_free_control():
    run = Run(velocity=[0.07, -0.04])
    run.step(2)
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0.07, -0.04, 0])
    to_grasp(run)
    for v in ([0.07, -0.04], [0.2, 0.2]):
        run.step(2, velocity=v)
        np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    run.step(40, grasp_state=[float(GraspState.VALID)])
    assert run.mode == "lift"
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0, 0, 0.08], atol=1e-15)
    # 3-D decoding: all three components pass.
    run = Run(params=PlannerParams(dims=3, place=list(PLACE), period=PERIOD),
              velocity=[0.01, 0.02, -0.03])
    run.step(1)
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0.01, 0.02, -0.03])


def test_a_held_trigger_starts_one_skill():
    run = Run()
    run.step(2, X_WT=pose(P_OBJECT))
    run.step(1, trigger=[1.0])
    assert run.mode == "grasp"
    # Held through an invalid grasp and back to MOVE near the object: no second grasp.
    run.step(100, grasp_state=[float(GraspState.PUSHED_OUT)])
    assert run.mode == "MOVE"
    assert [r.target for r in run.transitions] == ["grasp", "open_failed", "MOVE"]
    assert run.counters["ignored_triggers"] == 0
    run.step(1, trigger=[0.0])
    run.step(1, trigger=[1.0])
    assert run.mode == "grasp"
    # Held from the drink's trigger: the drink waits for the next rising edge.
    run = Run()
    to_holding(run)
    run.step(1, X_WT=pose(DRINK_POSE))
    run.step(1, trigger=[1.0])
    run.step(1, X_WT=pose(DRINK_POSE, tilted(50.0)))
    run.step(20)
    assert run.mode == "drink"
    run.step(1, trigger=[0.0])
    run.step(1, trigger=[0.8])  # a level ≥ 0.5
    assert run.mode == "drink_untilt"


# The manual library ---------------------------------------------------------------------------
def test_manual_library_toggles_the_hand():
    params = PlannerParams(dims=3, place=list(PLACE), period=PERIOD)
    run = Run("manual", params=params, mouth=False, sudden=False,
              X_WT=pose([0.2, 0.5, 1.0]))  # anywhere: the manual trigger needs no target
    assert run.planner.mode_names == ["MOVE", "MOVE_WITH_OBJECT", "close", "hold", "open",
                                      "SAFE_STOP"]
    run.step(2)
    assert run.suggestion == "close"
    run.pulse()
    assert run.mode == "close"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    run.step(39, grasp_state=[float(GraspState.VALID)])
    assert run.mode == "close"
    run.step(1)
    assert run.mode == "hold"
    t_hold = run.last.t
    assert run.last.cause == "sensor: grasp_valid (VALID)"
    assert run.out("release_block")[0] == 1.0  # the aligning push's block is released
    run.step(4)
    assert run.mode == "hold"
    run.step(1)
    assert run.mode == "MOVE_WITH_OBJECT" and run.last.cause == "sensor: timeout after 0.10 s"
    assert run.payload_at(t_hold + 0.16) == pytest.approx(MASS * 0.16 / 0.3)
    run.step(20)
    assert run.out("payload_kg")[0] == pytest.approx(MASS)
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    # The user moves the object in 3-D.
    run.step(1, velocity=[0.0, 0.01, 0.05])
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0, 0, 0, 0.0, 0.01, 0.05])
    assert run.suggestion == "open"
    run.pulse()
    assert run.mode == "open"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.OPEN, 0.0])
    t_open = run.last.t
    assert run.payload_at(t_open + 0.16) == pytest.approx(MASS * (1 - 0.16 / 0.3))
    run.step(40)
    assert run.mode == "MOVE" and run.out("payload_kg")[0] == 0.0
    assert run.suggestion == "close"
    # An invalid close: back to MOVE with the hand still closed; the next trigger opens it.
    run.pulse()
    run.step(40, grasp_state=[float(GraspState.NO_CONTACT)])
    assert run.mode == "MOVE" and run.last.cause == "sensor: grasp_invalid (NO_CONTACT)"
    np.testing.assert_array_equal(run.out("hand_command"), [HandMode.GRASP, 2.0])
    assert run.out("payload_kg")[0] == 0.0
    assert run.suggestion == "open"
    run.pulse()
    assert run.mode == "open"


# A library with one more skill: no planner code changes --------------------------------------
WAVE = """\
- name: wave
  description: holding, above the place target - wave the object before putting it down
  when: {holding: true, near: place, radius: 0.05}
  velocity: [0.0, 0.05, 0.0]
  orientation: tilt
  tilt_deg: 20.0
  tilt_axis: [1.0, 0.0, 0.0]
  angular_speed: 0.3
  exits:
  - {condition: trigger, next: release}
  - {condition: timeout, after_s: 1.0, next: free}
"""


def test_an_added_skill_runs_without_code_changes(tmp_path):
    text = library_path("assisted").read_text()
    assert text.count("- name: release\n") == 1
    path = tmp_path / "waving.skills.yaml"
    # Before the release, so that above the place target the wave is tried first.
    path.write_text(text.replace("- name: release\n", WAVE + "- name: release\n"))
    library = load_library(str(path))
    assert library.names.index("wave") == library.names.index("release") - 1
    run = Run(library)
    assert "wave" in run.planner.mode_names
    to_holding(run)
    above = PLACE + [0.0, 0.0, 0.1]
    run.step(1, X_WT=pose(above))
    assert run.suggestion == "wave"
    run.pulse()
    assert run.mode == "wave"
    assert run.last == Transition(run.t, "MOVE_WITH_OBJECT", "wave", "user: trigger")
    # Its motion: 5 cm/s along +y and a 20° tilt about +x at ≤ 0.3 rad/s
    # (min(2·0.349, 0.3) = 0.3).
    np.testing.assert_allclose(run.out("V_WT_commanded"), [0.3, 0, 0, 0, 0.05, 0], atol=1e-12)
    assert run.suggestion == "release"  # its trigger exit
    t = run.t
    run.step(49)
    assert run.mode == "wave"
    run.step(1)  # its own timeout exit
    assert run.mode == "MOVE_WITH_OBJECT" and run.last.t == pytest.approx(t + 1.0, abs=1e-9)
    assert run.last.cause == "sensor: timeout after 1.00 s"
    # Again, and this time trigger out of it into the release.
    run.step(1, X_WT=pose(above))
    run.pulse()
    run.step(2)
    run.pulse()
    assert run.mode == "release"
    assert run.last == Transition(run.t, "wave", "release", "user: trigger")


# SAFE_STOP ------------------------------------------------------------------------------------
@pytest.mark.parametrize("code, kind", [(4.0, "actuator failure"), (2.0, "sensor failure")])
def test_a_fault_mid_lift_stops_the_arm_and_keeps_the_grasp(code, kind):
    run = Run(fault=[0.0], reset=[0.0])
    to_lift(run)
    hand = run.out("hand_command")
    run.step(1, fault=[code])
    healthy = Run(fault=[0.0], reset=[0.0])  # the same lift without the fault
    to_lift(healthy)
    healthy.step(1)
    assert run.mode == "SAFE_STOP" and run.last.cause == f"sensor: {kind}"
    assert (run.last.source, run.last.target) == ("lift", "SAFE_STOP")
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    np.testing.assert_array_equal(run.out("hand_command"), hand)  # still grasping
    # The object stays in the hand: its load keeps being taken up as in the healthy lift.
    assert run.out("payload_kg")[0] == pytest.approx(healthy.out("payload_kg")[0], abs=1e-9)
    assert run.out("payload_kg")[0] > 0.0
    assert run.out("suggestion")[0] == -2.0 and run.out("release_block")[0] == 0.0
    # The fault going away, triggers, hostile velocities: it stays stopped.
    run.step(5, fault=[0.0])
    run.pulse()
    run.step(3, velocity=[np.nan, 1e9])
    assert run.mode == "SAFE_STOP"
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    # A held reset leaves it once (a rising edge), to free control with the object.
    run.step(1, reset=[1.0])
    assert run.mode == "MOVE_WITH_OBJECT" and run.last.cause == "user: reset"
    run.step(3)
    assert run.mode == "MOVE_WITH_OBJECT"


def test_a_fault_in_free_control_and_non_finite_fault_values():
    run = Run(fault=[np.nan], reset=[0.0])
    run.step(3)
    assert run.mode == "MOVE"  # NaN is not a fault code: ignored
    run.step(1, fault=[4.0], velocity=[0.1, 0.1])
    assert run.mode == "SAFE_STOP"
    np.testing.assert_array_equal(run.out("V_WT_commanded"), np.zeros(6))
    run.step(1, reset=[np.inf])  # not a finite reset: ignored
    assert run.mode == "SAFE_STOP"
    run.step(1, reset=[1.0], fault=[4.0])  # a reset while the fault persists: stays
    assert run.mode == "SAFE_STOP"
    run.step(1, fault=[0.0])  # reset still held: no new edge
    assert run.mode == "SAFE_STOP"
    run.step(1, reset=[0.0])
    run.step(1, reset=[1.0])
    assert run.mode == "MOVE" and run.last.cause == "user: reset"


def test_without_the_fault_input_nothing_changes():
    run = Run()
    to_lift(run)
    assert "SAFE_STOP" not in [t.target for t in run.transitions]
