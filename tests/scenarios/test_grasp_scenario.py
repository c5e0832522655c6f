"""The grasp scenario: the four situations of Fig. 4, randomized placements across their
boundaries, the 10 cm lift with the payload fed back (default contact thresholds; a push on the
arm is still detected), point vs hydroelastic contact, the CLI."""

import argparse
import collections
import dataclasses
import json

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import InitializeParams, Simulator

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.cli import main
from assistive_drake.bottle import BOTTLE_FILL_MASS_KG
from assistive_drake.control import CollisionDetectorParams
from assistive_drake.experiments.placement import run_placement
from assistive_drake.scenario import ScenarioError
from assistive_drake.scenarios.grasp import (SITUATIONS, GraspPlacement, GraspScenario,
                                             apply_arguments)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("grasp")


@pytest.fixture(scope="module")
def built(scenario):
    return build_diagram(scenario)


def test_scenario_loads_typed(scenario):
    assert isinstance(scenario, GraspScenario)
    assert scenario.diagram == "grasp"
    assert scenario.plant_config.time_step == 0.001
    assert scenario.plant_config.contact_model == "point"
    assert scenario.plant_config.discrete_contact_approximation == "sap"
    s = scenario.script
    assert 0 < s.approach_end < s.close_time < s.check_time < s.lift_end < s.end
    assert scenario.simulation.duration >= s.end
    # The kernel's default contact thresholds: the payload is fed back instead.
    assert scenario.drivers.arm.kernel.detector == CollisionDetectorParams()
    assert scenario.drivers.hand.cascade.loop == "linear"


def test_diagram_is_station_plus_parts(built):
    names = {s.get_name() for s in built.diagram.GetSystems()}
    assert {"station", "arm_script", "hand_script", "payload"} <= names
    assert set(built.parts) == {"arm_script", "hand_script", "payload"}
    assert built.start_positions is not None and len(built.start_positions) == 7
    # The IK posture is the arm's default, so the kernel's null space starts there.
    plant = built.station.plant
    np.testing.assert_allclose(plant.GetPositions(plant.CreateDefaultContext(),
                                                  built.station.arm), built.start_positions)


def test_bottle_is_90_percent_of_the_aperture(built):
    """The bottle (7.2 cm) and the open hand's pad planes (8 cm apart), from the models."""
    from pydrake.geometry import Box, Cylinder
    plant = built.station.plant
    inspector = built.station.scene_graph.model_inspector()
    (b,) = plant.GetBodyIndices(built.station.bottle)
    shapes = [inspector.GetShape(g) for g in plant.GetCollisionGeometriesForBody(
        plant.get_body(b))]
    diameter = 2 * next(s for s in shapes if isinstance(s, Cylinder)).radius()
    context = plant.CreateDefaultContext()
    X_WT = plant.GetFrameByName("tcp", built.station.hand).CalcPoseInWorld(context)
    pads = []
    for finger in ("thumb", "index"):
        body = plant.GetBodyByName(f"{finger}_proximal_link", built.station.hand)
        (g,) = plant.GetCollisionGeometriesForBody(body)
        box = inspector.GetShape(g)
        assert isinstance(box, Box)
        X_TB = X_WT.inverse() @ plant.EvalBodyPoseInWorld(context, body) @ \
            inspector.GetPoseInFrame(g)
        pads.append(abs(X_TB.translation()[1]) - box.depth() / 2)
    aperture = sum(pads)
    assert diameter == pytest.approx(0.072)
    assert aperture == pytest.approx(0.080)
    assert diameter / aperture == pytest.approx(0.9)


def test_run_options(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "grasp", "--options"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for option in ("--offset-y", "--offset-z", "--roll", "--fill", "--grasp-force",
                   "--contact"):
        assert option in out


def _args(**values):
    names = ("offset_x", "offset_y", "offset_z", "roll", "pitch", "fill", "grasp_force",
             "contact")
    return argparse.Namespace(**{n: values.get(n) for n in names})


def test_apply_arguments_makes_a_new_scenario(scenario):
    before = dataclasses.asdict(scenario.placement), scenario.bottle.fill
    s = apply_arguments(scenario, _args(offset_y=0.01, offset_z=-0.002, roll=3.0,
                                        fill="full", grasp_force=3.0, contact="hydroelastic"))
    assert (s.placement.offset_y, s.placement.offset_z, s.placement.roll_deg) == \
        (0.01, -0.002, 3.0)
    assert s.bottle.fill == "full" and s.script.grasp_force == 3.0
    assert s.plant_config.contact_model == "hydroelastic_with_fallback"
    # The loaded scenario is unchanged.
    assert (dataclasses.asdict(scenario.placement), scenario.bottle.fill) == before
    assert scenario.plant_config.contact_model == "point" and scenario.script.grasp_force == 2.0
    with pytest.raises(ScenarioError, match="placement.offset_y") as info:
        apply_arguments(scenario, _args(offset_y=0.5))
    assert "\n" not in str(info.value)


def test_bad_scenario_values_are_one_line_errors(tmp_path):
    text = open(load_scenario("grasp").source).read()
    for old, new, key in (("gamma_lim_deg: 10.0", "gamma_lim_deg: -1.0",
                           "drivers.hand.cascade.check.gamma_lim_deg"),
                          ("loop: linear", "loop: simulink", "drivers.hand.cascade.loop"),
                          ("ramp_time: 0.2", "ramp_time: -1.0", "payload.ramp_time")):
        path = tmp_path / "bad.scenario.yaml"
        path.write_text(text.replace(old, new))
        with pytest.raises(ScenarioError, match=key) as info:
            load_scenario(path)
        assert "\n" not in str(info.value)


@pytest.mark.parametrize("situation", list(SITUATIONS))
def test_each_situation_of_fig_4_is_produced_and_classified(built, situation):
    run = run_placement(built, SITUATIONS[situation], "half")
    assert run.truth.situation == situation, run.truth
    assert run.check == situation, (run.gamma_deg, run.force_error_N)
    if situation == "valid":
        assert run.truth.between_fingers and np.all(run.gamma_deg < 10)


def test_the_same_diagram_simulated_twice_repeats_its_run(built):
    """Every state is in the context (the payload latch, the noise is a function of time):
    two runs of one built diagram give bit-identical check outputs."""
    a, b = (run_placement(built, SITUATIONS["valid"], "full", until=0.8) for _ in range(2))
    assert a.check == b.check
    np.testing.assert_array_equal(a.contact_force, b.contact_force)
    np.testing.assert_array_equal(a.force_error_N, b.force_error_N)
    assert type(built.driver("grasp_check")).__name__ == "FrictionConeGraspCheck"


@pytest.mark.slow
def test_python_and_linear_finger_loops_give_the_same_verdicts(scenario):
    """The grasp diagram with the finger loop as Python systems (``loop: python``) and as
    Drake's C++ blocks (the default): the same verdict on the valid and the not-enclosed
    placement, f_ext within 0.1 % (≈ 4 mN of 3.5 N). The loops agree to rounding (1e-9 in
    tests/hand/test_finger_loop_blocks.py); a second of closed-loop contact amplifies that,
    by how much depends on the trajectory: 0.1 mN with the controller plant's hand as welded
    links, 1.5 mN (4e-4 relative) once it became one rigid body (the same M to 1e-12)."""
    runs = {}
    for loop in ("python", "linear"):
        hand = dataclasses.replace(scenario.drivers.hand, cascade=dataclasses.replace(
            scenario.drivers.hand.cascade, loop=loop))
        s = dataclasses.replace(scenario, drivers=dataclasses.replace(scenario.drivers,
                                                                      hand=hand))
        built = build_diagram(s)
        runs[loop] = [run_placement(built, SITUATIONS[name], "half")
                      for name in ("valid", "not_enclosed")]
    for python, linear in zip(runs["python"], runs["linear"]):
        assert python.check == linear.check == python.truth.situation
        np.testing.assert_allclose(linear.contact_force, python.contact_force, rtol=0,
                                   atol=1e-3 * np.abs(python.contact_force).max())


def random_placements(rng, n):
    """``n`` placements across all four situations and their boundaries: the depth offset
    stratified over −5…130 mm (one draw in each of n equal bins, so the valid/not-enclosed
    boundary at 20–30 mm, where the check is known to miss, gets its share), with random
    height (±20 mm), lateral (±2 mm), roll and pitch (±2°) and fill: (placement, fill)."""
    lo, hi = -0.005, 0.130
    edges = lo + (hi - lo) * (np.arange(n) + rng.uniform(size=n)) / n
    out = []
    for z in rng.permutation(edges):
        placement = GraspPlacement(
            offset_x=float(rng.uniform(-0.02, 0.02)), offset_y=float(rng.uniform(-0.002, 0.002)),
            offset_z=float(z), roll_deg=float(rng.uniform(-2.0, 2.0)),
            pitch_deg=float(rng.uniform(-2.0, 2.0)))
        out.append((placement, str(rng.choice(sorted(BOTTLE_FILL_MASS_KG)))))
    return out


#: What the randomized test measures (seed 4, 30 placements, point contact): 28 of 30 agree
#: with the ground truth. The two misses are on boundaries: a bottle 25.6 mm further out than
#: planned that the check calls valid while its contacts sit at the equator (the known
#: 20–30 mm zone: the torque signature is still the planned grasp's, but the bottle is
#: between thumb and fingers), and one at 57 mm called pushed out while one finger still
#: reaches past the equator.
RANDOM_RIGHT = 28
#: Agreement may drop by this many placements (changes of the contact solver, of the
#: noise) before the test fails.
RANDOM_TOLERANCE = 2
#: Depth offsets (m) inside which a miss is a boundary case, as measured: valid/not enclosed
#: (truth changes at 19–27 mm), not enclosed/pushed out (51–62 mm), pushed out/no contact
#: (77–83 mm), each widened by a few mm for the placements' other offsets.
BOUNDARY_ZONES = ((0.015, 0.035), (0.048, 0.066), (0.073, 0.087))


@pytest.mark.slow
def test_randomized_placements_across_the_boundaries(built, scenario):
    """30 placements across the four situations and their boundaries (stratified depth,
    random height, lateral offset, rotations, fill): the check agrees with the ground truth
    on the measured RANDOM_RIGHT = 28/30 (93 %, ± RANDOM_TOLERANCE = 2), every miss is on a
    boundary, and it never says valid unless the bottle is between thumb and fingers."""
    rng = np.random.default_rng(scenario.simulation.seed + 4)
    confusion, misses = collections.Counter(), []
    for placement, fill in random_placements(rng, 30):
        run = run_placement(built, placement, fill)
        truth = run.truth
        confusion[truth.situation, run.check] += 1
        if truth.situation != run.check:
            misses.append((round(1000 * placement.offset_z, 1), truth.situation, run.check))
        if run.check == "valid":  # the safety property (the 20–30 mm zone may say valid)
            assert truth.between_fingers, (placement, fill, truth)
    right = sum(v for (t, c), v in confusion.items() if t == c)
    print(f"\ngrasp check: {right}/30 right; misses (offset_z mm, truth, check): {misses}; "
          f"confusion (truth, check): {dict(confusion)}")
    assert {t for t, _ in confusion} == set(SITUATIONS)  # every situation was produced
    assert abs(right - RANDOM_RIGHT) <= RANDOM_TOLERANCE, (right, misses)
    for z_mm, truth, check in misses:
        assert any(1000 * a <= z_mm <= 1000 * b for a, b in BOUNDARY_ZONES), (z_mm, truth, check)


def _push(plant, body, force_N):
    """A horizontal push of ``force_N`` at ``body``'s origin, world frame."""
    push = ExternallyAppliedSpatialForce()
    push.body_index = body.index()
    push.p_BoBq_B = np.zeros(3)
    push.F_Bq_W = SpatialForce(np.zeros(3), np.array([force_N, 0.0, 0.0]))
    return [push]


@pytest.mark.slow
def test_full_bottle_lift_with_default_thresholds_and_a_push_during_it():
    """Payload feedback: the full bottle (0.55 kg, the heaviest) is grasped, lifted 10 cm and
    held with the kernel's default contact thresholds and no contact is detected (without
    the payload its weight reads 1.6× the wrist's threshold at the start of the lift); from
    the same context in mid-lift a 20 N push on link4 is detected within 50 ms."""
    s = load_scenario("grasp")
    s = dataclasses.replace(s, bottle=dataclasses.replace(s.bottle, fill="full"),
                            recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    script = s.script
    context = built.create_context()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    t_push = script.check_time + 0.4  # mid-lift, the payload fully in the model
    simulator.AdvanceTo(t_push)
    station = built.station
    sc = station.diagram.GetMyContextFromRoot(context)
    assert station.output("arm.contact").Eval(sc)[0] == 0
    assert built.part("payload").get_output_port_payload_kg().Eval(
        built.part("payload").GetMyContextFromRoot(context))[0] == pytest.approx(0.55)
    pushed = context.Clone()
    simulator.AdvanceTo(s.simulation.duration)
    m = built.metrics(built.create_context(), context)
    print(f"\nfull bottle lift: {json.dumps({k: m[k] for k in ('grasp_state', 'lift_slip_m', 'lift_height_m', 'arm_contact_detected', 'peak_external_torque_ratio')})}")
    assert m["grasp_state"] == "valid" and m["grasp_state_final"] == "valid"
    assert not m["arm_contact_detected"]
    assert m["peak_external_torque_ratio"] < 0.95
    assert m["lift_slip_m"] < 0.005
    # The payload's weight is compensated: the TCP rises the full 10 cm (2 % sag allowed).
    assert m["lift_height_m"] > 0.098
    assert m["payload_kg_final"] == pytest.approx(0.55)
    # The same context, pushed.
    link4 = station.plant.GetBodyByName("link4", station.arm)
    station.input("applied_spatial_force").FixValue(
        station.diagram.GetMyMutableContextFromRoot(pushed), _push(station.plant, link4, 20.0))
    push_sim = Simulator(built.diagram, pushed)
    push_sim.Initialize(InitializeParams(suppress_initialization_events=True))  # mid-run
    detected = None
    while pushed.get_time() < t_push + 0.2 and detected is None:
        push_sim.AdvanceTo(pushed.get_time() + 0.005)
        if station.output("arm.contact").Eval(station.diagram.GetMyContextFromRoot(pushed))[0]:
            detected = pushed.get_time() - t_push
    assert detected is not None and detected <= 0.05, detected


def test_cli_run_writes_the_metrics(tmp_path, capsys):
    out = tmp_path / "grasp"
    code = main(["run", "grasp", "--offset-y", "0.01", "--no-html", "--no-progress",
                 "--duration", "0.5", "--out", str(out)])
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["grasp_state"] == "no_contact"  # 0.5 s: still approaching
    assert "lift_slip_m" in metrics and metrics["lift_slip_m"] is None  # stopped before lift
    assert metrics["sim_time_s"] == pytest.approx(0.5)
    assert metrics["realtime_factor"] == pytest.approx(
        metrics["sim_time_s"] / metrics["wall_time_s"], rel=1e-6)
    assert metrics["placement"]["offset_y"] == 0.01
    assert not metrics["arm_contact_detected"]
    assert (out / "figure.png").stat().st_size > 10_000


#: Point vs hydroelastic contact (the aligned grasp, half-full bottle, the whole script):
#: same verdict at the check and at the end; slip and lift within these tolerances, m
#: (measured: slip 0.74 vs 0.58 mm, lift 99.5 vs 100.3 mm).
CONTACT_SLIP_TOLERANCE_M = 0.001
CONTACT_LIFT_TOLERANCE_M = 0.002


@pytest.mark.slow
def test_point_and_hydroelastic_contact_agree():
    """Hydroelastic (the validation option, ≈ 3× slower) against point contact (the
    default): the same grasp state at the check time and at the end, the bottle's slip in
    the hand within 1 mm and its lift within 2 mm."""
    out = {}
    for contact in ("point", "hydroelastic"):
        s = apply_arguments(load_scenario("grasp"), _args(contact=contact))
        s = dataclasses.replace(s, recording=dataclasses.replace(s.recording, html=False))
        out[contact] = simulate(build_diagram(s), progress=False, record=False).metrics
    keys = ("grasp_state", "grasp_state_final", "lift_slip_m", "lift_height_m",
            "arm_contact_detected")
    print(f"\npoint vs hydroelastic: {json.dumps({c: {k: m[k] for k in keys} for c, m in out.items()})}")
    point, hydro = out["point"], out["hydroelastic"]
    assert point["grasp_state"] == hydro["grasp_state"] == "valid"
    assert point["grasp_state_final"] == hydro["grasp_state_final"] == "valid"
    assert abs(point["lift_slip_m"] - hydro["lift_slip_m"]) < CONTACT_SLIP_TOLERANCE_M
    assert abs(point["lift_height_m"] - hydro["lift_height_m"]) < CONTACT_LIFT_TOLERANCE_M
    assert not point["arm_contact_detected"] and not hydro["arm_contact_detected"]
