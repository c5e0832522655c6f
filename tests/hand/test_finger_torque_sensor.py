"""FingerTorqueSensor: −(generalized contact force) + seeded noise, sampled at 1 kHz."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import Linearize

from assistive_drake.hand import FingerTorqueSensor, FingerTorqueSensor_, FingerTorqueSensorParams

from test_finger_rig import GAINS, finger_loop

H = 0.001


def make(noise_std=0.0, seed=0, n=3):
    return FingerTorqueSensor(n, FingerTorqueSensorParams(noise_std=noise_std, period=H), seed)


def test_ports():
    s = make()
    assert s.get_input_port_generalized_contact_forces().get_name() == \
        "generalized_contact_forces"
    assert s.get_input_port_generalized_contact_forces().size() == 3
    assert s.get_output_port_measured_torque().get_name() == "measured_torque"
    assert s.get_output_port_measured_torque().size() == 3
    assert not s.HasDirectFeedthrough(0, 0)


def test_reads_minus_the_contact_force_one_sample_later():
    s = make()
    ctx = s.CreateDefaultContext()
    s.get_input_port_generalized_contact_forces().FixValue(ctx, [0.1, -0.2, 0.05])
    np.testing.assert_allclose(s.get_output_port_measured_torque().Eval(ctx), np.zeros(3))
    update = s.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value()
    np.testing.assert_allclose(update, [-0.1, 0.2, -0.05], atol=1e-15)


def test_noise_is_seeded_white_and_has_the_given_std():
    sigma = 0.002
    s = make(noise_std=sigma, seed=7, n=15)
    samples = np.array([s.noise(k) for k in range(4000)])
    assert samples.std() == pytest.approx(sigma, rel=0.03)
    assert abs(samples.mean()) < 4 * sigma / np.sqrt(samples.size)
    lag1 = np.mean(samples[1:] * samples[:-1]) / sigma**2
    assert abs(lag1) < 0.03
    # A pure function of (seed, k): the same in any order, other seeds differ.
    again = make(noise_std=sigma, seed=7, n=15)
    for k in (3999, 0, 1500, 1024, 1023):
        np.testing.assert_array_equal(again.noise(k), samples[k])
    assert not np.allclose(make(noise_std=sigma, seed=8, n=15).noise(5), samples[5])


def test_update_adds_the_noise_of_its_sample():
    s = make(noise_std=0.001, seed=2)
    ctx = s.CreateDefaultContext()
    s.get_input_port_generalized_contact_forces().FixValue(ctx, [0.3, 0.0, -0.3])
    ctx.SetTime(0.017)
    update = s.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value()
    np.testing.assert_allclose(update, np.array([-0.3, 0.0, 0.3]) + s.noise(17), atol=1e-15)


def test_bad_arguments():
    with pytest.raises(ValueError, match="num_joints"):
        FingerTorqueSensor(0)
    with pytest.raises(ValueError, match="noise_std"):
        FingerTorqueSensor(3, FingerTorqueSensorParams(noise_std=-1.0))
    with pytest.raises(ValueError, match="seed"):
        FingerTorqueSensor(3, seed=-1)


def test_autodiff_and_linearize():
    s = make()
    assert isinstance(s.ToAutoDiffXd(), FingerTorqueSensor_[AutoDiffXd])
    ctx = s.CreateDefaultContext()
    s.get_input_port_generalized_contact_forces().FixValue(ctx, np.zeros(3))
    lin = Linearize(s, ctx)
    np.testing.assert_allclose(lin.A(), np.zeros((3, 3)), atol=1e-12)
    np.testing.assert_allclose(lin.B(), -np.eye(3), atol=1e-12)
    np.testing.assert_allclose(lin.C(), np.eye(3), atol=1e-12)


def test_closed_loop_reads_the_contact_torque_at_rest():
    """A finger joint pressing on a spring: the sensor reads the torque the joint transmits,
    k_e q (= τ_fd at rest), within its noise."""
    k_e, q_d = 3.0, 0.4
    diagram, parts = finger_loop(q_desired=q_d, k_e=k_e, noise_std=0.0005)
    sim = Simulator(diagram)
    sim.AdvanceTo(1.0)
    ctx = sim.get_context()
    plant, sensor = parts["plant"], parts["sensor"]
    q = plant.GetPositions(plant.GetMyContextFromRoot(ctx))[0]
    tau_f = sensor.get_output_port_measured_torque().Eval(sensor.GetMyContextFromRoot(ctx))[0]
    assert tau_f == pytest.approx(k_e * q, abs=5 * 0.0005)
    assert tau_f == pytest.approx(GAINS["kp"] * (q_d - q), abs=5 * 0.0005)
