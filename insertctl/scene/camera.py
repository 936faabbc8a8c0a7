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
