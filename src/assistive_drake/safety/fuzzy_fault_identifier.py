"""Fuzzy identification of a joint's health (Vanderbilt report §4.3): memberships and rules
as data, Mamdani inference, centroid of the output singletons."""

# No `from __future__ import annotations`: the typed loader reads the real field types.
import dataclasses
import math
import typing

from ..validation import ScenarioError, check_number

__all__ = ["FaultRule", "FuzzyFaultParams", "HEALTHY", "SENSOR_FAILURE", "ACTUATOR_FAILURE",
           "INPUTS", "fault_code", "identify", "strengths", "verdict"]

HEALTHY, SENSOR_FAILURE, ACTUATOR_FAILURE = 0, 2, 4
"""The report's output values: healthy 0, sensor failure 2, actuator failure 4."""

INPUTS = ("residual", "encoder_rate", "model_rate", "motor_torque", "torque_deficit",
          "explained")
"""Per joint: r = q_encoder − q_model (rad), q̇ from the encoder and from the model
(rad/s), the measured motor torque and |commanded − measured| torque (the command of the
step the measurement covers), both as fractions of the joint's effort limit, and which
torque explains the joint's motion: |r| − |r_measured| (rad), r_measured the residual of the
same model driven by the measured torque (> 0: the measured torque explains it — the motor
gave what it measured, less than commanded; < 0: the commanded torque does — the torque
sensor misreads)."""

_BIG = 1e9


def _default_memberships():
    nz_rate = [-0.02, -0.005, 0.005, 0.02]
    return {
        "residual": {"LN": [-_BIG, -_BIG, -0.02, -0.01], "N": [-0.02, -0.01, -0.004, -0.002],
                     "NZ": [-0.004, -0.002, 0.002, 0.004], "P": [0.002, 0.004, 0.01, 0.02],
                     "LP": [0.01, 0.02, _BIG, _BIG]},
        "encoder_rate": {"N": [-_BIG, -_BIG, -0.02, -0.005], "NZ": nz_rate,
                         "P": [0.005, 0.02, _BIG, _BIG],
                         # A stuck reading: no change at all (a moving or merely slow
                         # joint's encoder always changes a little), and its complement.
                         "Z": [-2e-6, -1e-6, 1e-6, 2e-6],
                         "CN": [-_BIG, -_BIG, -2e-6, -1e-6], "CP": [1e-6, 2e-6, _BIG, _BIG]},
        "model_rate": {"N": [-_BIG, -_BIG, -0.02, -0.005], "NZ": nz_rate,
                       "P": [0.005, 0.02, _BIG, _BIG]},
        "motor_torque": {"N": [-_BIG, -_BIG, -0.01, -0.002], "NZ": [-0.01, -0.002, 0.002, 0.01],
                         "P": [0.002, 0.01, _BIG, _BIG]},
        "torque_deficit": {"NZ": [-_BIG, -_BIG, 0.005, 0.01], "L": [0.005, 0.01, _BIG, _BIG]},
        "explained": {"CMD": [-_BIG, -_BIG, -0.002, -0.001], "EQ": [-0.002, -0.001, 0.001, 0.002],
                      "MEAS": [0.001, 0.002, _BIG, _BIG]},
    }


@dataclasses.dataclass(frozen=True)
class FaultRule:
    """IF every input of ``when`` is in one of its sets (min over inputs, max over a list)
    THEN ``then`` (an output name)."""
    when: typing.Dict[str, typing.List[str]] = dataclasses.field(default_factory=dict)
    then: str = "healthy"
    why: str = ""
    """The rule's reason, in words (the report's, or the measurement that asked for it)."""


def _default_rules():
    large, moving, changing = ["LN", "LP"], ["N", "P"], ["CN", "CP"]
    # The healthy rules ask for the torque the motor was commanded: with the report's
    # centroid over 0 / 2 / 4, "healthy" and "actuator" firing together average to 2.
    delivered = {"torque_deficit": ["NZ"]}
    return [
        FaultRule({"residual": ["NZ"], "encoder_rate": changing, **delivered}, "healthy",
                  "the report's: the residual near zero"),
        FaultRule({"residual": moving, "encoder_rate": changing, **delivered}, "healthy",
                  "a model restarted every window drifts a little"),
        FaultRule({"torque_deficit": ["L"], "explained": ["EQ"]}, "healthy",
                  "a torque other than commanded, and neither torque explains the motion "
                  "better yet: no verdict"),
        FaultRule({"encoder_rate": ["Z"], "model_rate": ["NZ"]}, "healthy",
                  "a still joint whose reading does not change"),
        FaultRule({"residual": large, "encoder_rate": changing, "torque_deficit": ["NZ"]},
                  "healthy",
                  "pushed or bumped: the joint moves where the model does not, but its motor "
                  "gave the torque commanded — an external torque (the limp rule of old asked "
                  "only for a small motor torque and took a bumped wrist, commanded almost "
                  "nothing, for a lost motor)"),
        FaultRule({"encoder_rate": ["Z"], "model_rate": moving}, "sensor",
                  "the report's: the encoder stuck while the model, driven by the commanded "
                  "torque, moves — the sensor's derivative is zero, the model's is not"),
        FaultRule({"residual": large, "encoder_rate": ["Z"]}, "sensor",
                  "the report's: a stuck encoder far from the model"),
        FaultRule({"torque_deficit": ["L"], "explained": ["MEAS"], "encoder_rate": changing},
                  "actuator",
                  "the motor gives less than commanded and the torque it gives explains the "
                  "motion: a lost or weak motor (a joint commanded almost nothing loses "
                  "almost nothing: unseen)"),
        FaultRule({"torque_deficit": ["L"], "explained": ["CMD"], "encoder_rate": changing},
                  "sensor",
                  "the torque sensor reads other than commanded, yet the joint moves as the "
                  "commanded torque says: a biased torque sensor"),
    ]


@dataclasses.dataclass(frozen=True)
class FuzzyFaultParams:
    """``health.fuzzy``: the memberships (trapezoids [a, b, c, d]; a = b or c = d for a
    shoulder; b = c for a triangle) of each input, the rules and the output singletons."""
    memberships: typing.Dict[str, typing.Dict[str, typing.List[float]]] = dataclasses.field(
        default_factory=_default_memberships)
    rules: typing.List[FaultRule] = dataclasses.field(default_factory=_default_rules)
    outputs: typing.Dict[str, float] = dataclasses.field(
        default_factory=lambda: {"healthy": float(HEALTHY), "sensor": float(SENSOR_FAILURE),
                                 "actuator": float(ACTUATOR_FAILURE)})

    def check(self, where: str, key: str) -> None:
        for name, sets in self.memberships.items():
            if name not in INPUTS:
                raise ScenarioError(f"{where}: {key}.memberships.{name}: unknown input "
                                    f"(expected one of {', '.join(INPUTS)})")
            for label, abcd in sets.items():
                if len(abcd) != 4 or not all(math.isfinite(x) for x in abcd) or \
                        not abcd[0] <= abcd[1] <= abcd[2] <= abcd[3]:
                    raise ScenarioError(f"{where}: {key}.memberships.{name}.{label}: expected "
                                        f"4 finite numbers a <= b <= c <= d, got {abcd}")
        for name, value in self.outputs.items():
            check_number(where, f"{key}.outputs.{name}", value)
        for i, rule in enumerate(self.rules):
            if rule.then not in self.outputs:
                raise ScenarioError(f"{where}: {key}.rules[{i}].then: {rule.then!r} is not an "
                                    f"output (expected one of {', '.join(self.outputs)})")
            if not rule.when:
                raise ScenarioError(f"{where}: {key}.rules[{i}].when: a rule needs a condition")
            for name, labels in rule.when.items():
                sets = self.memberships.get(name)
                if sets is None:
                    raise ScenarioError(f"{where}: {key}.rules[{i}].when.{name}: no "
                                        f"memberships for input {name!r}")
                for label in labels:
                    if label not in sets:
                        raise ScenarioError(f"{where}: {key}.rules[{i}].when.{name}: no set "
                                            f"{label!r} (sets: {', '.join(sets)})")


def _mu(x: float, abcd) -> float:
    a, b, c, d = abcd
    if not (a <= x <= d):  # NaN is in no set
        return 0.0
    if x < b:
        return (x - a) / (b - a)
    if x > c:
        return (d - x) / (d - c)
    return 1.0


def _firing(params: FuzzyFaultParams, inputs: dict):
    """(rule, w) for each rule that fires: w = min over its inputs of the max membership
    of its sets (Mamdani)."""
    memberships = params.memberships
    for rule in params.rules:
        w = 1.0
        for name, labels in rule.when.items():
            x = inputs[name]
            w = min(w, max(_mu(x, memberships[name][label]) for label in labels))
            if w == 0.0:
                break
        if w > 0.0:
            yield rule, w


def strengths(params: FuzzyFaultParams, inputs: dict) -> dict:
    """Each output's firing strength: the max of its rules' w (Mamdani)."""
    out = dict.fromkeys(params.outputs, 0.0)
    for rule, w in _firing(params, inputs):
        out[rule.then] = max(out[rule.then], w)
    return out


def identify(params: FuzzyFaultParams, inputs: dict) -> float:
    """The centroid Σ wᵢ yᵢ / Σ wᵢ of the output singletons, each rule firing with its w
    (Mamdani; for singleton outputs the centroid of the clipped sets). No rule firing: the
    healthy output."""
    total = weight = 0.0
    for rule, w in _firing(params, inputs):
        total += w * params.outputs[rule.then]
        weight += w
    return total / weight if weight > 0 else params.outputs.get("healthy", 0.0)


def verdict(params: FuzzyFaultParams, inputs: dict) -> tuple:
    """(the centroid y of :func:`identify`, the code): the code is the output that fires
    strongest (healthy on a tie), mapped by :func:`fault_code` of its singleton. The
    centroid alone is a trap with the report's singletons 0 / 2 / 4: a healthy rule and an
    actuator rule firing half each average to 2, a sensor failure no rule said (measured: a
    limp base joint, its deficit growing, latched as a sensor failure)."""
    w = strengths(params, inputs)
    healthy = w.get("healthy", 0.0)
    name, strongest = max(((k, v) for k, v in w.items() if k != "healthy"),
                          key=lambda kv: kv[1], default=("healthy", 0.0))
    code = fault_code(params.outputs[name]) if strongest > healthy else HEALTHY
    return identify(params, inputs), code


def fault_code(y: float) -> int:
    """The output value → healthy 0 (y < 1), sensor failure 2 (1 <= y < 3), actuator
    failure 4 (y >= 3)."""
    if y >= 3.0:
        return ACTUATOR_FAILURE
    if y >= 1.0:
        return SENSOR_FAILURE
    return HEALTHY
