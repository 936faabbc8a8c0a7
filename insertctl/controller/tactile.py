"""The tactile kinds' policies: the collect stage's displaced grasps, and pose estimators."""

from __future__ import annotations


class Displacements:
    """Collect: grasps at random SE(2) in-hand displacements, from the kind's ranges (the
    draws are the kind's, so that they do not depend on the policy)."""

    def estimate(self, images):
        raise RuntimeError("the displacements policy collects data; it does not estimate")


def displacements(params, models) -> Displacements:
    return Displacements()


def tactile_estimate(params, models):
    """Estimates (dx, dz, dθ) from the two pads' images with a trained pose_vit model."""
    from insertctl.model.pose_vit import PoseEstimator

    return PoseEstimator(models[params.model], threads=1)
