"""TcpKinematics: pose and spatial velocity of the TCP against the plant's own kinematics."""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd

from assistive_drake.control import TcpKinematics, TcpKinematics_
from assistive_drake.pose import pose_from_vector

from kernel_fixtures import REST_Q, robot_plant


def test_pose_and_velocity():
    plant = robot_plant()
    k = TcpKinematics(plant)
    assert k.get_input_port_estimated_state().get_name() == "estimated_state"
    assert k.get_output_port_X_WT().get_name() == "X_WT" and k.get_output_port_X_WT().size() == 7
    assert k.get_output_port_V_WT().get_name() == "V_WT" and k.get_output_port_V_WT().size() == 6
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, v = REST_Q + rng.uniform(-0.3, 0.3, 7), rng.uniform(-1, 1, 7)
        ctx = k.CreateDefaultContext()
        k.get_input_port_estimated_state().FixValue(ctx, np.r_[q, v])
        pc = plant.CreateDefaultContext()
        plant.SetPositionsAndVelocities(pc, np.r_[q, v])
        tcp = plant.GetFrameByName("tcp")
        assert pose_from_vector(k.get_output_port_X_WT().Eval(ctx)).IsNearlyEqualTo(
            tcp.CalcPoseInWorld(pc), 1e-12)
        V = tcp.CalcSpatialVelocityInWorld(pc)
        np.testing.assert_allclose(k.get_output_port_V_WT().Eval(ctx),
                                   np.r_[V.rotational(), V.translational()], atol=1e-12)
    assert isinstance(k.ToAutoDiffXd(), TcpKinematics_[AutoDiffXd])
