"""Metrics, timeline, progress and summary of an assisted task (drinking, pick-and-place, ...):
success is judged by the task's own criteria (``task.success``)."""

import math

import numpy as np
from pydrake.systems.framework import Context

from ..analysis.fault_metrics import fault_metrics, true_tcp_positions, wall_penetration
from ..analysis.timeline_plots import assistive_fraction, plot_task_timeline
from ..control.virtual_environment import walls_from_params
from ..parts import BuiltDiagram
from ..planner import FREE_MODES
from .autonomy_metrics import autonomy_metrics

__all__ = ["attach_metrics"]


def attach_metrics(built: BuiltDiagram, *, place) -> None:
    """Sets the built task diagram's metrics, figure, progress status, stop test, summary."""
    scenario, station = built.scenario, built.station
    plant = station.plant
    planner = built.parts["planner"]
    task = built.parts.get("participant_task")
    obj = plant.GetModelInstanceByName(scenario.task.object)
    center = plant.GetFrameByName("center", obj)
    names = planner.mode_names
    place = np.asarray(place, dtype=float)
    kernel = scenario.drivers.arm.kernel
    walls = walls_from_params(kernel.walls) if kernel.walls is not None else []
    frames = {n: plant.GetFrameByName("center", plant.GetModelInstanceByName(n))
              for n in (scenario.task.clutter.names or [scenario.task.object])}

    def planner_context(context):
        return planner.GetMyContextFromRoot(context)

    def final_index(context) -> int | None:
        if task is None:
            return None
        return int(task.get_output_port_subgoal().Eval(task.GetMyContextFromRoot(context))[0])

    def status(context) -> str:
        text = planner.mode(planner_context(context))
        if task is not None:
            text += f" | {task.subgoal(task.GetMyContextFromRoot(context)).name}"
        return text

    low = np.asarray(scenario.task.workspace_min, dtype=float)
    high = np.asarray(scenario.task.workspace_max, dtype=float)

    def outside(context) -> np.ndarray | None:
        """The object's position when it has left the workspace, else None."""
        p = center.CalcPoseInWorld(plant.GetMyContextFromRoot(context)).translation()
        return p if np.any(p < low) or np.any(p > high) else None

    def done(context) -> bool:
        if outside(context) is not None:
            return True
        if task is None or scenario.task.stop_after_done_s <= 0:
            return False
        k = final_index(context)
        if k < len(task.subgoals) - 1:
            return False
        pc = planner_context(context)
        if planner.mode(pc) not in FREE_MODES:
            return False
        start = _subgoal_start(built.logs.read(context), k)
        return start is not None and context.get_time() - start >= scenario.task.stop_after_done_s

    def metrics(initial: Context, final: Context) -> dict:
        log = built.logs.read(final)
        pc = planner_context(final)
        transitions = planner.transitions(pc)
        t_end = float(final.get_time())
        t = log.times
        out = {}
        # The task's phases: the participant's sub-goals.
        k = log.trace("subgoal")[0] if task is not None else None
        phase_times, task_time = {}, None
        if k is not None:
            goals = task.subgoals
            for i, g in enumerate(goals[:-1]):
                inside = t[k == i]
                if inside.size:
                    end = t[np.flatnonzero(k > i)[0]] if np.any(k > i) else t_end
                    phase_times[g.name] = float(end - inside[0])
            last = np.flatnonzero(k == len(goals) - 1)
            task_time = float(t[last[0]]) if last.size else None
        # Object: dropped while held? where is it at the end?
        X = log.trace("state")
        scratch = plant.CreateDefaultContext()
        payload = log.trace("payload")[0]
        tcp = log.trace("X_WT")[4:7]
        held = payload > 0.5 * max(float(payload.max()), 1e-9)
        start_z = center.CalcPoseInWorld(plant.GetMyContextFromRoot(initial)).translation()[2]
        released = set(np.flatnonzero(held[:-1] & ~held[1:]) + 1)
        gap, fell, fell_held, let_go = 0.0, False, False, False
        for i in sorted(set(range(0, t.size, 5)) | released):
            plant.SetPositionsAndVelocities(scratch, X[:, i])
            X_i = center.CalcPoseInWorld(scratch)
            p_WO = X_i.translation()
            if held[i]:
                gap = max(gap, float(np.linalg.norm(p_WO - tcp[:, i])))
            if i in released and p_WO[2] > start_z + 0.03:  # let go in the air
                let_go = True
            down = p_WO[2] < start_z - 0.05 or X_i.rotation().matrix()[2, 2] < 0.5
            if not fell and down:  # below where it stood, or tipped over (> 60°)
                fell, fell_held = True, bool(held[:i + 1].any())
        # Dropped: it left the hand while held, was let go in the air (without assistance
        # a trigger opens the hand anywhere), or fell after it had been held. Knocked over:
        # it fell or tipped before it was ever held.
        dropped = bool(gap > 0.05 or let_go or fell_held)
        plant.SetPositionsAndVelocities(scratch, X[:, -1])
        X_WO = center.CalcPoseInWorld(scratch)
        tilt = math.degrees(math.acos(np.clip(X_WO.rotation().matrix()[2, 2], -1.0, 1.0)))
        error = float(np.linalg.norm((X_WO.translation() - place)[:2]))
        criteria = scenario.task.success
        resting = abs(X_WO.translation()[2] - place[2]) < criteria.rest_height_m
        hand_open = planner.get_output_port_hand_command().Eval(pc)[0] == 0.0
        grasp_starts = [r for r in transitions if r.target in ("grasp", "close")]
        failed = [r for r in transitions if r.source in ("grasp", "close")
                  and "grasp_invalid" in r.cause]
        trigger = log.trace("trigger")[0]
        triggers = int(np.sum((trigger[1:] >= 0.5) & (trigger[:-1] < 0.5)) + (trigger[0] >= 0.5))
        complete = task_time is not None
        # From the plant's TCP (the kernel's, X_WT, comes from the encoders a fault may
        # corrupt).
        penetration = max(wall_penetration(walls, true_tcp_positions(
            plant, plant.GetFrameByName("tcp", station.hand), X)).values(), default=0.0)
        t_frac = task_time if task_time is not None else t_end
        gone = outside(final)
        out.update({
            "end_reason": (None if gone is None else
                           f"{scenario.task.object} left the workspace at "
                           f"({gone[0]:.2f}, {gone[1]:.2f}, {gone[2]:.2f}) m"),
            "success": bool(gone is None and complete and not dropped
                            and tilt < criteria.max_tilt_deg and resting
                            and error <= criteria.place_tolerance_m
                            and (hand_open or not criteria.hand_open)),
            "task_complete": complete,
            "task_time_s": task_time,
            "phase_times_s": phase_times,
            "assistive_fraction": float(assistive_fraction(
                [r for r in transitions if r.t <= t_frac], t_frac)) if t_frac > 0 else 0.0,
            "triggers": triggers,
            "ignored_triggers": planner.counters(pc)["ignored_triggers"],
            "grasp_attempts": len(grasp_starts),
            "failed_grasps": len(failed),
            "dropped": dropped,
            "knocked_over": fell and not fell_held,
            "max_hold_gap_m": gap,
            "max_wall_penetration_m": penetration,
            "bottle_upright_error_m": error,
            "object_tilt_deg": tilt,
            "object_displacement_m": float(np.linalg.norm(
                X_WO.translation() - center.CalcPoseInWorld(
                    plant.GetMyContextFromRoot(initial)).translation())),
            "final_mode": planner.mode(pc),
            "transitions": [[round(r.t, 3), r.source, r.target, r.cause] for r in transitions],
        })
        out["assistance"] = scenario.planner.mode()
        out.update(autonomy_metrics(plant, frames, scenario.task.object, log, transitions))
        if "p_WMouth_true" in log.data:
            out.update(_tracking_metrics(log, transitions, planner.library))
        out.update(_link_metrics(built.parts["hmi"], final))
        out.update(fault_metrics(station, final))
        return out

    def figure(context: Context):
        pc = planner_context(context)
        log = built.logs.read(context)
        trigger = log.trace("trigger")[0]
        rises = log.times[np.flatnonzero((trigger[1:] >= 0.5) & (trigger[:-1] < 0.5)) + 1]
        mode = f"assistance {scenario.planner.mode()}"
        return plot_task_timeline(planner.transitions(pc), float(context.get_time()),
                                  skill_order=names[2:], triggers=rises,
                                  faults=[(f.at, f.until, _fault_label(f))
                                          for f in scenario.faults],
                                  title=f"{scenario.name} ({mode}, seed "
                                        f"{scenario.simulation.seed})")

    def summary(m: dict) -> list[str]:
        phases = ", ".join(f"{k.split(',')[0]} {v:.1f} s" for k, v in m["phase_times_s"].items())
        task_time = (f"{m['task_time_s']:.1f} s" if m["task_time_s"] is not None
                     else "not completed")
        return [
            f"{'SUCCESS' if m['success'] else 'FAILED'}: task time {task_time}, "
            f"final mode {m['final_mode']}"
            + (f" ({m['end_reason']})" if m.get("end_reason") else ""),
            f"phases: {phases or '-'}",
            f"assistive skills {100 * m['assistive_fraction']:.0f} % of the task; "
            f"{m['triggers']} triggers ({m['ignored_triggers']} ignored)",
            f"grasps: {m['grasp_attempts']} attempts, {m['failed_grasps']} failed; "
            f"dropped: {'yes' if m['dropped'] else 'no'}"
            f"{' (knocked over before the grasp)' if m['knocked_over'] else ''}",
            f"reach {_s(m.get('reach_s'))}, grasp and lift {_s(m.get('grasp_lift_s'))}; "
            f"wrong-object grasps {m.get('wrong_object_grasps', 0)}, objects pushed "
            f"{m.get('objects_pushed', 0)}; the user's command dominant "
            f"{_pct(m.get('user_dominant_fraction'))} of free control",
            f"object {1000 * m['bottle_upright_error_m']:.0f} mm from its place target, "
            f"tilted {m['object_tilt_deg']:.1f}°; wall penetration "
            f"{1000 * m['max_wall_penetration_m']:.1f} mm",
        ]

    built.metrics, built.figure, built.figure_name = metrics, figure, "timeline"
    built.status, built.done, built.summary = status, done, summary


def _s(x) -> str:
    return "-" if x is None else f"{x:.1f} s"


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _subgoal_start(log, k: int) -> float | None:
    if "subgoal" not in log.data or not log.times.size:
        return None
    inside = np.flatnonzero(log.trace("subgoal")[0] >= k)
    return float(log.times[inside[0]]) if inside.size else None


def _tracking_metrics(log, transitions, library) -> dict:
    """The face tracker's mouth against the model's (valid frames; the estimate is the last
    frame's), at the starts of the skills a trigger near the mouth begins, and the backs-off
    its sudden-motion flag caused."""
    error = np.linalg.norm(log.trace("p_WMouth_tracked") - log.trace("p_WMouth_true"), axis=0)
    valid = log.trace("tracker_valid")[0] > 0.5
    at_mouth = {s.name for s in library.skills if s.when is not None and s.when.near == "mouth"}
    starts = [r.t for r in transitions if r.target in at_mouth]
    at = [float(error[min(np.searchsorted(log.times, t), error.size - 1)]) for t in starts]
    flag = log.trace("sudden_motion")[0] > 0.5
    return {
        "mouth_tracking_error_max_m": float(error[valid].max()) if valid.any() else None,
        "mouth_tracking_error_median_m": (float(np.median(error[valid])) if valid.any()
                                          else None),
        "mouth_tracking_error_at_drink_m": max(at) if at else None,
        "tracker_valid_fraction": float(valid.mean()) if valid.size else 0.0,
        "sudden_motions": int(np.sum(flag[1:] & ~flag[:-1]) + (flag[:1].sum())),
        "back_offs": sum("sudden_motion" in r.cause for r in transitions),
    }


def _fault_label(fault) -> str:
    where = (f" joint {fault.joint}" if fault.kind not in ("hmi_loss", "camera_blackout")
             else f" {fault.camera}" if fault.camera else "")
    return f"{fault.kind}{where}"


def _link_metrics(hmi, context) -> dict:
    """The HMI link's counts: a network HMI's packets (accepted, dropped by reason, bins
    stale) and an ``hmi_loss`` fault's (lost, periods stale)."""
    out = {}
    source = hmi.systems.get("hmi")
    if hmi.kind == "udp" and source is not None:
        stats = source.stats_dict(source.GetMyContextFromRoot(context))
        out["hmi_packets"] = {"accepted": stats["accepted"], "stale_bins": stats["stale"],
                              "dropped": sum(v for k, v in stats.items()
                                             if k not in ("accepted", "stale")),
                              "dropped_by_reason": {k: v for k, v in stats.items()
                                                    if k not in ("accepted", "stale") and v}}
    link = hmi.systems.get("hmi_link")
    if link is not None:
        lost, stale = link.get_output_port_link_stats().Eval(link.GetMyContextFromRoot(context))
        out["hmi_link"] = {"lost": int(lost), "stale_periods": int(stale)}
    return out
