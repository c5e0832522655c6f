"""The one-finger-joint rig of the hand tests: cascade, drive, torque sensor, a spring.

The joint is a revolute joint carrying the inertia of hand5's proximal finger joint, in a
discrete plant at 1 ms. Contact is an environment spring τ_e = −k_e q, applied to the plant as
a generalized force and read by the torque sensor (as the plant's generalized contact force
would be), so the closed loop is linear and its poles can be written down by hand.
"""

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RevoluteJoint, RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

from assistive_drake.hand import (FingerJointDrive, FingerJointDriveParams, FingerPdCascade,
                                  FingerTorqueSensor, FingerTorqueSensorParams)

H = 0.001
INERTIA = 3.8e-4    # kg m², hand5's proximal joint (the model's mass matrix diagonal)
DAMPING = 0.01      # N m s/rad, hand5's joint damping
GAINS = dict(kp=0.5, kd=0.016, k_t=0.25, k_j=0.0001)
TAU_DRIVE = 0.002


def joint_plant(inertia=INERTIA, damping=DAMPING, time_step=H):
    plant = MultibodyPlant(time_step=time_step)
    body = plant.AddRigidBody("phalanx", SpatialInertia.MakeFromCentralInertia(
        0.05, [0, 0, 0], RotationalInertia(inertia, inertia, inertia)))
    joint = plant.AddJoint(RevoluteJoint("flexion", plant.world_frame(), body.body_frame(),
                                         [1, 0, 0], damping))
    plant.AddJointActuator("flexion_drive", joint, effort_limit=np.inf)
    plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    # A periodic discrete update (not the sampled-output-port unrestricted update), so the
    # one-step map can be differentiated.
    plant.SetUseSampledOutputPorts(False)
    plant.Finalize()
    return plant


def finger_loop(q_desired=0.0, k_e=0.0, gains=GAINS, noise_std=0.0, time_constant=TAU_DRIVE,
                effort=10.0, inertia=INERTIA, damping=DAMPING):
    """Diagram: plant + cascade + drive + sensor (+ spring). Returns (diagram, parts)."""
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", joint_plant(inertia, damping))
    cascade = builder.AddNamedSystem("cascade", FingerPdCascade(
        [gains["kp"]], [gains["kd"]], gains["k_t"], gains["k_j"], H))
    drive = builder.AddNamedSystem("drive", FingerJointDrive(
        [effort], FingerJointDriveParams(time_constant=time_constant, period=H)))
    sensor = builder.AddNamedSystem("sensor", FingerTorqueSensor(
        1, FingerTorqueSensorParams(noise_std=noise_std, period=H), seed=3))
    spring = builder.AddNamedSystem("environment", MatrixGain(np.array([[-k_e, 0.0]])))
    target = builder.AddNamedSystem("q_desired", ConstantVectorSource([q_desired]))
    builder.Connect(plant.get_state_output_port(), spring.get_input_port())
    builder.Connect(spring.get_output_port(), plant.get_applied_generalized_force_input_port())
    builder.Connect(spring.get_output_port(), sensor.get_input_port_generalized_contact_forces())
    builder.Connect(plant.get_state_output_port(), cascade.get_input_port_estimated_state())
    builder.Connect(target.get_output_port(), cascade.get_input_port_desired_position())
    builder.Connect(sensor.get_output_port_measured_torque(),
                    cascade.get_input_port_measured_torque())
    builder.Connect(cascade.get_output_port_commanded_torque(),
                    drive.get_input_port_commanded_torque())
    builder.Connect(drive.get_output_port_actuation(), plant.get_actuation_input_port())
    diagram = builder.Build()
    return diagram, dict(plant=plant, cascade=cascade, drive=drive, sensor=sensor,
                         target=target)


def discrete_model(k_e=0.0, gains=GAINS, time_constant=TAU_DRIVE, inertia=INERTIA,
                   damping=DAMPING, implicit_contact=False):
    """The loop's one-step map x⁺ = A x + B q_d written down by hand.

    x = [q, v, τ_drive, τ_fm, τ_f(k−1), τ_fd, τ_f]; all updates read the values at step k:
      plant (implicit joint damping): v⁺ = (I v + h (τ_drive − k_e q)) / (I + h b), q⁺ = q + h v⁺
      drive:   τ_drive⁺ = τ_drive + α (τ_fm − τ_drive)
      cascade: τ_fd⁺ = K_P (q_d − q) − K_D v
               τ_fm⁺ = τ_fd⁺ + K_T (τ_fd⁺ − τ_f) − K_J (τ_f − τ_f(k−1)) / h,  τ_f(k−1)⁺ = τ_f
      sensor:  τ_f⁺ = −τ_e = k_e q
    With ``implicit_contact`` the spring acts at the end of the step as SAP's contact does
    (v⁺ = (I v + h (τ_drive − k_e q)) / (I + h b + h² k_e)); the sensor still reads it a
    sample late.
    """
    kp, kd, kt, kj = gains["kp"], gains["kd"], gains["k_t"], gains["k_j"]
    h, I, b = H, inertia, damping
    alpha = 1.0 - np.exp(-h / time_constant)
    A = np.zeros((7, 7))
    Bq = np.zeros(7)
    den = I + h * b + (h * h * k_e if implicit_contact else 0.0)
    A[1, 0], A[1, 1], A[1, 2] = -h * k_e / den, I / den, h / den          # v⁺
    A[0] = h * A[1]
    A[0, 0] += 1.0                                                        # q⁺
    A[2, 2], A[2, 3] = 1.0 - alpha, alpha                                 # drive
    fd = np.array([-kp, -kd, 0, 0, 0, 0, 0])                              # τ_fd⁺ (no q_d)
    A[5] = fd
    Bq[5] = kp
    A[3] = (1 + kt) * fd
    A[3, 6] += -kt - kj / h
    A[3, 4] += kj / h
    Bq[3] = (1 + kt) * kp
    A[4, 6] = 1.0
    A[6, 0] = k_e
    return A, Bq


def continuous_poles(k_e=0.0, gains=GAINS, inertia=INERTIA, damping=DAMPING):
    """Roots of I s² + (b + (1+K_T) K_D + K_J k_e) s + (1+K_T)(K_P + k_e): the loop without
    its sample delays and drive lag."""
    kp, kd, kt, kj = gains["kp"], gains["kd"], gains["k_t"], gains["k_j"]
    return np.roots([inertia, damping + (1 + kt) * kd + kj * k_e, (1 + kt) * (kp + k_e)])


def linearize_discrete(diagram, context):
    """A of x⁺ = A x (+ …) for a discrete diagram at ``context``: the Jacobian of its one-step
    map, by AutoDiff of ``EvalUniquePeriodicDiscreteUpdate``.

    ``pydrake.systems.primitives.Linearize`` does the same but refuses a context with more than
    one discrete state group, and a closed loop of plant, cascade, drive and sensor has four.
    Rows and columns follow the diagram's discrete state groups in order.
    """
    from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
    ad = diagram.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    ctx.SetTimeStateAndParametersFrom(context)
    for i in range(diagram.num_input_ports()):  # a lone system's fixed inputs
        port = diagram.get_input_port(i)
        if port.HasValue(context):
            ad.get_input_port(i).FixValue(ctx, port.Eval(context))
    sizes = [context.get_discrete_state(i).size()
             for i in range(context.num_discrete_state_groups())]
    x = np.concatenate([context.get_discrete_state(i).value() for i in range(len(sizes))])
    x_ad = InitializeAutoDiff(x).reshape(-1)
    start = 0
    for i, n in enumerate(sizes):
        ctx.get_mutable_discrete_state(i).SetFromVector(x_ad[start:start + n])
        start += n
    update = ad.EvalUniquePeriodicDiscreteUpdate(ctx)
    x_next = np.concatenate([update.get_vector(i).CopyToVector() for i in range(len(sizes))])
    return ExtractGradient(x_next)


def test_rig_is_the_hand_written_loop():
    """The rig's one-step map (AutoDiff of the diagram) is :func:`discrete_model`."""
    for k_e in (0.0, 5.0):
        diagram, _ = finger_loop(k_e=k_e)
        A = linearize_discrete(diagram, diagram.CreateDefaultContext())
        expected, _ = discrete_model(k_e=k_e)
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)),
                                   np.sort_complex(np.linalg.eigvals(expected)), atol=1e-9)
