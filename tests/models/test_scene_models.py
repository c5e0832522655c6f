"""Every model parses on its own; scene models have the sizes, masses and frames we use."""

import numpy as np
import pytest
from pydrake.geometry import Box, Cylinder, Role, Sphere, VolumeMesh, TriangleSurfaceMesh

from ._util import MODELS_DIR, load, weld_to_world

ALL_MODELS = sorted(p.name for p in MODELS_DIR.glob("*.sdf"))


def test_the_expected_models_exist():
    assert set(ALL_MODELS) >= {"arm7.sdf", "hand5.sdf", "gripper2.sdf", "table.sdf",
                               "bottle.sdf", "glass.sdf", "seated_user.sdf",
                               "mobile_base.sdf"}


@pytest.mark.parametrize("file_name", ALL_MODELS)
def test_parses_on_its_own(file_name):
    loaded = load(file_name)  # strict: parser warnings fail
    plant = loaded.plant
    assert plant.GetModelInstanceName(loaded.model) == file_name.removesuffix(".sdf")
    bodies = plant.GetBodyIndices(loaded.model)
    assert bodies
    for i in bodies:
        body = plant.get_body(i)
        assert body.default_mass() > 0, body.name()
        assert body.default_spatial_inertia().IsPhysicallyValid(), body.name()
    inspector = loaded.scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kProximity) > 0
    assert inspector.NumGeometriesWithRole(Role.kIllustration) > 0


def frame_pose(loaded, name, relative_to=None):
    """X_AF of model frame ``name`` relative to frame ``relative_to`` (default: model's
    root body frame)."""
    plant = loaded.plant
    frame = plant.GetFrameByName(name, loaded.model)
    reference = (plant.GetFrameByName(relative_to, loaded.model) if relative_to
                 else frame.body().body_frame())
    return plant.CalcRelativeTransform(loaded.plant_context, reference, frame)


def total_mass(loaded):
    return loaded.plant.CalcTotalMass(loaded.plant_context, [loaded.model])


def collision_shapes(loaded, body_name):
    plant = loaded.plant
    inspector = loaded.scene_graph.model_inspector()
    body = plant.GetBodyByName(body_name, loaded.model)
    return [(g, inspector.GetShape(g), inspector.GetPoseInFrame(g))
            for g in plant.GetCollisionGeometriesForBody(body)]


def friction(loaded, geometry_id):
    props = loaded.scene_graph.model_inspector().GetProximityProperties(geometry_id)
    mu = props.GetProperty("material", "coulomb_friction")
    return mu.static_friction(), mu.dynamic_friction()


def is_compliant_hydroelastic(loaded, geometry_id):
    mesh = loaded.scene_graph.model_inspector().maybe_get_hydroelastic_mesh(geometry_id)
    return isinstance(mesh, VolumeMesh)


def is_rigid_hydroelastic(loaded, geometry_id):
    mesh = loaded.scene_graph.model_inspector().maybe_get_hydroelastic_mesh(geometry_id)
    return isinstance(mesh, TriangleSurfaceMesh)


def test_bottle():
    bottle = load("bottle.sdf")
    assert total_mass(bottle) == pytest.approx(0.30)
    body = bottle.plant.GetBodyByName("bottle_link", bottle.model)
    np.testing.assert_allclose(body.default_com(), [0, 0, 0.10], atol=1e-12)
    ((g, shape, X_BG),) = collision_shapes(bottle, "bottle_link")
    assert isinstance(shape, Cylinder)
    assert 2 * shape.radius() == pytest.approx(0.072)
    assert shape.length() == pytest.approx(0.20)
    np.testing.assert_allclose(X_BG.translation(), [0, 0, 0.10], atol=1e-12)
    assert friction(bottle, g) == pytest.approx((1.0, 1.0))
    assert is_compliant_hydroelastic(bottle, g)
    np.testing.assert_allclose(frame_pose(bottle, "center").translation(), [0, 0, 0.10])
    np.testing.assert_allclose(frame_pose(bottle, "top").translation(), [0, 0, 0.20])
    # A solid cylinder's inertia about the centre of mass.
    M = body.default_spatial_inertia().Shift([0, 0, 0.10]).CalcRotationalInertia()
    m, r, h = 0.30, 0.036, 0.20
    np.testing.assert_allclose(np.diag(M.CopyToFullMatrix3()),
                               [m * (3 * r**2 + h**2) / 12] * 2 + [m * r**2 / 2], rtol=1e-6)


def test_glass():
    glass = load("glass.sdf")
    assert total_mass(glass) == pytest.approx(0.20)
    ((g, shape, X_BG),) = collision_shapes(glass, "glass_link")
    assert 2 * shape.radius() == pytest.approx(0.07)
    assert shape.length() == pytest.approx(0.12)
    np.testing.assert_allclose(X_BG.translation(), [0, 0, 0.06], atol=1e-12)
    assert friction(glass, g) == pytest.approx((1.0, 1.0))
    assert is_compliant_hydroelastic(glass, g)


def test_table():
    table = load("table.sdf", weld_to_world("table_link"))
    assert total_mass(table) == pytest.approx(20.0)
    np.testing.assert_allclose(frame_pose(table, "top_center").translation(), [0, 0, 0.75])
    shapes = collision_shapes(table, "table_link")
    assert len(shapes) == 5  # top and four legs
    tops = [(g, s, X) for g, s, X in shapes
            if isinstance(s, Box) and s.width() == pytest.approx(1.2)]
    ((g, top, X_BG),) = tops
    np.testing.assert_allclose([top.width(), top.depth(), top.height()], [1.2, 0.8, 0.04])
    assert X_BG.translation()[2] + top.height() / 2 == pytest.approx(0.75)
    assert friction(table, g) == pytest.approx((0.6, 0.6))
    assert is_rigid_hydroelastic(table, g)


def test_seated_user():
    user = load("seated_user.sdf", weld_to_world("user_body"))
    assert total_mass(user) == pytest.approx(75.0, abs=5.0)
    kinds = sorted(type(s).__name__ for _, s, _ in collision_shapes(user, "user_body"))
    assert "Sphere" in kinds and kinds.count("Box") >= 3  # head; torso, seat, backrest
    ((head, X_BH),) = [(s, X) for _, s, X in collision_shapes(user, "user_body")
                       if isinstance(s, Sphere)]
    centre = X_BH.translation()
    assert head.radius() == pytest.approx(0.10, abs=0.02)
    assert centre[2] == pytest.approx(1.20, abs=0.05)
    mouth, forehead = frame_pose(user, "mouth"), frame_pose(user, "forehead")
    for X in (mouth, forehead):
        np.testing.assert_allclose(X.rotation().matrix(), np.eye(3), atol=1e-12)  # x forward
        assert np.linalg.norm(X.translation() - centre) == pytest.approx(head.radius())
        assert X.translation()[0] > centre[0] + 0.08  # on the front of the face
    assert mouth.translation()[2] == pytest.approx(centre[2] - 0.04)
    assert forehead.translation()[2] == pytest.approx(centre[2] + 0.05)
    # A light background panel behind the head, dark hair on it.
    inspector = user.scene_graph.model_inspector()
    frame_id = user.plant.GetBodyFrameIdOrThrow(
        user.plant.GetBodyByName("user_body", user.model).index())
    visuals = {inspector.GetName(g).split("::")[-1]: g
               for g in inspector.GetGeometries(frame_id, Role.kIllustration)}
    panel = visuals["background_panel_visual"]
    assert inspector.GetPoseInFrame(panel).translation()[0] < centre[0] - 0.2
    rgba = inspector.GetIllustrationProperties(panel).GetProperty("phong", "diffuse")
    assert min(rgba.r(), rgba.g(), rgba.b()) > 0.85
    hair = inspector.GetIllustrationProperties(visuals["hair_visual"]).GetProperty(
        "phong", "diffuse")
    assert max(hair.r(), hair.g(), hair.b()) < 0.15


def test_mobile_base():
    base = load("mobile_base.sdf")
    plant = base.plant
    assert plant.GetBodyByName("chassis", base.model).is_floating_base_body()
    assert plant.GetBodyByName("chassis", base.model).default_mass() == pytest.approx(40.0)
    assert total_mass(base) == pytest.approx(43.0, abs=3.0)
    assert plant.num_actuators() == 2
    for name, side in (("left", 1), ("right", -1)):
        joint = plant.GetJointByName(f"{name}_wheel", base.model)
        np.testing.assert_allclose(joint.revolute_axis(), [0, 1, 0])
        assert plant.GetJointActuatorByName(f"{name}_wheel", base.model).effort_limit() == \
            pytest.approx(30.0)
        ((g, wheel, X_WG),) = collision_shapes(base, f"{name}_wheel_link")
        assert wheel.radius() == pytest.approx(0.10) and wheel.length() == pytest.approx(0.04)
        X = plant.CalcRelativeTransform(base.plant_context,
                                        plant.GetFrameByName("chassis", base.model),
                                        joint.child_body().body_frame())
        assert X.translation()[1] * side > 0.25  # outside the chassis, on its side
        assert X.translation()[2] == pytest.approx(0.10)  # touching the floor
    casters = [(g, s) for g, s, _ in collision_shapes(base, "chassis") if isinstance(s, Sphere)]
    assert len(casters) == 2
    for g, _ in casters:
        assert friction(base, g) == (0.0, 0.0)
    arm_mount = frame_pose(base, "arm_mount").translation()
    assert arm_mount[0] > 0 and arm_mount[2] == pytest.approx(0.30)
    camera = frame_pose(base, "camera_mount")
    assert camera.translation()[2] == pytest.approx(1.30, abs=0.05)
    np.testing.assert_allclose(camera.rotation().matrix(), np.eye(3), atol=1e-12)


def test_gripper2():
    gripper = load("gripper2.sdf", weld_to_world("mount"))
    plant = gripper.plant
    assert total_mass(gripper) == pytest.approx(0.8, abs=0.1)
    assert plant.num_actuators() == 2
    left = plant.GetJointByName("left_finger_slide", gripper.model)
    right = plant.GetJointByName("right_finger_slide", gripper.model)
    for joint in (left, right):
        assert joint.position_lower_limits()[0] == 0.0
        assert joint.position_upper_limits()[0] == pytest.approx(0.045)
        assert plant.GetJointActuatorByName(joint.name(), gripper.model).effort_limit() == \
            pytest.approx(20.0)

    def pads(q):
        left.set_translation(gripper.plant_context, q)
        right.set_translation(gripper.plant_context, q)
        return (frame_pose(gripper, "left_pad", "mount").translation(),
                frame_pose(gripper, "right_pad", "mount").translation())

    l, r = pads(0.0)
    assert np.linalg.norm(l - r) == pytest.approx(0.09)
    assert l[1] > 0 > r[1]
    tcp = frame_pose(gripper, "tcp", "mount").translation()
    np.testing.assert_allclose(tcp, (l + r) / 2, atol=1e-12)
    assert tcp[2] > 0.05  # in front of the body along the approach axis
    l, r = pads(0.02)
    assert np.linalg.norm(l - r) == pytest.approx(0.05)  # positive closes
    l, r = pads(0.045)
    assert np.linalg.norm(l - r) == pytest.approx(0.0, abs=1e-12)
    pad_shapes = [(g, s) for name in ("left_finger", "right_finger")
                  for g, s, X in collision_shapes(gripper, name)
                  if isinstance(s, Box) and s.depth() == pytest.approx(0.01)
                  and s.height() == pytest.approx(0.05)]
    assert len(pad_shapes) == 2
    for g, s in pad_shapes:
        assert s.width() == pytest.approx(0.04)
        assert friction(gripper, g) == pytest.approx((1.2, 1.2))
        assert is_compliant_hydroelastic(gripper, g)
