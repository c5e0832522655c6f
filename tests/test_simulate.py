"""Simulation: progress, metrics, the self-contained HTML replay, and runs reproducible bit
for bit (from the scenario's seed, and when the same built diagram runs twice)."""

import base64
import dataclasses
import re
import time

import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.build import build_diagram
from assistive_drake.drivers import HandDriver
from assistive_drake.drivers.hand import HandCascadeParams
from assistive_drake.hand import HandMode
from assistive_drake.parts import finish
from assistive_drake.simulate import simulate, write_html, write_metrics
from assistive_drake.station import add_station

#: Metrics that time the run, so differ between identical runs.
TIMING = ("wall_time_s", "realtime_factor", "build_time_s")


@pytest.fixture(scope="module")
def recorded_run(scene, tmp_path_factory):
    meshcat = Meshcat()
    built = build_diagram(scene, meshcat)
    start = time.perf_counter()
    result = simulate(built, 0.3, progress=False)
    elapsed = time.perf_counter() - start
    html = write_html(built, tmp_path_factory.mktemp("replay") / "replay.html")
    return built, result, html, elapsed


def test_metrics(recorded_run):
    built, result, _, elapsed = recorded_run
    m = result.metrics
    assert m["sim_time_s"] == pytest.approx(0.3)
    assert m["sim_time_s"] == result.simulator.get_context().get_time()
    # The loop's own wall time: inside the call's, in seconds (not ms, not the build).
    assert 0 < m["wall_time_s"] <= elapsed
    assert m["realtime_factor"] == m["sim_time_s"] / m["wall_time_s"]
    assert m["build_time_s"] == built.build_time_s
    assert m["seed"] == built.scenario.simulation.seed
    assert m["time_step_s"] == built.scenario.plant_config.time_step
    assert m["bottle_mass_kg"] == pytest.approx(0.30)


def test_html_is_self_contained_and_animated(recorded_run):
    _, _, html, _ = recorded_run
    text = html.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:500].lower()
    # No network needed to open it: no external scripts, styles or fetches.
    assert not re.search(r"<script[^>]+src\s*=\s*[\"']?(https?:)?//", text, re.I)
    assert not re.search(r"<link[^>]+href\s*=\s*[\"']?(https?:)?//", text, re.I)
    # The scene and the recording are embedded as base64 msgpack commands for the viewer.
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)',
                       text)
    assert blobs
    commands = b"".join(base64.b64decode(b) for b in blobs)
    assert b"set_animation" in commands  # the animation itself
    for model in (b"arm7", b"hand5", b"bottle", b"seated_user", b"table"):
        assert b"/drake/visualizer/" + model in commands, model


def test_bottle_rests_and_arm_holds_for_two_seconds(scene):
    result = simulate(build_diagram(scene), 2.0, progress=False, record=False)
    m = result.metrics
    assert m["bottle_displacement_m"] < 1e-3
    assert m["tcp_drift_m"] < 5e-3


def _state(context) -> np.ndarray:
    """Every number of a context's state: continuous, then each discrete group."""
    return np.concatenate(
        [context.get_continuous_state_vector().CopyToVector()]
        + [context.get_discrete_state(i).CopyToVector()
           for i in range(context.num_discrete_state_groups())])


def _noisy_hand(scene, seed: int):
    """The held scene with the hand on its finger cascade, whose joint torque sensors add
    white noise drawn from the scenario's seed, holding the hand open (composed from the
    station alone: the scene diagram itself draws no random numbers)."""
    scenario = dataclasses.replace(
        scene, name="noisy_hand",
        drivers=dataclasses.replace(scene.drivers, hand=HandDriver(
            model_instance="hand5", cascade=HandCascadeParams())),
        simulation=dataclasses.replace(scene.simulation, seed=seed))
    assert scenario.drivers.hand.cascade.sensor.noise_std > 0
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    command = builder.AddNamedSystem("hand_command",
                                     ConstantVectorSource([float(HandMode.OPEN), 0.0]))
    builder.Connect(command.get_output_port(), station.input("hand.command"))
    return finish(builder, station)


def _run(built):
    result = simulate(built, 0.1, progress=False, record=False)
    metrics = {k: v for k, v in result.metrics.items() if k not in TIMING}
    return metrics, _state(result.simulator.get_context())


@pytest.mark.slow
def test_run_is_reproducible_bit_for_bit_from_its_seed(scene):
    """A diagram that draws random numbers: the same seed gives the same run to the last bit
    (in a fresh build, and when the same built diagram runs again), another seed another
    run — so the seed is what the noise is drawn from."""
    built = _noisy_hand(scene, seed=7)
    metrics, state = _run(built)
    again = _run(built)
    rebuilt = _run(_noisy_hand(scene, seed=7))
    other = _run(_noisy_hand(scene, seed=8))
    for run in (again, rebuilt):
        assert run[0] == metrics
        assert np.array_equal(run[1], state)
    assert other[0]["seed"] == 8
    assert not np.array_equal(other[1], state)
    hand = built.station.plant.num_multibody_states(built.station.hand)
    assert hand > 0 and np.all(np.isfinite(other[1]))


@pytest.mark.parametrize("name,duration,keys", [
    ("scene", 0.2, {"tcp_drift_m", "bottle_displacement_m", "bottle_mass_kg"}),
    pytest.param("reach", 0.5, {"tracking_rmse_m", "max_wall_penetration_m",
                                "peak_contact_force_N"}, marks=pytest.mark.slow),
])
def test_same_built_diagram_twice_gives_identical_metrics(name, duration, keys):
    """Nothing of a run is kept on the Python objects (reach: the control kernel's integrator,
    observer and detector, its cache entries): a second simulate() of the same BuiltDiagram
    starts from its default context and ends where the first did."""
    from assistive_drake.scenario_files import load_scenario
    built = build_diagram(load_scenario(name))
    first = simulate(built, duration, progress=False, record=False)
    second = simulate(built, duration, progress=False, record=False)
    a = {k: v for k, v in first.metrics.items() if k not in TIMING}
    b = {k: v for k, v in second.metrics.items() if k not in TIMING}
    assert keys <= set(a)
    assert a == b
    assert np.array_equal(_state(first.simulator.get_context()),
                          _state(second.simulator.get_context()))


def test_bad_duration(scene):
    with pytest.raises(ValueError, match="duration must be > 0"):
        simulate(build_diagram(scene), -1.0, progress=False, record=False)


def test_write_metrics(tmp_path):
    path = write_metrics({"b": 1, "a": 2.5}, tmp_path / "x" / "metrics.json")
    assert path.read_text().startswith('{\n  "a": 2.5')


def _raising_done(error):
    def done(context):
        if context.get_time() >= 0.05:
            raise error
        return False
    return done


def _chain(interrupt):
    error = SystemError("CPUDispatcher(impedance_step) returned a result with an exception set")
    error.__cause__ = interrupt
    return error


@pytest.mark.parametrize("error", [KeyboardInterrupt(), _chain(KeyboardInterrupt())],
                         ids=["plain", "wrapped-by-numba"])
def test_ctrl_c_in_a_live_run_ends_it_with_metrics(scene, error):
    """Ctrl-C may land inside a compiled function, which re-raises it as a SystemError
    whose cause is the KeyboardInterrupt: a live run still ends with its metrics."""
    built = dataclasses.replace(build_diagram(scene), done=_raising_done(error))
    result = simulate(built, 1.0, progress=False, record=False, live=True,
                      target_realtime_rate=0.0)
    assert result.metrics["interrupted"] is True
    assert 0.05 <= result.metrics["sim_time_s"] < 1.0


@pytest.mark.parametrize("live,error,raised", [
    (False, KeyboardInterrupt(), KeyboardInterrupt),
    (False, _chain(KeyboardInterrupt()), SystemError),
    (True, SystemError("a real failure"), SystemError),
    (True, RuntimeError("plant diverged"), RuntimeError),
])
def test_other_failures_and_ctrl_c_outside_live_runs_propagate(scene, live, error, raised):
    built = dataclasses.replace(build_diagram(scene), done=_raising_done(error))
    with pytest.raises(raised):
        simulate(built, 1.0, progress=False, record=False, live=live, target_realtime_rate=0.0)


def test_a_body_that_falls_out_of_the_world_ends_the_run_with_its_reason():
    """Nothing falls forever: the grasp scene's bottle started 2 m below the floor ends the
    run at its first chunk, the metrics say why, and success is false."""
    from pydrake.math import RigidTransform
    from assistive_drake.scenario_files import load_scenario
    s = load_scenario("grasp")
    s = dataclasses.replace(s, recording=dataclasses.replace(s.recording, html=False))
    built = build_diagram(s)
    make = built.create_context

    def below_the_floor():
        context = make()
        plant = built.station.plant
        plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(context),
                              plant.GetBodyByName("bottle_link"), RigidTransform([0, 0, -2.0]))
        return context

    built.create_context = below_the_floor
    m = simulate(built, 2.0, progress=False).metrics
    assert m["sim_time_s"] < 0.05
    assert "bottle_link fell out of the world" in m["end_reason"]
    assert m.get("success", False) is False
