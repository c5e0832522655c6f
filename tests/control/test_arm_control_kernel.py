"""ArmControlKernel: the fused kernel equals the six modular systems (outputs, updates,
closed loop, linearisation), and its payload input keeps a held mass out of τ_ext."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from assistive_drake.control import (ArmControlKernel, ArmControlKernel_,
                                     ArmControlKernelParams, DesiredPoseIntegratorParams,
                                     MomentumObserverParams)
from assistive_drake.control import kernel_jit
from assistive_drake.pose import pose_vector
from assistive_drake.typed_yaml import replace_nested

from kernel_fixtures import (REST_Q, FusedKernel, ModularKernel, kernel_rig,
                             live_robot_plant, rest_context, robot_plant, tcp_pose)

N = 7
INPUTS = [("estimated_state", 14), ("V_WT_commanded", 6), ("applied_actuation", 7),
          ("payload_kg", 1), ("release_block", 1), ("base_motion_torque", 7)]
OUTPUTS = [("actuation", 7), ("X_WT", 7), ("V_WT", 6), ("X_WT_desired", 7),
           ("wall_wrench", 6), ("wall_torque", 7), ("active_walls", 8),
           ("external_torque", 7), ("collision", 4), ("contact", 1), ("rejected_inputs", 1),
           ("torque_limited", 1)]


@pytest.fixture(scope="module")
def plant():
    return robot_plant()


@pytest.fixture(scope="module")
def params(plant):
    """Walls close around the rest pose (a table 1 cm above the TCP, a head sphere 2 cm
    into it), so random states around it penetrate some of them."""
    p = tcp_pose(plant, REST_Q)[0].translation()
    return replace_nested(ArmControlKernelParams(), {
        "walls.box_min": list(p + [-0.05, -0.3, -0.5]),
        "walls.box_max": list(p + [0.3, 0.04, 0.5]),
        "walls.table_z": float(p[2] + 0.01),
        "walls.head_center": list(p + [0.0, 0.0, 0.16]),
        "walls.head_radius": 0.18})


def test_ports_and_accessors(plant, params):
    k = ArmControlKernel(plant, params, REST_Q)
    assert [(k.get_input_port(i).get_name(), k.get_input_port(i).size())
            for i in range(k.num_input_ports())] == INPUTS
    assert [(k.get_output_port(i).get_name(), k.get_output_port(i).size())
            for i in range(k.num_output_ports())] == OUTPUTS
    for name, _ in INPUTS:
        assert getattr(k, f"get_input_port_{name}")().get_name() == name
    for name, _ in OUTPUTS:
        assert getattr(k, f"get_output_port_{name}")().get_name() == name
    assert [w.name for w in k.walls][-2:] == ["table", "head"]
    assert isinstance(k.ToAutoDiffXd(), ArmControlKernel_[AutoDiffXd])
    # One discrete group, one periodic update (Linearize needs both).
    context = k.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state_vector().size() == 13 + 2 * N + 1 + 4
    assert k.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == pytest.approx(1e-3)


def test_direct_feedthrough_is_from_the_state_and_payload_only(plant, params):
    """The actuation must not depend on applied_actuation (that is the plant's net
    actuation: an algebraic loop otherwise) nor on the commanded velocity."""
    k = ArmControlKernel(plant, params, REST_Q)
    u = k.get_output_port_actuation().get_index()
    for name, feedthrough in (("estimated_state", True), ("V_WT_commanded", False),
                              ("applied_actuation", False), ("payload_kg", True),
                              ("release_block", False), ("base_motion_torque", True)):
        assert k.HasDirectFeedthrough(k.GetInputPort(name).get_index(), u) == feedthrough
    for name in ("X_WT_desired", "external_torque", "collision", "contact",
                 "rejected_inputs"):
        assert not any(k.HasDirectFeedthrough(i, k.GetOutputPort(name).get_index())
                       for i in range(k.num_input_ports()))


def test_bad_params(plant):
    params = ArmControlKernelParams(integrator=DesiredPoseIntegratorParams(period=0.002))
    with pytest.raises(ValueError, match="one period"):
        ArmControlKernel(plant, params, REST_Q)
    params = ArmControlKernelParams(observer=MomentumObserverParams(payload_kg=0.3))
    with pytest.raises(ValueError, match="one payload"):
        ArmControlKernel(plant, params, REST_Q)
    with pytest.raises(ValueError, match="q_nominal must be 7 finite"):
        ArmControlKernel(plant, ArmControlKernelParams(), [np.nan] * 7)
    if not kernel_jit.AVAILABLE:
        with pytest.raises(ValueError, match="needs numba"):
            ArmControlKernel(plant, ArmControlKernelParams(), REST_Q, use_jit=True)


def test_the_autodiff_instance_runs_the_generic_laws(plant):
    kernel = ArmControlKernel(plant, ArmControlKernelParams(), REST_Q)
    assert kernel._jit == kernel_jit.AVAILABLE
    assert not kernel.ToAutoDiffXd()._jit
    assert not ArmControlKernel(plant, ArmControlKernelParams(), REST_Q, use_jit=False)._jit


class OpenLoop:
    """A kernel (fused or modular) in a diagram whose inputs are exported, to be fed the
    same inputs and the same state."""

    def __init__(self, kind, plant, params, **options):
        builder = DiagramBuilder()
        self.kernel = kind(builder, plant, None, None, None, REST_Q, params, **options)
        builder.ExportInput(self.kernel.state_inputs[0], "estimated_state")
        for port in self.kernel.state_inputs[1:]:
            builder.ConnectInput("estimated_state", port)
        builder.ExportInput(self.kernel.V_WT_commanded, "V_WT_commanded")
        builder.ExportInput(self.kernel.applied_actuation, "applied_actuation")
        builder.ExportInput(self.kernel.payload[0], "payload_kg")
        for port in self.kernel.payload[1:]:
            builder.ConnectInput("payload_kg", port)
        builder.ExportInput(self.kernel.base_motion_torque[0], "base_motion_torque")
        for port in self.kernel.base_motion_torque[1:]:
            builder.ConnectInput("base_motion_torque", port)
        for name, port in self.kernel.outputs.items():
            builder.ExportOutput(port, name)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()

    def set(self, inputs, state, payload=True):
        """Fixes ``inputs`` (``payload_kg`` only with ``payload``; optional ports missing
        from ``inputs`` stay unconnected)."""
        for name, value in inputs.items():
            if name != "payload_kg" or payload:
                self.diagram.GetInputPort(name).FixValue(self.context, value)
        self.set_state(state)

    def set_state(self, state):
        """``state``: the fused layout [integrator | observer | detector]."""
        k = self.kernel
        if isinstance(k, FusedKernel):
            self.context.SetDiscreteState(state)
            return
        for system, part in ((k.integrator, slice(0, 13)), (k.observer, slice(13, 28)),
                             (k.detector, slice(28, 32))):
            system.GetMyMutableContextFromRoot(self.context).SetDiscreteState(state[part])

    def state(self):
        k = self.kernel
        if isinstance(k, FusedKernel):
            return self.context.get_discrete_state_vector().CopyToVector()
        return np.concatenate([
            s.GetMyContextFromRoot(self.context).get_discrete_state_vector().CopyToVector()
            for s in (k.integrator, k.observer, k.detector)])

    def outputs(self):
        return {name: self.diagram.GetOutputPort(name).Eval(self.context).copy()
                for name, _ in OUTPUTS}

    def step(self):
        self.context.SetDiscreteState(self.diagram.EvalUniquePeriodicDiscreteUpdate(
            self.context))


def random_case(rng, plant, case):
    """Inputs and a state near the rest pose; the cases cover walls, contact, collision,
    the blocked-command latch, absurd commands and a started/unstarted observer."""
    q = REST_Q + rng.uniform(-0.15, 0.15, N)
    v = rng.uniform(-0.4, 0.4, N)
    X, ctx = tcp_pose(plant, q)
    g = -plant.CalcGravityGeneralizedForces(ctx)
    X_d = RigidTransform(RollPitchYaw(rng.uniform(-0.1, 0.1, 3)).ToRotationMatrix()
                         @ X.rotation(), X.translation() + rng.uniform(-0.02, 0.02, 3))
    command = np.r_[rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.3, 0.3, 3)]
    if case == 5:
        command[4] = np.nan
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    level = [0, 1, 2, 1, 0, 2][case % 6]
    latched = 1.0 if case in (1, 4) else 0.0
    blocked = direction if case in (3, 4) else np.zeros(3)
    integrator = np.r_[pose_vector(X_d), 2.0, latched, 0.01 * (case == 2), blocked]
    tau_r = rng.normal(scale=[1.0, 1.0, 0.5, 0.5, 0.3, 0.1, 0.1]) * (1 + 6 * (case % 3))
    observer = np.r_[rng.normal(size=N), tau_r, 0.0 if case == 0 else 1.0]
    detector = np.r_[level, direction if level else np.zeros(3)]
    inputs = {"estimated_state": np.r_[q, v], "V_WT_commanded": command,
              "applied_actuation": g + rng.normal(scale=2.0, size=N),
              "payload_kg": [rng.uniform(0.0, 0.6)]}
    if trial_uses_base_motion(case):  # a base braking and turning under the arm
        inputs["base_motion_torque"] = rng.normal(scale=[2.0, 1.0, 1.0, 0.5, 0.2, 0.2, 0.05])
    return inputs, np.r_[integrator, observer, detector]


def trial_uses_base_motion(case):
    return case % 2 == 1


JIT = [False] + ([True] if kernel_jit.AVAILABLE else [])


@pytest.mark.parametrize("payload_connected", [True, False])
@pytest.mark.parametrize("use_jit", JIT)
@pytest.mark.parametrize("slow_zone", [False, True])
def test_outputs_and_updates_equal_the_modular_systems(plant, params, payload_connected,
                                                       use_jit, slow_zone):
    """The fused kernel, its generic laws or (numba installed) their compiled float
    transcription, against the six modular systems; with a slow zone whose ramp the random
    TCPs lie on (limits between 0.05 and 0.25 m/s for commands up to 0.52)."""
    if slow_zone:
        p = tcp_pose(plant, REST_Q)[0].translation()
        params = replace_nested(params, {"integrator.slow_center": list(p + [0.0, 0.0, 0.1]),
                                         "integrator.slow_radius": 0.06,
                                         "integrator.slow_ramp": 0.1,
                                         "integrator.slow_speed": 0.05})
    fused = OpenLoop(FusedKernel, plant, params, use_jit=use_jit)
    modular = OpenLoop(ModularKernel, plant, params)
    rng = np.random.default_rng(7)
    seen = {"wall": 0, "contact": 0, "collision": 0, "limited": 0}
    for trial in range(12):
        inputs, state = random_case(rng, plant, trial % 6)
        for rig in (fused, modular):
            rig.set(inputs, state, payload_connected)
        for step in range(3):  # the update, then outputs and updates from the new state
            a, b = fused.outputs(), modular.outputs()
            for name, _ in OUTPUTS:
                np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-10,
                                           err_msg=f"{name}, trial {trial}, step {step}")
            seen["wall"] += a["active_walls"].sum() > 0
            seen["contact"] += a["collision"][0] == 1
            seen["collision"] += a["collision"][0] == 2
            seen["limited"] += a["torque_limited"][0]
            fused.step()
            modular.step()
            np.testing.assert_allclose(fused.state(), modular.state(), rtol=0, atol=1e-10,
                                       err_msg=f"update, trial {trial}, step {step}")
    assert all(count > 0 for count in seen.values()), seen


@pytest.mark.skipif(not kernel_jit.AVAILABLE, reason="the compiled path needs numba")
def test_each_context_has_its_own_compiled_buffers(plant, params):
    """The compiled path's cache values are buffers written in place: a cloned context gets
    its own (Drake deep-copies them), so evaluating one never changes the other's."""
    rig = OpenLoop(FusedKernel, plant, params, use_jit=True)
    assert rig.kernel.kernel._fused
    rng = np.random.default_rng(3)
    (inputs_a, state), (inputs_b, _) = random_case(rng, plant, 1), random_case(rng, plant, 2)
    rig.set(inputs_a, state)
    before = rig.outputs()
    clone = rig.context.Clone()
    rig.diagram.GetInputPort("estimated_state").FixValue(clone, inputs_b["estimated_state"])
    changed = {name: rig.diagram.GetOutputPort(name).Eval(clone).copy() for name, _ in OUTPUTS}
    for name in ("actuation", "X_WT", "V_WT"):
        assert np.abs(changed[name] - before[name]).max() > 1e-3, name
    assert np.linalg.norm(before["X_WT"][:4]) == pytest.approx(1.0)
    after = rig.outputs()
    for name, _ in OUTPUTS:
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    fresh = OpenLoop(FusedKernel, plant, params, use_jit=True)
    fresh.set(dict(inputs_a, estimated_state=inputs_b["estimated_state"]), state)
    for name, value in fresh.outputs().items():
        np.testing.assert_array_equal(changed[name], value, err_msg=name)


@pytest.mark.slow
def test_closed_loop_equals_the_modular_kernel(params):
    """0.3 s on the 1 ms plant, commanded toward the table wall: the same trajectory."""
    runs = []
    for fused in (True, False):
        command = ConstantVectorSource(np.r_[0.0, 0.0, 0.0, 0.05, 0.0, -0.1])
        diagram, plant, _, logs = kernel_rig(params, command=command, fused=fused)
        context = rest_context(diagram, plant)
        Simulator(diagram, context).AdvanceTo(0.3)
        runs.append({name: log.FindLog(context).data() for name, log in logs.items()})
    for name in runs[0]:
        np.testing.assert_allclose(runs[0][name], runs[1][name], rtol=0, atol=1e-9,
                                   err_msg=name)
    # It moved (pushed up out of the table wall it started in, and along it), and the
    # desired pose stayed within the integrator's reach of the arm.
    pose, desired = runs[0]["pose"], runs[0]["desired"]
    assert np.linalg.norm(pose[4:, -1] - pose[4:, 0]) > 0.01
    assert np.linalg.norm(pose[4:] - desired[4:], axis=0).max() <= 0.05 + 1e-9


def linearize_discrete(diagram, context):
    """A of x⁺ = f(x) for a Diagram of discrete systems sharing one period (the plant's and
    the kernel's): Drake's ``Linearize`` takes one discrete state group only, a closed loop
    of a discrete plant and a discrete controller has two. The same first-order Taylor
    expansion, by AutoDiffXd through the diagram's unique periodic update."""
    discrete = context.get_discrete_state()
    groups = [discrete.get_vector(i).CopyToVector() for i in range(discrete.num_groups())]
    x = InitializeAutoDiff(np.concatenate(groups)).ravel()
    autodiff = diagram.ToAutoDiffXd()
    ad_context = autodiff.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    start = 0
    for i, group in enumerate(groups):
        ad_context.get_mutable_discrete_state(i).SetFromVector(x[start:start + len(group)])
        start += len(group)
    update = autodiff.EvalUniquePeriodicDiscreteUpdate(ad_context)
    x_next = np.concatenate([update.get_vector(i).CopyToVector()
                             for i in range(update.num_groups())])
    A = ExtractGradient(x_next)
    return A, ExtractValue(x_next).ravel() - np.concatenate(groups)


def _linearized_closed_loop(params, fused):
    diagram, plant, kernel, _ = kernel_rig(params, fused=fused, plant=live_robot_plant(0.001))
    context = rest_context(diagram, plant)
    Simulator(diagram, context).AdvanceTo(0.002)  # initialised and started: at rest
    A, drift = linearize_discrete(diagram, context)
    assert np.abs(drift).max() < 1e-6  # an equilibrium
    return A


@pytest.mark.slow
def test_linearized_closed_loop_has_the_modular_eigenvalues():
    params = ArmControlKernelParams()  # walls far: the rest pose is an equilibrium
    A_fused = _linearized_closed_loop(params, fused=True)
    A_modular = _linearized_closed_loop(params, fused=False)
    assert A_fused.shape == A_modular.shape == (2 * N + 13 + 2 * N + 1 + 4,) * 2
    a, b = np.linalg.eigvals(A_fused), np.linalg.eigvals(A_modular)
    for x, y in ((a, b), (b, a)):
        distance = np.abs(x[:, None] - y[None, :]).min(axis=1)
        assert distance.max() <= 1e-6, (distance.max(), x[np.argmax(distance)])
    # The arm's modes are stable; what sits on the unit circle are the integrator's
    # holds (the desired pose and its book-keeping keep their value) and the observer's
    # started flag.
    assert np.abs(a).max() <= 1.0 + 1e-9
    assert np.sum(np.abs(a) < 1.0 - 1e-6) >= 2 * N


def _rest_external_torque(payload_kg, connected):
    sim_plant = robot_plant(time_step=0.001)
    diagram, plant, _, logs = kernel_rig(fused=True, plant=sim_plant,
                                         payload=payload_kg if connected else None)
    context = rest_context(diagram, plant)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.GetBodyByName("payload").SetMass(plant_context, payload_kg)  # the true load
    Simulator(diagram, context).AdvanceTo(0.6)
    q = logs["state"].FindLog(context).data()[:N, -1]
    return logs["external"].FindLog(context).data()[:, -1], q


@pytest.mark.slow
def test_payload_input_keeps_a_held_mass_out_of_the_external_torque(plant):
    m = 0.5
    with_payload, _ = _rest_external_torque(m, connected=True)
    assert np.abs(with_payload).max() < 0.02, with_payload
    without, q = _rest_external_torque(m, connected=False)
    X, ctx = tcp_pose(plant, q)
    Jv = plant.CalcJacobianTranslationalVelocity(ctx, JacobianWrtVariable.kV,
                                                 plant.GetFrameByName("tcp"), np.zeros(3),
                                                 plant.world_frame(), plant.world_frame())
    gravity = Jv.T @ [0.0, 0.0, -m * 9.81]  # the load's weight, as an external torque
    np.testing.assert_allclose(without, gravity, atol=0.02 + 0.03 * np.abs(gravity).max())


@pytest.mark.parametrize("kind", [FusedKernel, ModularKernel])
def test_base_motion_torque_joins_gravity_in_impedance_and_observer(plant, kind):
    """τ_B on ``base_motion_torque`` is part of g(q) for both laws: the actuation grows by
    τ_B, and an arm that stays at rest while its joints receive only g(q) reads τ_ext → τ_B
    (something else held it; default walls: none touched, no torque at its limit)."""
    rig = OpenLoop(kind, plant, ArmControlKernelParams())
    rng = np.random.default_rng(3)
    inputs, state = random_case(rng, plant, 0)
    inputs["estimated_state"] = np.r_[REST_Q, np.zeros(N)]
    X, ctx = tcp_pose(plant, REST_Q)
    inputs["applied_actuation"] = -plant.CalcGravityGeneralizedForces(ctx)
    inputs["payload_kg"] = [0.0]
    state[:7] = pose_vector(X)  # at the desired pose, away from the walls
    state[13:28] = np.r_[np.zeros(N), np.zeros(N), 0.0]
    rig.set(inputs, state)
    base_free = rig.outputs()["actuation"]
    tau_B = np.array([1.5, -0.8, 0.6, 0.3, -0.2, 0.1, 0.05])
    rig.diagram.GetInputPort("base_motion_torque").FixValue(rig.context, tau_B)
    assert rig.outputs()["torque_limited"][0] == 0
    np.testing.assert_allclose(rig.outputs()["actuation"] - base_free, tau_B, atol=1e-10)
    for _ in range(400):  # 0.4 s: 60 of the observer's time constants 1/K_O
        rig.step()
    np.testing.assert_allclose(rig.outputs()["external_torque"], tau_B,
                               atol=0.02 * np.abs(tau_B).max())


def test_the_package_runs_without_the_jit():
    """With numba disabled (as on a machine without it) the kernel runs the generic laws."""
    import subprocess
    import sys
    code = ("import numpy as np\n"
            "from assistive_drake.control import ArmControlKernel, kernel_jit\n"
            "from kernel_fixtures import REST_Q, robot_plant\n"
            "assert not kernel_jit.AVAILABLE\n"
            "k = ArmControlKernel(robot_plant(), None, REST_Q)\n"
            "assert not k._jit\n"
            "c = k.CreateDefaultContext()\n"
            "k.get_input_port_estimated_state().FixValue(c, np.r_[REST_Q, np.zeros(7)])\n"
            "k.get_input_port_V_WT_commanded().FixValue(c, np.zeros(6))\n"
            "k.get_input_port_applied_actuation().FixValue(c, np.zeros(7))\n"
            "u = k.get_output_port_actuation().Eval(c)\n"
            "assert np.all(np.isfinite(u)) and np.linalg.norm(u) > 1.0\n")  # gravity torques
    import os
    from pathlib import Path
    env = {**os.environ, "ASSISTIVE_DRAKE_NO_JIT": "1",
           "PYTHONPATH": str(Path(__file__).parent)}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
