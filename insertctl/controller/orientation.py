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

from insertctl.model.gmm import ConditionalGMM, omega_stats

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
    """ω̂ from φ, drawing on what was learned from the demonstrations: the covariance and the
    per-component range of the centred ω (B, C) and the GMM's conditional (D, E)."""

    reads_truth = False  # whether it needs the peg's true axis error (the episode reads it then)

    def __init__(
        self, name: str, cov: np.ndarray, low: np.ndarray, high: np.ndarray, cond=None
    ) -> None:
        if name not in SCHEMES:
            raise ValueError(f"unknown scheme {name!r}; valid: {', '.join(SCHEMES)}")
        if name in ("D", "E") and cond is None:
            raise ValueError(f"scheme {name} needs the GMM")
        self.name = name
        self.cov_chol = np.linalg.cholesky(np.asarray(cov, dtype=float) + 1e-12 * np.eye(3))
        self.low, self.high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
        self.cond = cond

    @classmethod
    def fit(cls, name: str, wrench: np.ndarray, omega: np.ndarray, gmm=None) -> Scheme:
        """From demonstration data: wrench (n, 6), omega (n, 3), a fitted sklearn GMM."""
        stats = omega_stats(omega)
        cond = ConditionalGMM.from_sklearn(gmm, in_dims=6) if gmm is not None else None
        return cls(name, stats["omega_cov"], stats["omega_low"], stats["omega_high"], cond)

    @classmethod
    def from_model(cls, name: str, model: dict | None) -> Scheme:
        """From the train stage's `gmm` model (`insertctl.model.gmm.fit_gmm`); A needs none."""
        if model is None:
            zero = np.zeros(3)
            return cls(name, np.eye(3), zero, zero)
        cond = ConditionalGMM(model["weights"], model["means"], model["covariances"], in_dims=6)
        return cls(name, model["omega_cov"], model["omega_low"], model["omega_high"], cond)

    def __call__(
        self, phi: np.ndarray, rng: np.random.Generator, axis_error: np.ndarray | None = None
    ) -> np.ndarray:
        """ω̂ from the sensed wrench (`axis_error`, the true state, is the oracle's alone)."""
        if self.name == "A":
            return np.zeros(3)
        if self.name == "B":
            return self.cov_chol @ rng.standard_normal(3)
        if self.name == "C":
            return rng.uniform(self.low, self.high)
        if self.name == "D":
            return self.cond.sample(phi, rng)
        return self.cond.gmr(phi)


def _registered(letter: str):
    """The controller factory of scheme `letter` (`insertctl.parts.CONTROLLERS`)."""

    def make(params, models: dict) -> Scheme:
        model = getattr(params, "model", None)
        return Scheme.from_model(letter, models[model] if model else None)

    make.__name__ = f"scheme_{letter.lower()}"
    return make


no_correction, gaussian, uniform, gmm_sample, gmr = (_registered(x) for x in SCHEMES)


class AxisOracle:
    """Not in the paper, a ceiling: ω̂ = k · e, with e the rotation vector that turns the
    peg's true axis onto the hole's (what the simulation knows and no sensor gives). Its
    success is what the impedance-controlled arm and the contact allow once the orientation
    is corrected perfectly; schemes A–E fall short of it by what the wrench map loses."""

    reads_truth = True

    def __init__(self, gain_per_s: float) -> None:
        self.gain = gain_per_s

    def __call__(
        self, phi: np.ndarray, rng: np.random.Generator, axis_error: np.ndarray | None = None
    ) -> np.ndarray:
        return self.gain * axis_error


def axis_oracle(params, models: dict) -> AxisOracle:
    return AxisOracle(params.gain_per_s)


def teacher(params, models: dict):
    """The collect policy of the collaborative kind: its parameters drive the simulated
    teacher (`insertctl.episodes.collaborative.Teacher`)."""
    return params
