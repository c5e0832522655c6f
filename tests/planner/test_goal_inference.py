"""GoalInference: the Huber distance cost, the Boltzmann-rational belief update against
hand-computed posteriors (the pure function and the system in a Simulator), its floor, NaN
goals, reset, bad parameters, and a noisy simulated participant steering a cursor."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain

from assistive_drake.hmi import FeedbackControlIntent, ParticipantParams
from assistive_drake.hmi.point_cursor import PointCursor
from assistive_drake.planner.goal_inference import (GoalInference, GoalInferenceParams,
                                                    belief_update, distance_cost,
                                                    distance_cost_gradient, entropy)
from assistive_drake.validation import ScenarioError

BETA, DELTA, DT = 100.0, 0.04, 0.02
# Two goals far away (the linear branch of the cost), one within δ of the start (the
# quadratic branch), at another height: in 2-D only the horizontal distance counts.
GOALS = [(0.30, 0.00, 0.80), (0.30, 0.10, 0.80), (0.02, 0.02, 0.50)]
START = (0.0, 0.0, 0.80)
# The scripted commands (m/s), one per 20 ms period; the hand follows them exactly.
SCRIPT = [(0.1, 0.0), (0.1, 0.0), (0.1, 0.05), (0.0, 0.1), (-0.05, 0.1)]


def hand_V(x, g):
    """The Huber cost written out: d²/(2δ) within δ, d − δ/2 beyond (d horizontal)."""
    d = math.hypot(x[0] - g[0], x[1] - g[1])
    return d * d / (2 * DELTA) if d < DELTA else d - DELTA / 2


def hand_posteriors(goals, script, start, log_prior=None, floor=0.0):
    """Posteriors after each step, by hand: log b_g −= β (‖u‖Δ + V_g(x + uΔ) − V_g(x)),
    normalised; then b ← (1 − nε) b + ε. Returns (the posteriors, the positions before each
    step)."""
    n = len(goals)
    log_b = list(log_prior) if log_prior is not None else [math.log(1 / n)] * n
    x = list(start)
    out, xs = [], []
    for ux, uy in script:
        xs.append(tuple(x))
        x_next = [x[0] + ux * DT, x[1] + uy * DT, x[2]]
        for i, g in enumerate(goals):
            log_b[i] -= BETA * (math.hypot(ux, uy) * DT + hand_V(x_next, g) - hand_V(x, g))
        total = sum(math.exp(v) for v in log_b)
        b = [math.exp(v) / total for v in log_b]
        b = [(1 - n * floor) * bi + floor for bi in b]
        log_b = [math.log(bi) for bi in b]
        out.append(b)
        x = x_next
    return out, xs


def run_pure(goals, script, start, floor=0.0, log_prior=None):
    n = len(goals)
    log_b = np.log(np.full(n, 1 / n)) if log_prior is None else np.asarray(log_prior)
    x = np.asarray(start, dtype=float)
    out = []
    for u in script:
        log_b = belief_update(log_b, x, u, goals, DT, BETA, DELTA, 2, floor)
        out.append(np.exp(log_b))
        x = x + np.r_[np.asarray(u) * DT, 0.0]
    return out


class Harness:
    """The system in a Simulator, its inputs set by hand before each period."""

    def __init__(self, system, goals):
        self.system = system
        self.context = system.CreateDefaultContext()
        system.get_input_port_p_WGoals().FixValue(self.context, np.ravel(goals))
        system.get_input_port_velocity().FixValue(self.context, np.zeros(system.params.dims))
        system.get_input_port_p_WT().FixValue(self.context, np.zeros(3))
        self.sim = Simulator(system, self.context)
        self.sim.Initialize()
        self.k = 0

    def step(self, p_WT, velocity, reset=None):
        self.system.get_input_port_p_WT().FixValue(self.context, np.asarray(p_WT, float))
        self.system.get_input_port_velocity().FixValue(self.context,
                                                       np.asarray(velocity, float))
        if reset is not None:
            self.system.get_input_port_reset().FixValue(self.context, [float(reset)])
        # Mid-period: the update at k·Δ (with these inputs) has run, the next has not.
        self.sim.AdvanceTo((self.k + 0.5) * DT)
        self.k += 1
        return self.posterior()

    def posterior(self):
        return self.system.get_output_port_posterior().Eval(self.context).copy()

    def entropy(self):
        return self.system.get_output_port_entropy().Eval(self.context)[0]

    def most_likely(self):
        return self.system.get_output_port_most_likely().Eval(self.context)[0]


def params(**kw):
    kw.setdefault("beta", BETA)
    kw.setdefault("delta", DELTA)
    kw.setdefault("belief_floor", 0.0)
    return GoalInferenceParams(**kw)


# The cost ------------------------------------------------------------------------------------

def test_the_huber_cost_and_its_gradient_by_hand():
    g = np.array([0.3, 0.4, 0.9])
    far, near = np.array([0.0, 0.0, 0.0]), np.array([0.3 + 0.012, 0.4 - 0.016, 0.0])
    # Far: d = 0.5 (3-4-5), cost d − δ/2 = 0.48, gradient the unit vector (p − g)/d.
    assert distance_cost(far, g, 0.04, dims=2) == pytest.approx(0.5 - 0.02)
    np.testing.assert_allclose(distance_cost_gradient(far, g, 0.04, dims=2), [-0.6, -0.8])
    # Near: d = 0.02 < δ, cost d²/(2δ) = 0.0004/0.08 = 0.005, gradient (p − g)/δ, |.| d/δ.
    assert distance_cost(near, g, 0.04, dims=2) == pytest.approx(0.005)
    grad = distance_cost_gradient(near, g, 0.04, dims=2)
    np.testing.assert_allclose(grad, [0.012 / 0.04, -0.016 / 0.04])
    assert np.linalg.norm(grad) == pytest.approx(0.02 / 0.04)
    # 3-D counts the height; at the goal the gradient is 0; continuous at d = δ.
    assert distance_cost(far, g, 0.04) == pytest.approx(math.sqrt(0.25 + 0.81) - 0.02)
    np.testing.assert_array_equal(distance_cost_gradient(g, g, 0.04), np.zeros(3))
    edge = g[:2] + [0.04 * 0.6, 0.04 * 0.8]
    inside, outside = edge * (1 - 1e-9) + g[:2] * 1e-9, edge * (1 + 1e-9) - g[:2] * 1e-9
    assert distance_cost(inside, g, 0.04, 2) == pytest.approx(distance_cost(outside, g, 0.04,
                                                                             2), abs=1e-9)
    assert distance_cost(edge, g, 0.04, 2) == pytest.approx(0.02)
    # Several goals at once.
    goals = np.array([g, [0.0, 0.1, 0.0]])
    np.testing.assert_allclose(distance_cost(far, goals, 0.04, 2), [0.48, 0.1 - 0.02])


# The pure update -----------------------------------------------------------------------------

def test_first_step_written_out():
    """One step of 2 mm along x from the origin: log b_g −= β (0.002 + d_g' − d_g)."""
    (b, *_), _ = hand_posteriors(GOALS, SCRIPT[:1], START)
    d0, d0n = 0.30, 0.298
    d1, d1n = math.hypot(0.30, 0.10), math.hypot(0.298, 0.10)
    q2, q2n = (0.02 ** 2 + 0.02 ** 2) / (2 * DELTA), (0.018 ** 2 + 0.02 ** 2) / (2 * DELTA)
    w = [math.exp(-BETA * (0.002 + d0n - d0)), math.exp(-BETA * (0.002 + d1n - d1)),
         math.exp(-BETA * (0.002 + q2n - q2))]
    expected = [wi / sum(w) for wi in w]
    np.testing.assert_allclose(b, expected, rtol=1e-12)
    np.testing.assert_allclose(run_pure(GOALS, SCRIPT[:1], START)[0], expected, rtol=1e-12)


def test_posteriors_equal_hand_computed_ones_on_a_scripted_sequence():
    expected, _ = hand_posteriors(GOALS, SCRIPT, START)
    got = run_pure(GOALS, SCRIPT, START)
    for k, (e, g) in enumerate(zip(expected, got)):
        np.testing.assert_allclose(g, e, rtol=1e-10, atol=1e-15, err_msg=f"step {k}")
    # The script: along x first (goal 0 ahead, goal 2 passed), then toward +y (goal 1).
    assert np.argmax(got[1]) == 0 and np.argmax(got[-1]) == 1


def test_the_floor_and_a_prior_by_hand():
    prior = [0.5, 0.3, 0.2]
    log_prior = [math.log(w) for w in prior]
    expected, _ = hand_posteriors(GOALS, SCRIPT, START, log_prior=log_prior, floor=0.01)
    got = run_pure(GOALS, SCRIPT, START, floor=0.01, log_prior=np.log(prior))
    for e, g in zip(expected, got):
        np.testing.assert_allclose(g, e, rtol=1e-10)
        assert min(g) >= 0.01 - 1e-15 and sum(g) == pytest.approx(1.0, abs=1e-15)


def test_entropy_of_a_uniform_belief_is_log_n():
    for n in (1, 2, 3, 5):
        assert entropy(np.full(n, 1 / n)) == pytest.approx(math.log(n))
    assert entropy([1.0, 0.0, 0.0]) == 0.0
    assert entropy([0.5, 0.25, 0.25]) == pytest.approx(1.5 * math.log(2))


def test_moving_straight_at_a_goal_raises_its_belief_monotonically_and_a_detour_lowers_it():
    goals = np.array(GOALS[:2] + [(0.0, 0.3, 0.8)])
    for floor in (0.0, 1e-3):
        log_b, x = np.log(np.full(3, 1 / 3)), np.array(START)
        history = []
        for _ in range(120):  # 0.1 m/s straight at goal 1 for 2.4 s (0.24 m)
            u = 0.1 * (goals[1, :2] - x[:2]) / np.linalg.norm(goals[1, :2] - x[:2])
            log_b = belief_update(log_b, x, u, goals, DT, BETA, DELTA, 2, floor)
            x = x + np.r_[u * DT, 0.0]
            history.append(math.exp(log_b[1]))
        steps = np.diff(history)
        assert np.all(steps > 0) if floor == 0 else np.all(steps >= -1e-15)
        assert history[-1] > 0.9
        # A detour: steps toward the neighbouring goal 0 instead lower the belief in goal 1.
        for _ in range(5):
            u = 0.1 * (goals[0, :2] - x[:2]) / np.linalg.norm(goals[0, :2] - x[:2])
            log_b = belief_update(log_b, x, u, goals, DT, BETA, DELTA, 2, floor)
            x = x + np.r_[u * DT, 0.0]
            assert math.exp(log_b[1]) < history[-1]
            history.append(math.exp(log_b[1]))


def test_a_nan_goal_is_ignored_and_a_nan_velocity_is_no_evidence():
    with_nan = [GOALS[0], (np.nan, 0.0, 0.8), GOALS[2]]
    got = run_pure(with_nan, SCRIPT, START)
    expected, _ = hand_posteriors([GOALS[0], GOALS[2]], SCRIPT, START)
    for e, g in zip(expected, got):
        assert g[1] == 0.0
        np.testing.assert_allclose(g[[0, 2]], e, rtol=1e-10)
    log_b = np.log([0.2, 0.3, 0.5])
    for u in ([np.nan, 0.1], [np.inf, 0.0], [0.0, 0.0]):
        np.testing.assert_allclose(belief_update(log_b, START, u, GOALS, DT, BETA, DELTA),
                                   log_b, atol=1e-15)


def test_the_update_is_numerically_safe_and_the_floor_lets_a_mind_change():
    goals = np.array([(0.3, 0.0, 0.8), (0.0, 0.3, 0.8)])

    def steps_to_switch(floor, beta):
        log_b, x = np.log([0.5, 0.5]), np.zeros(3)
        # 10 s pushing toward goal 0 while the hand is blocked at the start (a wall, a
        # contact): the evidence grows without bound, the position does not change.
        for _ in range(500):
            log_b = belief_update(log_b, x, [0.1, 0.0], goals, DT, beta, DELTA, 2, floor)
        assert np.all(~np.isnan(log_b)) and np.exp(log_b).sum() == pytest.approx(1.0)
        for k in range(1, 200):  # then the user changes its mind: toward goal 1
            u = 0.1 * (goals[1, :2] - x[:2]) / np.linalg.norm(goals[1, :2] - x[:2])
            log_b = belief_update(log_b, x, u, goals, DT, beta, DELTA, 2, floor)
            x = x + np.r_[u * DT, 0.0]
            if math.exp(log_b[1]) > 0.9:
                return k
        return None

    floor = GoalInferenceParams().belief_floor
    # ≈ ln(0.9/ε)/β of progress toward goal 1 more than toward goal 0
    assert steps_to_switch(floor, BETA) < 60
    assert steps_to_switch(0.0, BETA) is None  # collapsed (100 nats): none in 4 s
    assert steps_to_switch(floor, 1e4) is not None  # a huge β: no overflow, no NaN


# The system ----------------------------------------------------------------------------------

def test_ports():
    system = GoalInference(3)
    assert system.get_input_port_velocity().get_name() == "velocity"
    assert system.get_input_port_velocity().size() == 2
    assert system.get_input_port_p_WT().size() == 3
    assert system.get_input_port_p_WGoals().get_name() == "p_WGoals"
    assert system.get_input_port_p_WGoals().size() == 9
    assert system.get_input_port_reset().size() == 1
    for name, size in (("posterior", 3), ("entropy", 1), ("most_likely", 1)):
        port = getattr(system, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == size
    assert GoalInference(4, GoalInferenceParams(dims=3)).get_input_port_velocity().size() == 3
    assert system.params == GoalInferenceParams() and system.n_goals == 3


def test_the_system_in_a_simulator_equals_the_hand_computed_posteriors():
    expected, xs = hand_posteriors(GOALS, SCRIPT, START)
    h = Harness(GoalInference(3, params()), GOALS)
    np.testing.assert_allclose(h.posterior(), [1 / 3] * 3)
    assert h.entropy() == pytest.approx(math.log(3))
    for k, (x, u) in enumerate(zip(xs, SCRIPT)):
        got = h.step(x, u)
        np.testing.assert_allclose(got, expected[k], rtol=1e-10, err_msg=f"step {k}")
        b = expected[k]
        assert h.entropy() == pytest.approx(-sum(bi * math.log(bi) for bi in b))
        assert h.most_likely() == b.index(max(b))


def test_the_system_with_constant_sources_the_floor_reset_and_a_nan_goal():
    """Moving straight at +x for 0.1 s (5 updates at t = 0 … 0.08) with the hand held still
    at the start: each update adds the same evidence, by hand."""
    goals = [(0.3, 0.0, 0.8), (np.nan, np.nan, np.nan), (0.0, 0.3, 0.8)]
    builder = DiagramBuilder()
    system = builder.AddSystem(GoalInference(3, params(belief_floor=0.01)))
    for port, value in ((system.get_input_port_velocity(), [0.1, 0.0]),
                        (system.get_input_port_p_WT(), START),
                        (system.get_input_port_p_WGoals(), np.ravel(goals))):
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, float)))
        builder.Connect(source.get_output_port(), port)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.Initialize()
    context = system.GetMyContextFromRoot(sim.get_context())
    np.testing.assert_allclose(system.get_output_port_posterior().Eval(context), [0.5, 0, 0.5])
    sim.AdvanceTo(0.09)
    # Per update: goal 0 gains β(0.002 − 0.002) = 0, goal 2 loses β(0.002 + hypot(0.002,
    # 0.3) − 0.3); then the mix with ε = 0.01 over the 2 goals not ignored.
    loss = BETA * (0.002 + math.hypot(0.002, 0.3) - 0.3)
    b = [0.5, 0.5]
    for _ in range(5):
        w = [b[0], b[1] * math.exp(-loss)]
        b = [(1 - 2 * 0.01) * wi / sum(w) + 0.01 for wi in w]
    got = system.get_output_port_posterior().Eval(context)
    np.testing.assert_allclose(got, [b[0], 0.0, b[1]], rtol=1e-10)
    assert system.get_output_port_most_likely().Eval(context)[0] == 0


def test_reset_holds_the_prior_and_no_goal_gives_zeros():
    prior = [0.6, 0.3, 0.1]
    h = Harness(GoalInference(3, params(prior=prior)), GOALS)
    np.testing.assert_allclose(h.posterior(), prior)
    h.step(START, (0.0, 0.1))
    assert not np.allclose(h.posterior(), prior)
    np.testing.assert_allclose(h.step(START, (0.0, 0.1), reset=1.0), prior)
    assert not np.allclose(h.step(START, (0.0, 0.1), reset=0.0), prior)
    empty = Harness(GoalInference(2, params()), [(np.nan,) * 3] * 2)
    np.testing.assert_array_equal(empty.posterior(), [0.0, 0.0])
    assert empty.entropy() == 0.0 and empty.most_likely() == -1
    np.testing.assert_array_equal(empty.step(START, (0.1, 0.0)), [0.0, 0.0])


@pytest.mark.parametrize("change, message", [
    ({"beta": -1.0}, "GoalInference: params.beta: expected a finite number > 0"),
    ({"beta": math.nan}, "params.beta"),
    ({"delta": 0.0}, "params.delta: expected a finite number > 0"),
    ({"period": -0.02}, "params.period"),
    ({"dims": 4}, "params.dims: expected 2 or 3, got 4"),
    ({"belief_floor": -0.1}, "params.belief_floor"),
    ({"belief_floor": 0.4}, r"params.belief_floor: expected at most 1/3"),
    ({"prior": [1.0, 2.0]}, "params.prior: expected 3 weights"),
    ({"prior": [1.0, -1.0, 1.0]}, r"params.prior\[1\]"),
    ({"prior": [0.0, 0.0, 0.0]}, "params.prior: expected weights with a positive sum"),
])
def test_bad_parameters_are_one_line_errors(change, message):
    with pytest.raises(ScenarioError, match=message) as e:
        GoalInference(3, GoalInferenceParams(**change))
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("n", [0, -2, 1.5, True])
def test_bad_goal_counts(n):
    with pytest.raises(ScenarioError, match="GoalInference: n_goals: expected an integer >= 1"):
        GoalInference(n)


# A simulated participant ----------------------------------------------------------------------

# Objects on a table (grasp points, m; the hand at 0.95 m steers parallel to the table: 2-D,
# the distance horizontal), each 0.32–0.38 m from the start, in directions 12°–38° apart.
# "table": C and A 8.9 cm apart (C to the side of A's approach), A and B 11.7 cm, B and C
# 20.6 cm. "shelf": 9.8, 14.3 and 22.8 cm apart, the hand coming from the other side.
# The defaults were chosen on three other layouts (start (0, 0); goals (0.35, 0), (0.33,
# 0.09), (0.30, −0.12); (0.10, 0.33), (0.02, 0.36), (0.22, 0.30); (0.30, 0.15), (0.36, 0.08),
# (0.25, 0.24)) with seeds 100–109. "table" was run once before that with ε = 10⁻³: goal A
# passed in 6 of 10 seeds; ε was then lowered on the tuning layouts (β unchanged). "shelf"
# was first run with the final defaults; neither layout nor seeds 0–9 were used to choose them.
LAYOUTS = {
    "table": ((0.40, -0.25, 0.95), [(0.55, 0.08, 0.80), (0.65, 0.02, 0.80), (0.47, 0.12, 0.80)]),
    "shelf": ((0.50, 0.30, 0.95), [(0.38, -0.02, 0.78), (0.47, -0.06, 0.78),
                                   (0.60, 0.00, 0.78)]),
}


def participant_run(layout: str, k: int, seed: int):
    """The plm participant (its default noise: 0.18 m/s per component) steers a point cursor
    at goal k; the goal inference (default parameters) sees its decoded velocity and the
    cursor. Returns the horizontal distance to goal k when its posterior first exceeded 0.9
    (None: not before the cursor came within 5 cm), and the largest posterior of another
    goal until then (or until the cursor came within 5 cm)."""
    start, goals = LAYOUTS[layout]
    goals = np.asarray(goals, dtype=float)
    builder = DiagramBuilder()
    intent = builder.AddSystem(FeedbackControlIntent(
        ParticipantParams(policy="plm", reaction_time_s=0.2, seed=seed), dims=2))
    select = builder.AddSystem(MatrixGain(np.eye(3)[:2]))  # as the ideal HMI does
    cursor = builder.AddSystem(PointCursor(start=start, dims=2))
    inference = builder.AddSystem(GoalInference(len(goals)))
    for port, value in ((intent.get_input_port_p_WG(), goals[k]),
                        (intent.get_input_port_trigger_cue(), [0.0]),
                        (inference.get_input_port_p_WGoals(), goals.ravel())):
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, float)))
        builder.Connect(source.get_output_port(), port)
    builder.Connect(intent.get_output_port_velocity_intended(), select.get_input_port())
    builder.Connect(select.get_output_port(), cursor.get_input_port_velocity_command())
    builder.Connect(select.get_output_port(), inference.get_input_port_velocity())
    builder.Connect(cursor.get_output_port_p_WT(), intent.get_input_port_p_WT())
    builder.Connect(cursor.get_output_port_p_WT(), inference.get_input_port_p_WT())
    sim = Simulator(builder.Build())
    sim.Initialize()
    root = sim.get_context()
    cc, ic = cursor.GetMyContextFromRoot(root), inference.GetMyContextFromRoot(root)
    wrong = 0.0
    for i in range(1, 750):  # at most 15 s
        sim.AdvanceTo((i + 0.5) * 0.02)
        dist = float(np.linalg.norm(cursor.get_output_port_p_WT().Eval(cc)[:2] - goals[k, :2]))
        if dist <= 0.05:
            return None, wrong
        b = inference.get_output_port_posterior().Eval(ic)
        wrong = max(wrong, float(np.delete(b, k).max()))
        if b[k] > 0.9:
            return dist, wrong
    return None, wrong


@pytest.mark.parametrize("layout, k", [(layout, k) for layout in LAYOUTS for k in range(3)])
def test_a_participant_going_for_object_k_makes_it_likely_before_the_last_5_cm(layout, k):
    """Issue 28: the posterior of k exceeds 0.9 before the hand is within 5 cm of it in 9 of
    10 seeds — and no other goal's does first (a belief that commits early by chance would
    pass the first half)."""
    results = [participant_run(layout, k, seed) for seed in range(10)]
    hits = [d for d, _ in results if d is not None]
    distances = ", ".join("-" if d is None else f"{100 * d:.1f}" for d, _ in results)
    assert len(hits) >= 9, f"{layout}, goal {k}: b_k > 0.9 first at (cm) {distances}"
    wrong = [w for _, w in results]
    assert sum(w > 0.9 for w in wrong) <= 1, f"{layout}, goal {k}: others' largest {wrong}"
