"""Cameras as plain matrices (OpenGL conventions): view, projection, viewport; pixel rays."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """(4, 4) view matrix looking from ``eye`` at ``target``."""
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """(4, 4) OpenGL perspective projection."""
    f = 1.0 / np.tan(np.radians(fov_y_deg) / 2)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass(frozen=True, eq=False)
class Camera:
    """A camera: ``view`` and ``proj`` (4, 4) and a viewport of ``width`` × ``height`` pixels.
    Pixels have their origin at the top-left, y down (like pygame)."""

    view: np.ndarray
    proj: np.ndarray
    width: int
    height: int

    @property
    def eye(self) -> np.ndarray:
        inv = np.linalg.inv(self.view)
        return inv[:3, 3]

    @property
    def forward(self) -> np.ndarray:
        return -self.view[2, :3]

    def project(self, points) -> np.ndarray:
        """Model points (n, 3) → pixel coordinates (n, 2) and depth in NDC as (n, 3)."""
        p = np.asarray(points, np.float64)
        h = np.column_stack([p, np.ones(len(p))]) @ (self.proj @ self.view).T
        ndc = h[:, :3] / h[:, 3:4]
        x = (ndc[:, 0] + 1) / 2 * self.width
        y = (1 - ndc[:, 1]) / 2 * self.height
        return np.column_stack([x, y, ndc[:, 2]])

    def rays(self, pixels) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (n, 2) → ray origins (n, 3) on the near plane and unit directions."""
        px = np.atleast_2d(np.asarray(pixels, np.float64))
        ndc_x = px[:, 0] / self.width * 2 - 1
        ndc_y = 1 - px[:, 1] / self.height * 2
        inv = np.linalg.inv(self.proj @ self.view)
        near = np.column_stack([ndc_x, ndc_y, -np.ones(len(px)), np.ones(len(px))]) @ inv.T
        far = np.column_stack([ndc_x, ndc_y, np.ones(len(px)), np.ones(len(px))]) @ inv.T
        near = near[:, :3] / near[:, 3:4]
        far = far[:, :3] / far[:, 3:4]
        d = far - near
        return near, d / np.linalg.norm(d, axis=1, keepdims=True)

    def resized(self, width: int, height: int) -> Camera:
        aspect_old = self.width / self.height
        proj = self.proj.copy()
        proj[0, 0] *= aspect_old / (width / height)
        return Camera(self.view, proj, width, height)


def orbit(
    target,
    distance: float,
    yaw_deg: float = 0.0,
    pitch_deg: float = 0.0,
    width: int = 512,
    height: int = 512,
    fov_y_deg: float = 30.0,
) -> Camera:
    """A camera on a sphere around ``target``: yaw turns around +y (0 = in front, on +z),
    pitch lifts the eye."""
    target = np.asarray(target, np.float64)
    yaw, pitch = np.radians(yaw_deg), np.radians(pitch_deg)
    offset = distance * np.array(
        [np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)]
    )
    near = max(distance * 0.05, 1e-3)
    return Camera(
        look_at(target + offset, target),
        perspective(fov_y_deg, width / height, near, distance * 10),
        width,
        height,
    )


def framing(bounds: np.ndarray, fov_y_deg: float = 30.0, margin: float = 1.15):
    """(target, distance) that fits a (2, 3) bounding box in view."""
    bounds = np.asarray(bounds, np.float64)
    centre = bounds.mean(axis=0)
    radius = np.linalg.norm(bounds[1] - bounds[0]) / 2
    distance = radius * margin / np.sin(np.radians(fov_y_deg) / 2)
    return centre, distance


def front(bounds, width=512, height=512) -> Camera:
    """The front view, the one the 2D sketch mapping assumes (looking down −z)."""
    target, distance = framing(bounds)
    return orbit(target, distance, 0.0, 0.0, width, height)


def three_quarter(bounds, width=512, height=512) -> Camera:
    target, distance = framing(bounds)
    return orbit(target, distance, 35.0, 8.0, width, height)
