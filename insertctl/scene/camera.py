"""Frames from pybullet's CPU renderer (TinyRenderer), for GIFs and `render_mode="rgb_array"`."""

from __future__ import annotations

import numpy as np


def rgb_frame(
    client, target, distance: float = 0.25, yaw: float = 35.0, pitch: float = -25.0,
    width: int = 320, height: int = 240,
) -> np.ndarray:  # fmt: skip
    """An RGB image (height, width, 3) uint8 of the scene, looking at `target` (world, m)."""
    view = client.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=list(target), distance=distance, yaw=yaw, pitch=pitch, roll=0,
        upAxisIndex=2,
    )  # fmt: skip
    proj = client.computeProjectionMatrixFOV(
        fov=50, aspect=width / height, nearVal=0.01, farVal=2.0
    )
    _, _, rgba, _, _ = client.getCameraImage(
        width, height, view, proj, renderer=client.ER_TINY_RENDERER
    )
    return np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]


def pads_beside(frame: np.ndarray, pads) -> np.ndarray:
    """A scene frame with both pads' images (twice their stored size) stacked beside it."""
    side = np.concatenate([np.kron(im, np.ones((2, 2, 1), np.uint8)) for im in pads], axis=0)
    canvas = np.zeros((frame.shape[0], side.shape[1], 3), np.uint8)
    canvas[: min(side.shape[0], frame.shape[0])] = side[: frame.shape[0]]
    return np.concatenate([frame, canvas], axis=1)
