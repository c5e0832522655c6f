"""StereoFaceTracker: ISAC's 1-D searches by hand, stereo depth, 3-D error over a rendered head
trajectory at 0.8–1.2 m, sudden forward motion flagged within 100 ms, hostile images."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from pydrake.systems.sensors import ImageRgba8U

from assistive_drake.perception import StereoFaceTracker, StereoFaceTrackerParams
from assistive_drake.perception.camera import PinholeCamera, StereoRigParams
from assistive_drake.perception.stereo_face_tracker import (column_search, hairline_search,
                                                            track_point)
from assistive_drake.validation import ScenarioError

from perception_fixtures import RIG, FaceScene, FrameRunner, face_scene

PERIOD = 1.0 / 30.0


def image(data: np.ndarray) -> ImageRgba8U:
    h, w = data.shape[:2]
    out = ImageRgba8U(w, h)
    out.mutable_data[:] = data
    return out


def blank(h=240, w=320, value=230) -> np.ndarray:
    data = np.full((h, w, 4), value, np.uint8)
    data[:, :, 3] = 255
    return data


def synthetic_head(cx=160, top=60, hairline=90, half_width=40) -> np.ndarray:
    """Light background; a dark hair block over columns cx±half_width, rows top..hairline−1,
    a skin-coloured face below it."""
    data = blank()
    data[top:hairline, cx - half_width:cx + half_width + 1, :3] = 10
    data[hairline:hairline + 60, cx - half_width:cx + half_width + 1, :3] = (220, 170, 135)
    return data


@pytest.fixture(scope="module")
def scene() -> FaceScene:
    return face_scene()


def tracker_for(scene: FaceScene, params=None, q0=(0.0, 0.0, 0.0)) -> StereoFaceTracker:
    """The tracker with its point selected (and offsets set) on the head at q0."""
    scene.set_head(q0)
    return StereoFaceTracker(*scene.cameras, params or StereoFaceTrackerParams(),
                             initial_forehead=scene.frame("forehead"),
                             initial_mouth=scene.frame("mouth"))


def run(scene: FaceScene, tracker, q_of_t, times):
    """Renders the head at q(t) for each frame time, feeds the tracker; per-frame records."""
    runner = FrameRunner(tracker)
    rows = []
    for t in times:
        scene.set_head(q_of_t(t))
        left, right = scene.images()
        runner.feed(t, left_image=left, right_image=right)
        rows.append(dict(t=t, forehead=scene.frame("forehead"), mouth=scene.frame("mouth"),
                         p_forehead=runner.output("p_WForehead"),
                         p_mouth=runner.output("p_WMouth"), v=runner.output("v_WHead"),
                         flag=runner.output("sudden_motion")[0],
                         valid=runner.output("valid")[0],
                         distance=np.linalg.norm(scene.frame("forehead")
                                                 - np.asarray(RIG.center))))
    return rows


def test_ports(scene):
    tracker = tracker_for(scene)
    assert tracker.get_input_port_left_image().get_name() == "left_image"
    assert tracker.get_input_port_right_image().get_name() == "right_image"
    sizes = {"p_WForehead": 3, "p_WMouth": 3, "v_WHead": 3, "sudden_motion": 1, "valid": 1,
             "pixels": 4}
    for name, size in sizes.items():
        port = getattr(tracker, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == size


def test_one_dimensional_searches_by_hand():
    data = synthetic_head(cx=160, top=60, hairline=90, half_width=40)
    # Vertical search in column 150 from row 80: hair rows 60..89, light from 90 → 89.5.
    assert hairline_search(data, 150, 80, 16, 60) == 89.5
    # Horizontal search in row 85 through column 150: dark 120..200 → centre 160.
    assert column_search(data, 150, 85, 60) == 160.0
    # Not dark at the start column: no run.
    assert column_search(data, 20, 85, 60) is None
    # No edge within the window (all light).
    assert hairline_search(data, 20, 80, 16, 60) is None
    params = StereoFaceTrackerParams(row_offsets=[2, 4])
    assert track_point(data, 150, 80, params) == (160.0, 89.5)


def test_triangulation_by_hand():
    """A rectified pair: z_a = f b / d, z = z_a − δ, x = (u_L − c_x) z_a / f, y likewise."""
    rig = StereoRigParams(center=[0, 0, 1], look_at=[1, 0, 1], baseline=0.2)
    left, right = rig.cameras()
    params = StereoFaceTrackerParams(forehead_depth=0.1)
    tracker = StereoFaceTracker(left, right, params)
    f, cx, cy = left.f, left.cx, left.cy
    uL, uR, v = cx + 30.0, cx - 60.0, cy - 20.0
    z_a = f * 0.2 / 90.0
    z = z_a - 0.1
    p_C = np.array([30.0 * z_a / f, -20.0 * z / f, z])
    np.testing.assert_allclose(tracker.triangulate(uL, v, uR, v), left.X_PC.multiply(p_C),
                               atol=1e-12)
    # Camera looks along world +x: z_C = x_W, x_C = −y_W, y_C = −z_W, left camera at y = +0.1.
    np.testing.assert_allclose(tracker.triangulate(uL, v, uR, v),
                               [z, 0.1 - 30.0 * z_a / f, 1.0 + 20.0 * z / f], atol=1e-12)
    assert tracker.triangulate(uL, v, uL, v) is None  # zero disparity: no match
    assert tracker.triangulate(uR, v, uL, v) is None  # negative


def test_rig_must_be_rectified():
    left, right = StereoRigParams(center=[0, 0, 1], look_at=[1, 0, 1]).cameras()
    with pytest.raises(ValueError, match="right camera must sit"):
        StereoFaceTracker(right, left)
    tilted = PinholeCamera(right.width, right.height, right.fov_y,
                           StereoRigParams(center=[0, 0, 1], look_at=[1, 0.3, 1]).cameras()[1]
                           .X_PC)
    with pytest.raises(ValueError, match="not rectified"):
        StereoFaceTracker(left, tilted)


@pytest.mark.parametrize("overrides,fragment", [
    (dict(mode="correlation"), "mode"),
    (dict(threshold=300.0), "threshold"),
    (dict(row_offsets=[]), "row_offsets"),
    (dict(toward_arm=[0.0, 0.0, 0.0]), "toward_arm"),
    (dict(sudden_speed=0.0), "sudden_speed"),
])
def test_bad_params(overrides, fragment):
    with pytest.raises(ScenarioError, match=fragment):
        StereoFaceTrackerParams(**overrides).check("face.yaml", "tracker")


@pytest.mark.slow
def test_three_d_error_below_1cm_at_0p8_to_1p2_m(scene):
    """The head sweeps from 0.8 m to 1.2 m from the rig while moving sideways and up/down;
    forehead and mouth stay within 1 cm of the model's frames, and slow motion away from
    the arm raises no flag."""
    duration = 2.4

    def q(t):
        s = t / duration
        return [0.19 - 0.41 * s, 0.06 * np.sin(2 * np.pi * s), 0.03 * np.sin(4 * np.pi * s)]

    rows = run(scene, tracker_for(scene, q0=q(0.0)), q,
               np.arange(0.0, duration + 1e-9, PERIOD))
    distances = [r["distance"] for r in rows]
    assert min(distances) <= 0.81 and max(distances) >= 1.19
    assert all(r["valid"] == 1.0 for r in rows)
    forehead = max(np.linalg.norm(r["p_forehead"] - r["forehead"]) for r in rows)
    mouth = max(np.linalg.norm(r["p_mouth"] - r["mouth"]) for r in rows)
    assert forehead <= 0.01 and mouth <= 0.01
    assert not any(r["flag"] for r in rows)
    print(f"\ntracker 3-D error over {min(distances):.2f}–{max(distances):.2f} m: "
          f"forehead max {forehead * 1000:.1f} mm, mouth max {mouth * 1000:.1f} mm")


@pytest.mark.slow
def test_sudden_forward_motion_flagged_within_100ms(scene):
    """Still head, then 0.4 m/s toward the arm from t0 = 0.31 s (between frames)."""
    t0, speed = 0.31, 0.4

    def q(t):
        return [speed * min(max(t - t0, 0.0), 0.2), 0.0, 0.0]

    rows = run(scene, tracker_for(scene), q, np.arange(0.0, 0.6, PERIOD))
    flagged = [r["t"] for r in rows if r["flag"]]
    assert flagged, "the sudden motion was not flagged"
    assert flagged[0] > t0
    delay = flagged[0] - t0
    assert delay <= 0.1
    print(f"\nsudden forward motion at {speed} m/s flagged after {delay * 1000:.0f} ms")


@pytest.mark.slow
def test_haar_mode_tracks_the_rendered_face(scene):
    """The cascade also finds the rendered (cartoon) face: a coarser but valid track."""
    params = StereoFaceTrackerParams(mode="haar")
    rows = run(scene, tracker_for(scene, params),
               lambda t: [0.1 * t, 0.05 * t, 0.0], np.arange(0.0, 0.3, PERIOD))
    assert all(r["valid"] == 1.0 for r in rows)
    error = max(np.linalg.norm(r["p_forehead"] - r["forehead"]) for r in rows)
    assert error < 0.05


def test_lost_head_holds_position_and_never_outputs_non_finite(scene):
    tracker = tracker_for(scene)
    runner = FrameRunner(tracker)
    left, right = scene.images()
    runner.feed(0.0, left_image=left, right_image=right)
    held = runner.output("p_WForehead")
    for k, data in enumerate((blank(value=0), blank(value=255),
                              np.random.default_rng(0).integers(0, 256, (240, 320, 4),
                                                                dtype=np.uint8))):
        runner.feed((k + 1) * PERIOD, left_image=image(data), right_image=image(data))
        for name in ("p_WForehead", "p_WMouth", "v_WHead", "sudden_motion", "valid",
                     "pixels"):
            assert np.all(np.isfinite(runner.output(name))), name
        assert runner.output("valid")[0] == 0.0
        assert runner.output("sudden_motion")[0] == 0.0
        np.testing.assert_array_equal(runner.output("p_WForehead"), held)
        np.testing.assert_array_equal(runner.output("v_WHead"), np.zeros(3))


@settings(max_examples=200, deadline=None)
@given(u=st.floats(allow_nan=True, allow_infinity=True, width=32),
       v=st.floats(allow_nan=True, allow_infinity=True, width=32),
       seed=st.integers(0, 2**16), fill=st.floats(0.0, 1.0))
def test_search_on_hostile_input_is_none_or_finite(u, v, seed, fill):
    rng = np.random.default_rng(seed)
    data = (rng.random((48, 64, 4)) < fill).astype(np.uint8) * 255
    found = track_point(data, u, v, StereoFaceTrackerParams(search_half_window=8,
                                                             row_offsets=[1, 2]))
    assert found is None or (np.all(np.isfinite(found)) and 0 <= found[0] < 64
                             and 0 <= found[1] <= 48)
