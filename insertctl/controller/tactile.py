"""The tactile kinds' policies: the collect stage's displaced grasps, and pose estimators."""

from __future__ import annotations

import numpy as np

from insertctl.model.pose_vit import PoseEstimator


class Displacements:
    """Collect: grasps at random SE(2) in-hand displacements, from the kind's ranges (the
    draws are the kind's, so that they do not depend on the policy)."""

    def estimate(self, images):
        raise RuntimeError("the displacements policy collects data; it does not estimate")


def displacements(params, models) -> Displacements:
    return Displacements()


def tactile_estimate(params, models):
    """Estimates (dx, dz, dθ) from the two pads' images with a trained pose_vit model."""

    return PoseEstimator(models[params.model], threads=1)


class InsertionMethod:
    """A method of the tactile paper's Table II: whether it reads the pads (`tactile`, with
    the regression model), whether it places and grasps the peg again first, and whether it
    reads the true in-hand pose instead (`reads_truth`: the oracle, not in the paper)."""

    reads_truth = False

    def __init__(
        self, method: str, estimator=None, regrasp: bool = False, read_at: str = "grasp"
    ) -> None:
        self.method, self.estimator, self.regrasp = method, estimator, regrasp
        self.tactile = estimator is not None
        self.read_at = read_at  # grasp: once; hover: again just before the descent

    def estimate(self, images):
        return self.estimator.estimate(images)

    def read(self, true, images, rng: np.random.Generator) -> np.ndarray:
        """The method's estimate of the in-hand pose (dx, dz mm, dθ deg): from the truth
        `true` for the oracle, from the pads' images for a tactile method (`images()` gives
        them, (1, 2, h, w, 3) uint8: drawn only where read), centred for Vis."""
        if self.reads_truth:
            return self.from_truth(true, rng)
        if self.tactile:
            return self.estimate(images())[0]
        return np.zeros(3)


class PoseOracle(InsertionMethod):
    """Vis + Tac with the true in-hand pose (dx, dz mm, dθ deg) as its estimate, off by the
    recipe's Gaussian noise: with none, its completion is the ceiling that grasp, motion and
    contact allow; with a tactile model's error, it stands beside Vis + Tac."""

    reads_truth = True

    def __init__(self, params) -> None:
        super().__init__("oracle", read_at=params.read_at)
        self.sigma = np.array([params.noise_mm, params.noise_mm, params.noise_deg])

    def from_truth(self, true, rng: np.random.Generator) -> np.ndarray:
        """The estimate: the truth, plus noise only where the recipe asks for it (no draw
        otherwise, so a noiseless oracle leaves the trial's noise stream as Vis's)."""
        true = np.asarray(true, dtype=float)
        return true + rng.standard_normal(3) * self.sigma if self.sigma.any() else true


def pose_oracle(params, models) -> PoseOracle:
    return PoseOracle(params)


def vis(params, models) -> InsertionMethod:
    return InsertionMethod("vis")


def vis_tac(params, models) -> InsertionMethod:
    return InsertionMethod("vis_tac", tactile_estimate(params, models), read_at=params.read_at)


def regrasp(params, models) -> InsertionMethod:
    return InsertionMethod(
        "regrasp", tactile_estimate(params, models), regrasp=True, read_at=params.read_at
    )
