"""Face detection in real images with OpenCV's Haar frontal-face cascade (Viola–Jones)."""

# No `from __future__ import annotations`: yaml_load_typed reads HaarParams' real types.

import dataclasses

import cv2
import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from ..validation import check_number

__all__ = ["HaarFaceDetector", "HaarParams", "detect_faces", "frontal_face_cascade",
           "to_gray"]


@dataclasses.dataclass(frozen=True)
class HaarParams:
    """Parameters of the cascade's multi-scale search (``detectMultiScale``)."""
    scale_factor: float = 1.1
    min_neighbors: int = 3
    min_size: int = 24
    """Smallest face searched for, px."""
    period: float = 1.0 / 30.0
    """Update period of :class:`HaarFaceDetector`, s (the camera rate)."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.scale_factor", self.scale_factor, low=1.0, low_open=True,
                     high=2.0)
        check_number(where, f"{key}.min_neighbors", self.min_neighbors, low=0)
        check_number(where, f"{key}.min_size", self.min_size, low=8)
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)


def frontal_face_cascade() -> cv2.CascadeClassifier:
    """OpenCV's shipped frontal-face cascade (``haarcascade_frontalface_default.xml``)."""
    path = cv2.data.haarcascades + "haarcascade_frontalface_default.xml"
    cascade = cv2.CascadeClassifier(path)
    if cascade.empty():
        raise ValueError(f"HaarFaceDetector: cannot load the cascade {path}")
    return cascade


def to_gray(image) -> np.ndarray:
    """An (h, w) uint8 grey image from an ImageRgba8U, an (h, w, 3|4) RGB(A) or a grey array."""
    data = np.asarray(getattr(image, "data", image))
    if data.ndim == 3:
        data = data[:, :, 0] if data.shape[2] == 1 else cv2.cvtColor(
            np.ascontiguousarray(data[:, :, :3]), cv2.COLOR_RGB2GRAY)
    if data.dtype != np.uint8:
        data = np.clip(np.nan_to_num(data), 0, 255).astype(np.uint8)
    return data


def detect_faces(image, cascade: cv2.CascadeClassifier, params: HaarParams | None = None
                 ) -> np.ndarray:
    """Face boxes ``[[x, y, w, h], ...]`` (px, float), largest first; empty (0, 4) if none."""
    params = params or HaarParams()
    gray = to_gray(image)
    if gray.size == 0 or min(gray.shape) < params.min_size:
        return np.zeros((0, 4))
    boxes = cascade.detectMultiScale(gray, scaleFactor=params.scale_factor,
                                     minNeighbors=int(params.min_neighbors),
                                     minSize=(int(params.min_size), int(params.min_size)))
    boxes = np.asarray(boxes, dtype=float).reshape(-1, 4)
    return boxes[np.argsort(-boxes[:, 2] * boxes[:, 3])]


class HaarFaceDetector(LeafSystem):
    """The largest frontal face in a colour image, by OpenCV's Haar cascade.

    .. pydrake_system::

        name: HaarFaceDetector
        input_ports:
        - color_image
        output_ports:
        - face
        - found

    Every period (the camera rate) the cascade (Viola & Jones' boosted Haar features, as
    shipped with OpenCV) scans the grey image at all scales; ``face`` is the largest box
    ``[x, y, w, h]`` (px, top-left corner and size) and ``found`` is 1. With no face, ``face``
    keeps its last value and ``found`` is 0. This is the detector for real images; the
    rendered user is tracked faster by :class:`StereoFaceTracker`'s ISAC mode (ISAC paper
    §III.C), which can also use this cascade (``mode: haar``).
    """

    def __init__(self, params: HaarParams | None = None):
        super().__init__()
        self._params = params or HaarParams()
        self._cascade = frontal_face_cascade()
        self._image = self.DeclareAbstractInputPort(
            name="color_image", model_value=Value(ImageRgba8U()))
        self._index = self.DeclareDiscreteState(num_state_variables=5)
        self._face = self.DeclareVectorOutputPort(
            name="face", size=4, calc=self._calc_face, prerequisites_of_calc={self.xd_ticket()})
        self._found = self.DeclareVectorOutputPort(
            name="found", size=1, calc=self._calc_found,
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._params.period,
                                                offset_sec=0.0, update=self._update)

    def get_input_port_color_image(self):
        return self._image

    def get_output_port_face(self):
        return self._face

    def get_output_port_found(self):
        return self._found

    def _calc_face(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._index).value()[:4])

    def _calc_found(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._index).value()[4:5])

    def _update(self, context, discrete_state):
        state = context.get_discrete_state(self._index).value().copy()
        boxes = detect_faces(self._image.Eval(context), self._cascade, self._params)
        if len(boxes):
            state[:4], state[4] = boxes[0], 1.0
        else:
            state[4] = 0.0
        discrete_state.get_mutable_vector(self._index).SetFromVector(state)
