"""What every scenario's metrics say about faults: the faults injected, the health
monitor's verdict (kind, joint, time, delay) and the safe state it entered; and the true
TCP's wall penetration, from the plant rather than from the (possibly faulty) encoders."""

import numpy as np

from ..safety import ACTUATOR_FAILURE, SENSOR_FAILURE

__all__ = ["fault_metrics", "true_tcp_positions", "wall_penetration"]

_VERDICTS = {SENSOR_FAILURE: "sensor", ACTUATOR_FAILURE: "actuator"}


def fault_metrics(station, context) -> dict:
    """``faults`` (as injected), ``fault_verdict`` (none, or kind/joint/t/delay_s after the
    first arm fault), ``safe_state`` and ``brakes_engaged`` (none without a monitor)."""
    scenario = station.scenario
    out = {"faults": [{k: v for k, v in vars(f).items() if v is not None and v != ""}
                      for f in scenario.faults]}
    if "arm.fault" not in station.output_names():
        out.update(fault_verdict=None, safe_state=None, brakes_engaged=None)
        return out
    sc = station.diagram.GetMyContextFromRoot(context)
    code = int(station.output("arm.fault").Eval(sc)[0])
    verdict = None
    if code:
        t = float(station.output("arm.fault_latched_at").Eval(sc)[0])
        arm_faults = [f.at for f in scenario.faults if f.has_joint and f.at <= t]
        verdict = {"kind": _VERDICTS.get(code, str(code)), "code": code,
                   "joint": int(station.output("arm.faulty_joint").Eval(sc)[0]), "t": t,
                   "delay_s": round(t - max(arm_faults), 6) if arm_faults else None}
    braked = bool(np.all(station.output("arm.brake").Eval(sc) > 0.5))
    states = scenario.health.safe_states
    state = None
    if verdict is not None:
        state = "brake" if braked else states.get(verdict["kind"])
    out.update(fault_verdict=verdict, safe_state=state, brakes_engaged=braked)
    return out


def true_tcp_positions(plant, tcp_frame, states: np.ndarray) -> np.ndarray:
    """(3, samples) world positions of ``tcp_frame`` for the plant's logged states."""
    scratch = plant.CreateDefaultContext()
    out = np.empty((3, states.shape[1]))
    for i in range(states.shape[1]):
        plant.SetPositionsAndVelocities(scratch, states[:, i])
        out[:, i] = tcp_frame.CalcPoseInWorld(scratch).translation()
    return out


def wall_penetration(walls, p: np.ndarray) -> dict:
    """wall name → the deepest penetration of the points ``p`` (3, samples), m (≥ 0)."""
    return {w.name: float(max(0.0, -min(float(w.signed_distance_and_normal(p[:, k])[0])
                                        for k in range(p.shape[1]))))
            for w in walls}
