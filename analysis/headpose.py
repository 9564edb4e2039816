"""Head pose (yaw, pitch, roll in degrees) from semantic points in an image.

A generic 3D face (six rigid points: eye corners, nose tip and base) is fitted with
OpenCV's solvePnP using a pinhole camera whose focal length is the image width. Head pose only
gates scoring ("look at the camera"); it never enters the score.

Signs: yaw > 0 when the face turns toward the image's right (the subject's left in an unmirrored
frame), pitch > 0 when the face tilts up, roll > 0 when the head tilts so that the eye on the
image's right is lower (clockwise on screen)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from analysis.layouts import SEMANTIC_INDEX

# A generic face on rigid points only (eye corners, nose tip, nose base: an expression does not
# move them, so a smile does not read as a nod). Units ~ mm (inter-ocular distance 60), x toward
# the image's right, y up, z toward the camera; the heights are the mean face-frame positions of
# the dlib points on frontal portraits.
_MODEL = {
    "eye_inner_R": (-18.5, 0.0, 0.0),
    "eye_outer_R": (-41.5, 0.0, -15.0),
    "eye_inner_L": (18.5, 0.0, 0.0),
    "eye_outer_L": (41.5, 0.0, -15.0),
    "nose_tip": (0.0, -31.0, 32.0),
    "nose_base": (0.0, -41.0, 16.0),
}
_NAMES = tuple(_MODEL)
_IDX = [SEMANTIC_INDEX[n] for n in _NAMES]
# OpenCV camera coordinates: x right, y down, z away from the camera
MODEL_POINTS = np.array([_MODEL[n] for n in _NAMES], dtype=np.float64) * np.array([1, -1, -1])


@dataclass(frozen=True)
class HeadPose:
    yaw: float
    pitch: float
    roll: float

    def as_dict(self) -> dict[str, float]:
        return {
            "yaw": round(self.yaw, 2),
            "pitch": round(self.pitch, 2),
            "roll": round(self.roll, 2),
        }


def camera_matrix(width: int, height: int) -> np.ndarray:
    f = float(width)
    return np.array([[f, 0, width / 2.0], [0, f, height / 2.0], [0, 0, 1]], dtype=np.float64)


def _euler(rot: np.ndarray) -> tuple[float, float, float]:
    """Rotation (3, 3) of the model in camera coordinates -> (yaw, pitch, roll) degrees with the
    signs in the module docstring. R = Rz(roll) @ Ry(yaw') @ Rx(pitch')."""
    sy = -rot[2, 0]
    yaw = np.degrees(np.arcsin(np.clip(sy, -1.0, 1.0)))
    pitch = -np.degrees(np.arctan2(rot[2, 1], rot[2, 2]))
    roll = np.degrees(np.arctan2(rot[1, 0], rot[0, 0]))
    # camera y points down: the signs are flipped to read naturally (see module docstring)
    return float(-yaw), float(pitch), float(roll)


def head_pose(points: np.ndarray, width: int, height: int) -> HeadPose:
    """HeadPose from semantic points (S, 2) in image pixels of a width x height frame."""
    image_points = np.asarray(points, dtype=np.float64)[_IDX]
    ok, rvec, _tvec = cv2.solvePnP(
        MODEL_POINTS, image_points, camera_matrix(width, height), None, flags=cv2.SOLVEPNP_EPNP
    )
    if not ok:
        return HeadPose(float("nan"), float("nan"), float("nan"))
    ok, rvec, tvec = cv2.solvePnP(
        MODEL_POINTS,
        image_points,
        camera_matrix(width, height),
        None,
        rvec=rvec,
        tvec=_tvec,
        useExtrinsicGuess=True,
        flags=cv2.SOLVEPNP_ITERATIVE,
    )
    rot, _ = cv2.Rodrigues(rvec)
    yaw, pitch, roll = _euler(rot)
    # a fit behind the camera is a mirrored solution: flip it
    if tvec[2, 0] < 0:
        yaw, pitch = -yaw, -pitch
    return HeadPose(yaw, pitch, roll)


def project_model(yaw: float, pitch: float, roll: float, width: int, height: int, distance=600.0):
    """The six model points (6, 2) seen by the camera at a given pose (for tests): returns image
    points and the semantic indices they belong to."""
    y, p, r = np.radians([-yaw, -pitch, roll])
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rz = np.array([[np.cos(r), -np.sin(r), 0], [np.sin(r), np.cos(r), 0], [0, 0, 1]])
    rot = rz @ ry @ rx
    cam = MODEL_POINTS @ rot.T + np.array([0, 0, distance])
    k = camera_matrix(width, height)
    uv = cam @ k.T
    return uv[:, :2] / uv[:, 2:3], list(_IDX)
