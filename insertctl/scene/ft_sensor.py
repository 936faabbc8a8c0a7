"""Wrist force/torque sensor.

Reading: the wrench the arm applies to the hand at the flange, in the sensor frame (the flange
frame: z along the wrist axis, pointing up, away from the object). Force in N, torque in N·m.
At rest in free space it reads +(hand + object weight) along z; a contact pushing the object
up lowers Fz by the contact force. Each sample is the mean of the physics steps since the
previous one (the sensor's anti-alias filter, which also removes single-step impulse spikes),
plus bias and Gaussian noise.
"""

from __future__ import annotations

import numpy as np

from insertctl.recipe.schema import FTSensorConfig


def to_sensor_frame(client, wrench_world_force, orn) -> list[float]:
    """Constraint forces come in the world frame, torques already in the palm frame."""
    rot = client.getMatrixFromQuaternion(orn)
    fx, fy, fz = wrench_world_force[0], wrench_world_force[1], wrench_world_force[2]
    # R^T f, with R row-major
    return [
        rot[0] * fx + rot[3] * fy + rot[6] * fz,
        rot[1] * fx + rot[4] * fy + rot[7] * fz,
        rot[2] * fx + rot[5] * fy + rot[8] * fz,
        wrench_world_force[3],
        wrench_world_force[4],
        wrench_world_force[5],
    ]


class FTSensor:
    def __init__(self, config: FTSensorConfig) -> None:
        self.config = config
        self.bias = np.array([*config.force_bias_n, *config.torque_bias_nm])
        self.noise = np.array([config.force_noise_n] * 3 + [config.torque_noise_nm] * 3)
        self._noisy = bool(self.noise.any())

    def corrupt(self, clean: list[float], rng: np.random.Generator) -> np.ndarray:
        """clean: one wrench (6,); returns the sample as the sensor reports it."""
        out = np.add(clean, self.bias)
        if self._noisy:
            out += rng.standard_normal(6) * self.noise
        return out
