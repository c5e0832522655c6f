"""The ArUco fiducial we print on objects: its texture, its model points, its detection.

Not a system. The fiducial model (``models/aruco_fiducial.sdf``, written by
``tools/generate_models.py``) is a thin 12 cm plate whose −x face carries the texture
``models/aruco_fiducial.png`` (written by :func:`write_marker_texture`); its frame ``marker``
sits at that face's centre with OpenCV's marker convention: x to the right and y up as seen
facing the marker, z out of the face toward the viewer. The black square of the marker covers
the central 3/4 of the plate (the rest is the white quiet zone the detector needs).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

__all__ = ["MARKER_DICTIONARY", "MARKER_ID", "MARKER_SIDE_M", "PLATE_SIDE_M", "TEXTURE_NAME",
           "detect_marker", "marker_corners", "marker_texture", "write_marker_texture"]

#: OpenCV's 4×4-bit dictionary (50 markers): large cells, detectable when small.
MARKER_DICTIONARY = cv2.aruco.DICT_4X4_50
#: The marker we print.
MARKER_ID = 7
#: Side of the plate (m) and of the marker's black square on it (3/4 of the plate).
PLATE_SIDE_M = 0.12
MARKER_SIDE_M = 0.75 * PLATE_SIDE_M
#: File name of the texture next to the fiducial model.
TEXTURE_NAME = "aruco_fiducial.png"
_TEXTURE_PX = 512


def _dictionary():
    return cv2.aruco.getPredefinedDictionary(MARKER_DICTIONARY)


def marker_texture(marker_id: int = MARKER_ID, pixels: int = _TEXTURE_PX) -> np.ndarray:
    """The plate's texture: the marker (3/4 of the side) centred on white, (pixels, pixels)."""
    border = pixels // 8
    texture = np.full((pixels, pixels), 255, np.uint8)
    texture[border:pixels - border, border:pixels - border] = cv2.aruco.generateImageMarker(
        _dictionary(), marker_id, pixels - 2 * border)
    return texture


def write_marker_texture(directory: str | Path) -> Path:
    """Writes ``aruco_fiducial.png`` into ``directory`` (the models folder)."""
    path = Path(directory) / TEXTURE_NAME
    if not cv2.imwrite(str(path), marker_texture()):
        raise ValueError(f"write_marker_texture: cannot write {path}")
    return path


def marker_corners(side: float = MARKER_SIDE_M) -> np.ndarray:
    """The marker's 4 corners in its frame, in the detector's order (top-left, top-right,
    bottom-right, bottom-left as seen facing it): (4, 3)."""
    h = side / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def detect_marker(image, marker_id: int = MARKER_ID, refine: bool = True
                  ) -> np.ndarray | None:
    """The (4, 2) pixel corners of ``marker_id``, or None if not seen.

    ``image``: an ImageRgba8U, an RGB(A) or a grey uint8 array. ``cv2.aruco`` finds and
    decodes the marker; with ``refine`` the corners are then the intersections of lines
    fitted to the square's four edges (:func:`refine_corners`).
    """
    data = np.asarray(getattr(image, "data", image))
    if data.ndim == 3:
        data = cv2.cvtColor(np.ascontiguousarray(data[:, :, :3]), cv2.COLOR_RGB2GRAY)
    if data.dtype != np.uint8 or data.size == 0:
        return None
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    corners, ids, _ = cv2.aruco.ArucoDetector(_dictionary(), params).detectMarkers(data)
    if ids is None:
        return None
    for c, i in zip(corners, ids.ravel()):
        if int(i) == marker_id:
            c = np.asarray(c, dtype=float).reshape(4, 2)
            return refine_corners(data, c) if refine else c
    return None


def _bilinear(gray: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    h, w = gray.shape
    x = np.clip(x, 0, w - 1.001)
    y = np.clip(y, 0, h - 1.001)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    g = gray.astype(float)
    return ((1 - fx) * (1 - fy) * g[y0, x0] + fx * (1 - fy) * g[y0, x0 + 1]
            + (1 - fx) * fy * g[y0 + 1, x0] + fx * fy * g[y0 + 1, x0 + 1])


def refine_corners(gray: np.ndarray, corners: np.ndarray, reach: float = 3.0,
                   margin: float = 0.15) -> np.ndarray:
    """Corners as intersections of the square's edge lines, each fitted (total least squares)
    to the sub-pixel points where the intensity, sampled across the edge, crosses midway
    between the dark inside and the light outside. Keeps the input corners if an edge has
    too few points or the lines are degenerate."""
    lines = []
    centre = corners.mean(axis=0)
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        length = np.linalg.norm(b - a)
        if not length > 8.0:
            return corners
        d = (b - a) / length
        n = np.array([-d[1], d[0]])
        if n @ (a - centre) < 0:
            n = -n  # outward normal
        s = np.linspace(margin, 1 - margin, max(8, int(length)))
        base = a[None, :] + s[:, None] * (b - a)[None, :]
        offsets = np.linspace(-reach, reach, int(8 * reach) + 1)
        px = base[:, None, 0] + offsets[None, :] * n[0]
        py = base[:, None, 1] + offsets[None, :] * n[1]
        profile = _bilinear(gray, px, py)
        points = []
        for row, values in zip(range(len(s)), profile):
            lo, hi = values[:4].mean(), values[-4:].mean()
            if not hi - lo > 40.0:
                continue
            level = 0.5 * (lo + hi)
            above = np.flatnonzero(values >= level)
            if not above.size or above[0] == 0:
                continue
            j = above[0]
            t = offsets[j - 1] + (level - values[j - 1]) / (values[j] - values[j - 1]) * (
                offsets[j] - offsets[j - 1])
            points.append(base[row] + t * n)
        if len(points) < 5:
            return corners
        points = np.asarray(points)
        mean = points.mean(axis=0)
        _, _, vt = np.linalg.svd(points - mean)
        normal = vt[1]
        lines.append((normal, normal @ mean))
    refined = []
    for k in range(4):
        (n1, c1), (n2, c2) = lines[(k - 1) % 4], lines[k]
        A = np.array([n1, n2])
        if abs(np.linalg.det(A)) < 1e-6:
            return corners
        refined.append(np.linalg.solve(A, [c1, c2]))
    refined = np.asarray(refined)
    if np.max(np.linalg.norm(refined - corners, axis=1)) > 3.0:
        return corners
    return refined
