"""FingerTorqueNoise: the torque sensors' unit noise as a pure function of (seed, time)."""

import numpy as np
import pytest

from assistive_drake.hand.finger_torque_noise import FingerTorqueNoise
from assistive_drake.hand.finger_torque_sensor import FingerTorqueSensorParams, noise_block


def _at(system, t):
    context = system.CreateDefaultContext()
    context.SetTime(t)
    return system.get_output_port_noise().Eval(context)


def test_port_and_samples_are_the_sensor_blocks():
    params = FingerTorqueSensorParams()
    noise = FingerTorqueNoise(15, params, seed=3)
    assert noise.get_output_port_noise().get_name() == "noise"
    assert noise.get_output_port_noise().size() == 15
    k = 7
    np.testing.assert_array_equal(_at(noise, k * params.period), noise_block(3, 0, 15)[k])
    # Across a block boundary (B = 1024 samples): row 1 of block 1.
    np.testing.assert_array_equal(_at(noise, 1025 * params.period), noise_block(3, 1, 15)[1])


def test_reproducible_across_instances_and_seeded():
    params = FingerTorqueSensorParams()
    t = 0.123
    a, b = FingerTorqueNoise(5, params, seed=1), FingerTorqueNoise(5, params, seed=1)
    np.testing.assert_array_equal(_at(a, t), _at(b, t))
    assert not np.array_equal(_at(a, t), _at(FingerTorqueNoise(5, params, seed=2), t))
    samples = np.array([_at(a, k * params.period) for k in range(2000)])
    assert abs(samples.mean()) < 0.05 and samples.std() == pytest.approx(1.0, rel=0.05)


@pytest.mark.parametrize("n,seed", [(0, 0), (3, -1), (2.5, 0)])
def test_bad_arguments(n, seed):
    with pytest.raises(ValueError, match="FingerTorqueNoise"):
        FingerTorqueNoise(n, seed=seed)
