"""Benchmark: perception — the ISAC tracker vs. OpenCV's Haar detector on the same rendered
frames, the render cost per frame, the tracker's 3-D error, VVS accuracy; optionally the fetch.

Prints one JSON line per figure. Timings are ratios within this run (the tracker's frame rate
over the Haar detector's on the same stereo pairs); ISAC ran its tracker at 12 Hz on a
SPARCstation 2.

    python benchmarks/bench_perception.py [--frames 60] [--fetch]
"""

import argparse
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "perception"))

from common import emit  # noqa: E402
from perception_fixtures import RIG, FrameRunner, face_scene  # noqa: E402

from assistive_drake.perception import (StereoFaceTracker, StereoFaceTrackerParams,  # noqa
                                        VvsParams)
from assistive_drake.perception.fiducial import (MARKER_SIDE_M, detect_marker,  # noqa: E402
                                                 marker_corners)
from assistive_drake.perception.haar_face_detector import (detect_faces,  # noqa: E402
                                                           frontal_face_cascade)
from assistive_drake.perception.virtual_visual_servo_pose import solve_marker_pose  # noqa


def snapshot(image):
    """A copy of a rendered image (a port's value is a cache entry the next render reuses)."""
    out = type(image)(image.width(), image.height())
    out.mutable_data[:] = image.data
    return out


def head_path(t, duration):
    s = t / duration
    return [0.19 - 0.41 * s, 0.06 * np.sin(2 * np.pi * s), 0.03 * np.sin(4 * np.pi * s)]


def tracker_vs_haar(frames: int):
    scene = face_scene()
    duration = frames / 30.0
    times = np.arange(frames) / 30.0
    scene.set_head(head_path(0.0, duration))
    pairs, truth, render = [], [], []
    for t in times:
        scene.set_head(head_path(t, duration))
        start = time.perf_counter()
        left, right = scene.images()
        render.append((time.perf_counter() - start) / 2)
        pairs.append((snapshot(left), snapshot(right)))
        truth.append(scene.frame("forehead"))
    scene.set_head(head_path(0.0, duration))
    tracker = StereoFaceTracker(*scene.cameras, StereoFaceTrackerParams(),
                                initial_forehead=scene.frame("forehead"),
                                initial_mouth=scene.frame("mouth"))
    runner = FrameRunner(tracker)
    runner.feed(0.0, left_image=pairs[0][0], right_image=pairs[0][1])
    pixels = runner.output("pixels")
    # The tracker's measurement alone, frame after frame (what its update does).
    start = time.perf_counter()
    for left, right in pairs:
        pixels, _ = tracker.measure(left, right, pixels)
    isac = (time.perf_counter() - start) / frames
    cascade = frontal_face_cascade()
    start = time.perf_counter()
    found = 0
    for left, right in pairs:
        found += len(detect_faces(left, cascade)) > 0
        found += len(detect_faces(right, cascade)) > 0
    haar = (time.perf_counter() - start) / frames
    # 3-D error of the full system (offsets from the first frame) over the same frames.
    runner = FrameRunner(StereoFaceTracker(*scene.cameras, StereoFaceTrackerParams(),
                                           initial_forehead=truth[0],
                                           initial_mouth=scene.frame("mouth")))
    worst = 0.0
    for t, (left, right), p_true in zip(times, pairs, truth):
        runner.feed(t, left_image=left, right_image=right)
        worst = max(worst, float(np.linalg.norm(runner.output("p_WForehead") - p_true)))
    distances = [np.linalg.norm(p - np.asarray(RIG.center)) for p in truth]
    emit(figure="render_ms_per_frame_320x240", value=1e3 * float(np.median(render)),
         frames=2 * frames)
    emit(figure="isac_tracker_fps", value=1.0 / isac, unit="stereo pairs/s")
    emit(figure="haar_detector_fps", value=1.0 / haar, unit="stereo pairs/s",
         faces_found=int(found), images=2 * frames)
    emit(figure="tracker_over_haar_fps_ratio", value=haar / isac)
    emit(figure="isac_paper_tracker_hz", value=12.0)
    emit(figure="tracker_3d_error_max_m", value=worst,
         distance_range_m=[float(min(distances)), float(max(distances))])


def vvs_accuracy():
    from pydrake.math import RigidTransform, RotationMatrix
    from test_virtual_visual_servo_pose import CAMERA, POSES, angle, render_fiducial
    worst = [0.0, 0.0, 0.0, 0.0]
    for X in POSES:
        image, X_CM = render_fiducial(X)
        corners = detect_marker(image)
        result = solve_marker_pose(marker_corners(), corners, CAMERA, MARKER_SIDE_M,
                                   RigidTransform(), VvsParams())
        ok, rvec, tvec = cv2.solvePnP(marker_corners(), corners, CAMERA.K, None,
                                      flags=cv2.SOLVEPNP_IPPE_SQUARE)
        ok, rvec, tvec = cv2.solvePnP(marker_corners(), corners, CAMERA.K, None, rvec, tvec,
                                      True, flags=cv2.SOLVEPNP_ITERATIVE)
        R_pnp = RotationMatrix(cv2.Rodrigues(rvec)[0])
        worst = [max(worst[0], np.linalg.norm(result.X_CO.translation() - X_CM.translation())),
                 max(worst[1], angle(result.X_CO.rotation(), X_CM.rotation())),
                 max(worst[2], np.linalg.norm(result.X_CO.translation() - tvec.ravel())),
                 max(worst[3], angle(result.X_CO.rotation(), R_pnp))]
    emit(figure="vvs_error_vs_truth_max", position_m=float(worst[0]),
         orientation_deg=float(np.degrees(worst[1])), poses=len(POSES))
    emit(figure="vvs_vs_solvepnp_max", position_m=float(worst[2]),
         orientation_deg=float(np.degrees(worst[3])))


def render_costs(frames: int = 20):
    """Render time per frame of the scenarios' cameras (the station's ``drivers.cameras``,
    the whole scene in view)."""
    from assistive_drake import build_diagram, load_scenario
    for name in ("face_tracking", "fetch"):
        built = build_diagram(load_scenario(name))
        context = built.create_context()
        plant = built.station.plant
        plant_context = plant.GetMyMutableContextFromRoot(context)
        q = plant.GetPositions(plant_context)
        station_context = built.station.diagram.GetMyContextFromRoot(context)
        for camera in built.scenario.drivers.cameras:
            port = built.station.output(f"{camera}.rgb_image")
            port.Eval(station_context)  # warm up
            times = []
            for k in range(frames):
                plant.SetPositions(plant_context, q + 1e-4 * (k + 1))  # a new frame
                start = time.perf_counter()
                image = port.Eval(station_context)
                times.append(time.perf_counter() - start)
            emit(figure=f"render_ms_per_frame_{name}_{camera}",
                 value=1e3 * float(np.median(times)), size=[image.width(), image.height()])


def fetch():
    from assistive_drake import build_diagram, load_scenario, simulate
    built = build_diagram(load_scenario("fetch"))
    m = simulate(built, progress=False, record=False).metrics
    emit(figure="fetch", success=m["success"], task_time_s=m.get("task_time_s"),
         base_final_error_m=m.get("base_final_error_m"),
         arm_final_error_m=m.get("arm_final_error_m"),
         arm_final_error_rad=m.get("arm_final_error_rad"),
         realtime_factor=m["realtime_factor"])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--fetch", action="store_true", help="also run the fetch scenario")
    args = parser.parse_args()
    tracker_vs_haar(args.frames)
    render_costs()
    vvs_accuracy()
    if args.fetch:
        fetch()


if __name__ == "__main__":
    main()
