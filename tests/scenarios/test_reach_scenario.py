"""The reach scenario: free tracking, a wall that holds, a table contact that stops the arm."""

import dataclasses

import pytest

from assistive_drake import build_diagram, load_scenario, simulate
from assistive_drake.scenarios.reach import ReachSegment


@pytest.fixture(scope="module")
def reach_run():
    return simulate(build_diagram(load_scenario("reach")), progress=False, record=False).metrics


@pytest.mark.slow
def test_reach_tracks_holds_the_wall_and_stops_on_the_table(reach_run):
    m = reach_run
    assert m["tracking_rmse_m"] < 0.01
    assert m["max_wall_penetration_m"] < 0.005
    assert m["contact_detected"]
    # The contact is the table: detected during the downward segment, not before.
    assert 6.0 < m["contact_detected_s"] < 11.0
    assert m["tcp_motion_after_stop_m"] < 0.005
    assert m["realtime_factor"] == pytest.approx(m["sim_time_s"] / m["wall_time_s"])
    print(f"\nreach: {m}")


@pytest.mark.slow
def test_release_style_contact_at_5_cm_per_s():
    """Straight down onto the table at 5 cm/s: detected, the arm stops; report the force."""
    s = dataclasses.replace(load_scenario("reach"), profile=[
        ReachSegment(name="over_the_table", duration=2.0, velocity=[0.01, 0.05, 0.0]),
        ReachSegment(name="down_to_table", duration=4.5, velocity=[0.0, 0.0, -0.05])])
    m = simulate(build_diagram(s), 6.5, progress=False, record=False).metrics
    assert m["contact_detected"]
    assert m["tcp_motion_after_stop_m"] < 0.005
    assert 0.0 < m["peak_contact_force_N"] < 65.0  # below ISO/TS 15066's face limit
    print(f"\nrelease-style contact: detected at {m['contact_detected_s']:.3f} s, "
          f"peak robot–table force {m['peak_contact_force_N']:.1f} N")


@pytest.mark.slow
def test_fused_and_modular_kernels_give_the_same_reach(reach_run):
    """The default (fused ArmControlKernel) and the six-system wiring compute the same laws."""
    s = load_scenario("reach")
    assert s.drivers.arm.kernel.fused  # reach_run used the fused kernel
    arm = dataclasses.replace(s.drivers.arm,
                              kernel=dataclasses.replace(s.drivers.arm.kernel, fused=False))
    modular = dataclasses.replace(s, drivers=dataclasses.replace(s.drivers, arm=arm))
    built = build_diagram(modular)
    assert built.station.diagram.HasSubsystemNamed("cartesian_impedance")
    m = simulate(built, progress=False, record=False).metrics
    for key in ("tracking_rmse_m", "max_wall_penetration_m", "contact_detected_s"):
        assert m[key] == pytest.approx(reach_run[key], rel=0.01), key
