"""What issue 28 compares the assistances by: UCF-MANUS's phases (reaching, grasp and lift),
grasps of the wrong object, objects pushed while aligning, the user's share of control and
the hand's path."""

import re

import numpy as np

__all__ = ["PUSH_M", "autonomy_metrics"]

#: An object moved this far across the table before it was grasped was pushed, m (the
#: resting objects settle by < 1 mm; a finger's brush moves a bottle by centimetres).
PUSH_M = 0.01

_GRASPS = ("grasp", "close")
_NAMED = re.compile(r"\(([^()]+)\)\s*$")


def _first_valid_grasp(transitions):
    """(index of the grasp start, index of its valid exit) of the first valid grasp."""
    for i, r in enumerate(transitions):
        if r.target in _GRASPS:
            for j in range(i + 1, len(transitions)):
                if transitions[j].source == r.target:
                    if "grasp_valid" in transitions[j].cause:
                        return i, j
                    break
    return None


def _grasp_outcomes(transitions, target: str):
    """[(time, object, valid?)] of every grasp: the object its start names (a planner with
    candidates names it), else ``target`` (the scene's one object)."""
    out = []
    for i, r in enumerate(transitions):
        if r.target not in _GRASPS:
            continue
        named = _NAMED.search(r.cause)
        valid = next((("grasp_valid" in e.cause) for e in transitions[i + 1:]
                      if e.source == r.target), False)
        out.append((r.t, named.group(1) if named else target, valid))
    return out


def autonomy_metrics(plant, frames: dict, target: str, log, transitions) -> dict:
    """The comparison's metrics of one trial.

    ``frames``: each candidate object's name → its ``center`` frame (the one ``target`` the
    user went for among them); ``log``: the task's logs (``state``, ``X_WT``, ``mode`` and,
    with shared autonomy, ``user_share``); ``transitions``: the planner's (a grasp's start
    names the object it closed on, :class:`~..planner.AssistivePlanner` with candidates).
    ``path_length_m`` is the TCP's path in free control."""
    t = log.times
    out = {}
    first = _first_valid_grasp(transitions)
    if first is not None:
        i, _ = first
        start = transitions[i].t
        held = next((r.t for r in transitions[i + 1:] if r.target == "MOVE_WITH_OBJECT"), None)
        out["reach_s"] = float(start)
        out["grasp_lift_s"] = None if held is None else float(held - start)
    else:
        out["reach_s"] = out["grasp_lift_s"] = None
    outcomes = _grasp_outcomes(transitions, target)
    out["wrong_object_attempts"] = sum(1 for _, name, _ in outcomes if name != target)
    out["wrong_object_grasps"] = sum(1 for _, name, ok in outcomes if ok and name != target)
    # Objects pushed: each one's horizontal displacement before its own first valid grasp
    # (the whole trial for one never grasped).
    grasped_at = {}
    for t_grasp, name, ok in outcomes:
        if ok:
            grasped_at.setdefault(name, t_grasp)
    if not frames or not t.size:
        out.update({"objects_pushed": 0, "target_pushed_while_aligning": False,
                    "max_push_m": 0.0})
    else:
        X = log.trace("state")
        scratch = plant.CreateDefaultContext()
        # Every 0.1 s of the log (a push lasts longer), and the last sample.
        stride = max(1, int(round(0.1 / np.median(np.diff(t))))) if t.size > 1 else 1
        steps = sorted(set(range(0, t.size, stride)) | {t.size - 1})
        start = {}
        push = {name: 0.0 for name in frames}
        for i in steps:
            plant.SetPositionsAndVelocities(scratch, X[:, i])
            for name, frame in frames.items():
                p = frame.CalcPoseInWorld(scratch).translation()[:2]
                start.setdefault(name, p)
                if t[i] < grasped_at.get(name, np.inf):
                    push[name] = max(push[name], float(np.linalg.norm(p - start[name])))
        out["objects_pushed"] = sum(1 for d in push.values() if d > PUSH_M)
        out["target_pushed_while_aligning"] = bool(push.get(target, 0.0) > PUSH_M)
        out["max_push_m"] = max(push.values())
        out["push_m"] = {name: round(d, 4) for name, d in push.items()}
    # The user's share: the fraction of free control with the hand empty in which the
    # user's part of the command outweighs the robot's (1 without shared autonomy).
    mode = np.rint(log.trace("mode")[0]).astype(int)
    move = mode == 0
    if "user_share" in log.data and move.any():
        share = log.trace("user_share")[0]
        out["user_dominant_fraction"] = float(np.mean(share[move] > 0.5))
        out["user_share_mean"] = float(np.mean(share[move]))
    else:
        out["user_dominant_fraction"] = 1.0 if move.any() else None
        out["user_share_mean"] = 1.0 if move.any() else None
    p = log.trace("X_WT")[4:7]
    free = np.isin(mode, [0, 1])  # MOVE, MOVE_WITH_OBJECT (SkillModes: the free modes first)
    steps = np.linalg.norm(np.diff(p, axis=1), axis=0)
    out["path_length_m"] = float(np.sum(steps[free[1:] & free[:-1]]))
    return out
