"""What every glance primitive returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PHASE_TARE, PHASE_DESCENT, PHASE_PUSHDOWN, PHASE_PRESS = 0, 1, 2, 3


@dataclass
class Glance:
    samples: np.ndarray  # (N, 6) tared F/T samples, sensor frame
    phases: np.ndarray  # (N,) PHASE_* per sample
    encoded: np.ndarray  # (K, 6) K-bin encoding of the contact part
    pushdown_force_xy: np.ndarray  # (2,) f_t of eq. (1): mean planar force while pushing down
    flange_yaw: float  # rad, wrist yaw when the glance was taken
    contact: bool  # False: the object went down without meeting the surface
    duration_s: float
    # ground truth, for labels and logs (controllers do not read it)
    error: tuple[float, float, float] = (0.0, 0.0, 0.0)  # e = (x_m, y_m, theta_rad) before
    tilt: tuple[float, float] = (0.0, 0.0)  # (alpha, gamma) rad, roll and pitch before
    in_grasp: tuple[float, ...] = (0.0,) * 6  # object in the palm frame under the push-down
    # rad: the largest turn sqrt(droll^2 + dpitch^2) of the object in the grasp during the
    # exploration, from its pose under the push-down (the compliance the exploration moves)
    explore_tilt: float = 0.0
    inserted: bool = False  # after the glance


def encode_bins(samples: np.ndarray, k: int) -> np.ndarray:
    """Compliant-hand paper III-C: average K consecutive bins along the glance.

    Fewer than K samples are padded by repeating the last one, so the shape is always (K, 6).
    """
    if len(samples) == 0:
        return np.zeros((k, samples.shape[1] if samples.ndim == 2 else 6))
    if len(samples) < k:
        samples = np.concatenate([samples, np.repeat(samples[-1:], k - len(samples), axis=0)])
    return np.stack([b.mean(axis=0) for b in np.array_split(samples, k)])
