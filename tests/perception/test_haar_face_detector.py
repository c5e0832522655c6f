"""HaarFaceDetector: finds the face in a real photograph (scikit-image's astronaut), none in
a blank image; ports; parameters."""

import numpy as np
import pytest
from pydrake.systems.sensors import ImageRgba8U

from assistive_drake.perception import HaarFaceDetector, HaarParams, detect_faces
from assistive_drake.perception.haar_face_detector import frontal_face_cascade, to_gray
from assistive_drake.validation import ScenarioError

from perception_fixtures import FrameRunner

skimage_data = pytest.importorskip("skimage.data")

#: Eileen Collins' face in skimage.data.astronaut() (512 × 512): centre and size, px.
ASTRONAUT_FACE_CENTRE = (224.0, 113.0)
ASTRONAUT_FACE_SIZE = 95.0


def rgba(rgb: np.ndarray) -> ImageRgba8U:
    h, w = rgb.shape[:2]
    image = ImageRgba8U(w, h)
    image.mutable_data[:, :, :3] = rgb
    image.mutable_data[:, :, 3] = 255
    return image


@pytest.fixture(scope="module")
def astronaut() -> np.ndarray:
    return skimage_data.astronaut()


def test_ports():
    detector = HaarFaceDetector()
    assert detector.get_input_port_color_image().get_name() == "color_image"
    assert detector.get_output_port_face().get_name() == "face"
    assert detector.get_output_port_face().size() == 4
    assert detector.get_output_port_found().size() == 1


def test_finds_the_astronauts_face(astronaut):
    boxes = detect_faces(astronaut, frontal_face_cascade(), HaarParams(min_neighbors=5))
    assert len(boxes) == 1
    x, y, w, h = boxes[0]
    np.testing.assert_allclose([x + w / 2, y + h / 2], ASTRONAUT_FACE_CENTRE, atol=15.0)
    assert abs(w - ASTRONAUT_FACE_SIZE) < 25.0


def test_system_on_the_photo_and_on_a_blank_image(astronaut):
    runner = FrameRunner(HaarFaceDetector(HaarParams(min_neighbors=5)))
    runner.feed(0.0, color_image=rgba(astronaut))
    assert runner.output("found")[0] == 1.0
    x, y, w, h = runner.output("face")
    np.testing.assert_allclose([x + w / 2, y + h / 2], ASTRONAUT_FACE_CENTRE, atol=15.0)
    runner.feed(1.0 / 30.0, color_image=rgba(np.full((240, 320, 3), 200, np.uint8)))
    assert runner.output("found")[0] == 0.0
    np.testing.assert_array_equal(runner.output("face"), [x, y, w, h])  # held


def test_gray_conversion_and_tiny_images():
    gray = to_gray(np.dstack([np.full((4, 4), 255, np.uint8)] * 3))
    assert gray.shape == (4, 4) and gray.dtype == np.uint8 and gray[0, 0] == 255
    assert detect_faces(np.zeros((10, 10), np.uint8), frontal_face_cascade()).shape == (0, 4)
    assert detect_faces(np.full((5, 5), np.nan), frontal_face_cascade()).shape == (0, 4)


def test_bad_params():
    with pytest.raises(ScenarioError, match="scale_factor"):
        HaarParams(scale_factor=1.0).check("f.yaml", "haar")
