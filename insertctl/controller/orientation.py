"""Orientation adaptation of the collaborative paper (Sec. V-C): during insertion the reference
position stays put and the reference orientation turns with an angular velocity ω̂ chosen
every control step (100 Hz) from the sensed wrench φ by one of five schemes:

    A  ω̂ = 0                              no correction
    B  ω̂ ~ N(0, Σ_ω)                       Σ_ω the demonstrations' empirical covariance
    C  ω̂ ~ U(a, b) per component           a, b the min and max of the centred ω
    D  ω̂ ~ p(ω | φ)                        a sample from the GMM's conditional, eq. (4)
    E  ω̂ = E{p(ω | φ)}                     GMR

The reference integrates ω̂ over the step through its angle-axis (Fig. 5):
R_r ← exp([ω̂ Δt]×) R_r, ω̂ in the base (hole) frame.

Frames: φ = (force, torque) and ω are both in the base frame, whose z axis is the hole's.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.model.gmm import ConditionalGMM

SCHEMES = ("A", "B", "C", "D", "E")


def rotate_by(orn, omega: np.ndarray, dt: float, client) -> tuple:
    """The quaternion orn turned by the rotation vector ω·dt (base frame)."""
    vec = np.asarray(omega, dtype=float) * dt
    angle = float(np.linalg.norm(vec))
    if angle < 1e-15:
        return tuple(orn)
    axis = vec / angle
    s = math.sin(angle / 2)
    turn = (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))
    return client.multiplyTransforms([0, 0, 0], turn, [0, 0, 0], orn)[1]


class Scheme:
    """ω̂ from φ. Fitted from demonstration data: wrench (n, 6) and omega (n, 3)."""

    def __init__(self, name: str, wrench: np.ndarray, omega: np.ndarray, gmm=None) -> None:
        if name not in SCHEMES:
            raise ValueError(f"unknown scheme {name!r}; valid: {', '.join(SCHEMES)}")
        self.name = name
        omega = np.asarray(omega, dtype=float)
        self.cov_chol = np.linalg.cholesky(np.cov(omega.T) + 1e-12 * np.eye(3))
        centred = omega - omega.mean(axis=0)
        self.low, self.high = centred.min(axis=0), centred.max(axis=0)
        self.cond = ConditionalGMM.from_sklearn(gmm, in_dims=6) if gmm is not None else None
        if name in ("D", "E") and self.cond is None:
            raise ValueError(f"scheme {name} needs the GMM")

    def __call__(self, phi: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.name == "A":
            return np.zeros(3)
        if self.name == "B":
            return self.cov_chol @ rng.standard_normal(3)
        if self.name == "C":
            return rng.uniform(self.low, self.high)
        if self.name == "D":
            return self.cond.sample(phi, rng)
        return self.cond.gmr(phi)
