"""The drinking task end to end: the main job with the default simulated participant."""

import dataclasses
import json

import pytest
from pydrake.multibody.math import SpatialVelocity

from assistive_drake import ScenarioError, build_diagram, load_scenario
from assistive_drake.cli import main
from assistive_drake.tasks import TaskOptions, apply_options


@pytest.fixture(scope="module")
def main_job(tmp_path_factory):
    """``assistive-drake run drinking`` (seed 0), without the replay (tested elsewhere)."""
    out = tmp_path_factory.mktemp("drinking")
    assert main(["run", "drinking", "--no-html", "--no-progress", "--out", str(out)]) == 0
    return out, json.loads((out / "metrics.json").read_text())


@pytest.mark.slow
def test_default_participant_drinks_and_puts_the_bottle_back(main_job):
    _, m = main_job
    assert m["success"] and m["task_complete"] and m["final_mode"] == "MOVE"
    assert m["max_wall_penetration_m"] <= 0.01
    assert not m["dropped"] and m["max_hold_gap_m"] < 0.05   # never dropped while held
    assert m["bottle_upright_error_m"] <= 0.04 and m["object_tilt_deg"] < 10.0
    skills = [target for _, _, target, _ in m["transitions"]]
    for skill in ("grasp", "lift", "drink_tilt", "drink", "drink_untilt", "release", "open",
                  "retract"):
        assert skill in skills
    # Who caused what: the user's triggers start grasp, drink, untilt and release; sensors
    # end the skills (grasp check, position, contact, timeout).
    causes = {target: cause for _, _, target, cause in m["transitions"]}
    for skill in ("grasp", "drink_tilt", "drink_untilt", "release"):
        assert causes[skill].startswith("user")
    assert causes["lift"].startswith("sensor: grasp_valid")
    assert causes["open"].startswith("sensor: contact")
    assert 0.1 < m["assistive_fraction"] < 0.9
    assert m["grasp_attempts"] >= 1 and m["failed_grasps"] == m["grasp_attempts"] - 1


@pytest.mark.slow
def test_main_job_writes_its_outputs(main_job):
    out, m = main_job
    assert (out / "timeline.png").stat().st_size > 20_000
    for key in ("sim_time_s", "wall_time_s", "realtime_factor", "task_time_s",
                "phase_times_s", "triggers"):
        assert key in m
    assert m["sim_time_s"] < 150.0  # it stops once the task is done
    assert m["task_time_s"] < m["sim_time_s"]


@pytest.mark.slow
def test_ideal_hmi_completes_the_task_and_puts_the_bottle_back_within_2_cm():
    """The participant's intention itself as the HMI (no neurons, no decoder)."""
    import dataclasses

    from assistive_drake import load_scenario
    from assistive_drake.build import build_diagram
    from assistive_drake.hmi_config import HmiConfig, IdealHmi
    from assistive_drake.simulate import simulate
    scenario = load_scenario("drinking")
    scenario = dataclasses.replace(scenario, hmi=HmiConfig(ideal=IdealHmi()))
    m = simulate(build_diagram(scenario), 90.0, progress=False, record=False).metrics
    assert m["success"] and m["final_mode"] == "MOVE" and not m["dropped"]
    path = [(target, cause) for _, _, target, cause in m["transitions"]]
    assert [t for t, _ in path] == ["grasp", "lift", "MOVE_WITH_OBJECT", "drink_tilt", "drink",
                                    "drink_untilt", "MOVE_WITH_OBJECT", "release", "open",
                                    "retract", "MOVE"]
    assert path[4][1].startswith("sensor: position")    # tilted to its goal at the mouth
    assert m["bottle_upright_error_m"] <= 0.02 and m["object_tilt_deg"] < 2.0
    assert m["failed_grasps"] == 0 and m["max_wall_penetration_m"] <= 0.01


@pytest.mark.parametrize("options,decoder,assisted,dims", [
    ({}, "decoder_2d.npz", True, 2),
    ({"assistance": False}, "decoder_3d.npz", False, 3),
    ({"dims": 3}, "decoder_3d.npz", True, 3),                 # 3-D with assistance
    ({"assistance": False, "dims": 2}, "decoder_2d.npz", False, 2),
])
def test_assistance_and_dims_options_pick_the_decoder(options, decoder, assisted, dims):
    scenario = load_scenario("drinking")
    s = apply_options(scenario, TaskOptions(**options))
    assert s.hmi.participant.decoder.endswith(decoder) and s.planner.assistance == assisted
    assert scenario.hmi.participant.decoder.endswith("decoder_2d.npz")  # not mutated
    assert build_diagram(s).part("hmi").dims == dims
    ideal = apply_options(scenario, TaskOptions(**options, hmi="ideal"))
    assert ideal.hmi.ideal.dims == dims


@pytest.mark.parametrize("options,message", [
    (TaskOptions(hmi="joystick"), "hmi: expected one of participant, ideal, udp, got 'joystick'"),
    (TaskOptions(dims=4), "dims: expected 2 or 3, got 4"),
    (TaskOptions(hmi="udp", udp_port=70000), "udp_port"),
])
def test_a_bad_task_option_is_a_one_line_error(options, message):
    with pytest.raises(ScenarioError, match=message) as e:
        apply_options(load_scenario("drinking"), options)
    assert "\n" not in str(e.value)


@pytest.mark.slow
def test_an_object_that_leaves_the_workspace_ends_the_trial_as_a_failure():
    """Nothing falls forever: the bottle pushed off the floor slab's edge (x = 3 m) falls,
    leaves the task's workspace box, and the run is over — a failure, with its reason."""
    from pydrake.math import RigidTransform
    from assistive_drake.hmi_config import HmiConfig, IdealHmi
    s = load_scenario("drinking")
    s = dataclasses.replace(s, hmi=HmiConfig(ideal=IdealHmi()),
                            recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    context = built.create_context()
    plant = built.station.plant
    pc = plant.GetMyMutableContextFromRoot(context)
    bottle = plant.GetBodyByName("bottle_link")
    plant.SetFreeBodyPose(pc, bottle, RigidTransform([2.9, 0.0, 0.15]))
    plant.SetFreeBodySpatialVelocity(pc, bottle, SpatialVelocity([0, 0, 0], [1.0, 0, 0]))
    initial = context.Clone()
    simulator = built.make_simulator(context)
    simulator.Initialize()
    t = 0.0
    while not built.done(context):
        t += 0.05
        assert t < 3.0, "the bottle is still inside the workspace after 3 s"
        simulator.AdvanceTo(t)
    m = built.metrics(initial, context)
    print(f"\nended at {t:.2f} s: {m['end_reason']}")
    assert not m["success"] and "bottle left the workspace" in m["end_reason"]
    assert "left the workspace" in built.summary(m)[0]
