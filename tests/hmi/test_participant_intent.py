"""ParticipantIntent: goal-directed velocity from the delayed view, cued triggers."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from assistive_drake.hmi import ParticipantIntent, ParticipantParams


def fixed(intent, p_WT, p_WG, cue):
    ctx = intent.CreateDefaultContext()
    intent.get_input_port_p_WT().FixValue(ctx, p_WT)
    intent.get_input_port_p_WG().FixValue(ctx, p_WG)
    intent.get_input_port_trigger_cue().FixValue(ctx, [cue])
    return ctx


def step(intent, ctx, n=1):
    for _ in range(n):
        ctx.SetDiscreteState(intent.EvalUniquePeriodicDiscreteUpdate(ctx))


def test_ports():
    intent = ParticipantIntent()
    for name, size in (("p_WT", 3), ("p_WG", 3), ("trigger_cue", 1)):
        port = getattr(intent, f"get_input_port_{name}")()
        assert port.get_name() == name and port.size() == size
    for name, size in (("velocity_intended", 3), ("trigger_intended", 1)):
        port = getattr(intent, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == size


@pytest.mark.parametrize("e", [[0.3, 0.0, 0.0], [0.01, -0.02, 0.0], [0.0, 0.0, 0.0],
                               [0.1, 0.2, -0.2]])
def test_hand_computed_velocity(e):
    """No smoothing: v = e·min(gain, speed/‖e‖)."""
    p = ParticipantParams(smoothing_s=0.0)
    intent = ParticipantIntent(p)
    p_WT = np.array([0.5, 0.1, 0.9])
    ctx = fixed(intent, p_WT, p_WT + e, 0.0)
    intent.ExecuteInitializationEvents(ctx)
    step(intent, ctx)
    e = np.asarray(e)
    dist = np.linalg.norm(e)
    expected = e * (p.gain_per_s if dist * p.gain_per_s <= p.speed_mps else p.speed_mps / dist)
    np.testing.assert_allclose(intent.get_output_port_velocity_intended().Eval(ctx), expected,
                               atol=1e-15)
    assert np.linalg.norm(expected) <= p.speed_mps + 1e-12


def test_smoothing_is_a_first_order_lag():
    p = ParticipantParams(smoothing_s=0.2, visual_delay_s=0.0, reaction_time_s=0.0)
    intent = ParticipantIntent(p)
    ctx = fixed(intent, np.zeros(3), [1.0, 0, 0], 0.0)
    intent.ExecuteInitializationEvents(ctx)
    beta = 1 - np.exp(-p.bin_s / p.smoothing_s)
    for k in range(1, 6):
        step(intent, ctx)
        v = intent.get_output_port_velocity_intended().Eval(ctx)[0]
        np.testing.assert_allclose(v, p.speed_mps * (1 - (1 - beta) ** k), rtol=1e-12)


class Steps(LeafSystem):
    """p_WT jumps from 0 to 1 (x) at t = 1 s; the goal from 0 to 2 (x) at t = 2 s."""

    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort(name="p_WT", size=3, calc=lambda c, o: o.SetFromVector(
            [1.0 if c.get_time() >= 1.0 - 1e-9 else 0.0, 0, 0]))
        self.DeclareVectorOutputPort(name="p_WG", size=3, calc=lambda c, o: o.SetFromVector(
            [2.0 if c.get_time() >= 2.0 - 1e-9 else 0.0, 0, 0]))


def test_visual_delay_and_reaction_time():
    """The intention reacts to the TCP 0.2 s late and to the goal 0.3 s late."""
    p = ParticipantParams(smoothing_s=0.0, visual_delay_s=0.2, reaction_time_s=0.3,
                          speed_mps=0.1)
    builder = DiagramBuilder()
    src = builder.AddSystem(Steps())
    intent = builder.AddSystem(ParticipantIntent(p))
    cue = builder.AddSystem(ConstantVectorSource([0.0]))
    builder.Connect(src.get_output_port(0), intent.get_input_port_p_WT())
    builder.Connect(src.get_output_port(1), intent.get_input_port_p_WG())
    builder.Connect(cue.get_output_port(), intent.get_input_port_trigger_cue())
    log = LogVectorOutput(intent.get_output_port_velocity_intended(), builder, 0.02)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(3.0)
    data = log.FindLog(sim.get_context())
    t, vx = data.sample_times(), data.data()[0]
    # Row j holds the update at t_{j-1}; the update at t sees p_WT(t - 0.2), p_WG(t - 0.3).
    t_update = t - 0.02
    seen = np.where(t_update >= 1.2 - 1e-9, 1.0, 0.0)
    goal = np.where(t_update >= 2.3 - 1e-9, 2.0, 0.0)
    e = goal - seen
    expected = np.where(np.abs(e) * p.gain_per_s <= p.speed_mps, p.gain_per_s * e,
                        p.speed_mps * np.sign(e))
    np.testing.assert_allclose(vx[1:], expected[1:], atol=1e-12)


def test_trigger_hold_rest_cycle_while_cued_at_the_goal():
    p = ParticipantParams(smoothing_s=0.0, reaction_time_s=0.0, visual_delay_s=0.0,
                          trigger_hold_s=0.1, trigger_rest_s=0.06)
    intent = ParticipantIntent(p)
    ctx = fixed(intent, [0.5, 0, 1.0], [0.52, 0, 1.0], 1.0)  # 2 cm from the goal: inside
    intent.ExecuteInitializationEvents(ctx)
    seen = []
    for _ in range(16):
        step(intent, ctx)
        seen.append(intent.get_output_port_trigger_intended().Eval(ctx)[0])
        if seen[-1]:  # holding still while imagining the grasp
            np.testing.assert_array_equal(
                intent.get_output_port_velocity_intended().Eval(ctx), np.zeros(3))
    np.testing.assert_array_equal(seen, [1] * 5 + [0] * 3 + [1] * 5 + [0] * 3)
    # Too far from the goal, or no cue: no trigger.
    for p_WT, cue in (([0.40, 0, 1.0], 1.0), ([0.5, 0, 1.0], 0.0)):
        ctx = fixed(intent, p_WT, [0.52, 0, 1.0], cue)
        intent.ExecuteInitializationEvents(ctx)
        step(intent, ctx, 5)
        assert intent.get_output_port_trigger_intended().Eval(ctx)[0] == 0.0


def test_closed_loop_with_a_perfect_interface_reaches_the_goal_and_triggers():
    """The participant's intention integrated directly (a perfect decoder) reaches the goal."""

    class Cursor(LeafSystem):
        def __init__(self):
            super().__init__()
            self.v = self.DeclareVectorInputPort(name="v", size=3)
            s = self.DeclareDiscreteState(vector=np.array([0.4, -0.1, 0.9]))
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=0.02, offset_sec=0.0, update=self.upd)
            self.DeclareStateOutputPort(name="p", state_index=s)

        def upd(self, ctx, ds):
            ds.set_value(ctx.get_discrete_state_vector().get_value()
                         + 0.02 * self.v.Eval(ctx))

    builder = DiagramBuilder()
    intent = builder.AddSystem(ParticipantIntent())
    cursor = builder.AddSystem(Cursor())
    goal = builder.AddSystem(ConstantVectorSource([0.55, 0.05, 0.95]))
    cue = builder.AddSystem(ConstantVectorSource([1.0]))
    builder.Connect(cursor.get_output_port(0), intent.get_input_port_p_WT())
    builder.Connect(goal.get_output_port(), intent.get_input_port_p_WG())
    builder.Connect(cue.get_output_port(), intent.get_input_port_trigger_cue())
    builder.Connect(intent.get_output_port_velocity_intended(), cursor.get_input_port(0))
    log = LogVectorOutput(intent.get_output_port_trigger_intended(), builder, 0.02)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(6.0)
    p = cursor.get_output_port(0).Eval(cursor.GetMyContextFromRoot(sim.get_context()))
    assert np.linalg.norm(p - [0.55, 0.05, 0.95]) < 0.04
    assert log.FindLog(sim.get_context()).data().max() == 1.0


RETRY = ParticipantParams(smoothing_s=0.0, visual_delay_s=0.0, reaction_time_s=0.0,
                          retry_after_s=1.0, retry_back_s=0.4)


def test_a_stuck_hand_backs_off_then_tries_again():
    """The TCP does not move (a contact stopped the arm) 10 cm from the goal: after
    retry_after_s the intention points away from the goal for retry_back_s, then back."""
    intent = ParticipantIntent(RETRY)
    goal = np.array([0.1, 0.0, 0.0])
    ctx = fixed(intent, np.zeros(3), goal, 1.0)
    intent.ExecuteInitializationEvents(ctx)
    toward = []
    for _ in range(int(round(3.0 / RETRY.bin_s))):
        step(intent, ctx)
        toward.append(float(intent.get_output_port_velocity_intended().Eval(ctx) @ goal))
    toward = np.sign(np.round(toward, 12))
    n_stuck, n_back = RETRY.bins(RETRY.retry_after_s), RETRY.bins(RETRY.retry_back_s)
    # Approach while stuck, back off n_back bins, approach again, back off again, ...
    assert (toward[:n_stuck - 1] > 0).all()
    assert (toward[n_stuck - 1:n_stuck - 1 + n_back] < 0).all()
    assert toward[n_stuck - 1 + n_back] > 0
    assert intent.retries(ctx) == 2          # 3 s: stuck 1 s, back 0.4 s, stuck 1 s, back
    assert intent.get_output_port_trigger_intended().Eval(ctx)[0] == 0.0


def test_no_retry_at_the_goal_while_moving_or_when_off():
    for p_WT, goal, params in (
            (np.zeros(3), [0.02, 0.0, 0.0], RETRY),        # inside the trigger radius
            (np.zeros(3), [0.1, 0.0, 0.0], ParticipantParams(smoothing_s=0.0))):  # off
        intent = ParticipantIntent(params)
        ctx = fixed(intent, p_WT, goal, 1.0)
        intent.ExecuteInitializationEvents(ctx)
        step(intent, ctx, 150)
        assert intent.retries(ctx) == 0
    # A hand that keeps moving (1 cm per bin, slower than it intends) never backs off.
    intent = ParticipantIntent(RETRY)
    ctx = fixed(intent, np.zeros(3), [1.0, 0.0, 0.0], 1.0)
    intent.ExecuteInitializationEvents(ctx)
    for k in range(150):
        intent.get_input_port_p_WT().FixValue(ctx, [0.006 * k, 0.0, 0.0])
        step(intent, ctx)
    assert intent.retries(ctx) == 0


@pytest.mark.parametrize("field,value", [("visual_delay_s", -0.1), ("speed_mps", 0.0),
                                         ("smoothing_s", float("inf")), ("bin_s", -1.0),
                                         ("retry_after_s", -1.0), ("retry_progress_m", 0.0),
                                         ("retry_back_s", float("nan"))])
def test_bad_params(field, value):
    p = dataclasses.replace(ParticipantParams(), **{field: value})
    with pytest.raises(ValueError, match=field):
        ParticipantIntent(p)
