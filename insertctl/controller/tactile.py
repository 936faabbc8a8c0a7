"""The tactile kinds' policies: the collect stage's displaced grasps, and pose estimators."""

from __future__ import annotations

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
    the regression model) and whether it places and grasps the peg again first."""

    def __init__(self, method: str, estimator=None, regrasp: bool = False) -> None:
        self.method, self.estimator, self.regrasp = method, estimator, regrasp
        self.tactile = estimator is not None

    def estimate(self, images):
        return self.estimator.estimate(images)


def vis(params, models) -> InsertionMethod:
    return InsertionMethod("vis")


def vis_tac(params, models) -> InsertionMethod:
    return InsertionMethod("vis_tac", tactile_estimate(params, models))


def regrasp(params, models) -> InsertionMethod:
    return InsertionMethod("regrasp", tactile_estimate(params, models), regrasp=True)
