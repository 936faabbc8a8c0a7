"""Paper equations on hand-computed cases, and the glance encoding."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from insertctl.controller.base import clip_planar
from insertctl.controller.dfc import direct_force_control
from insertctl.glance.base import encode_bins
from insertctl.model.dfc_gain import fit_dfc_gain
from insertctl.model.params import DFCGainParams


def test_direct_force_control_eq1():
    # pi_f = -K_p R_z f: f = (2, 0) N rotated by 90 deg -> (0, 2); K_p = diag(0.001, 0.003) m/N
    a = direct_force_control(np.array([2.0, 0.0]), np.array([0.001, 0.003]), math.pi / 2)
    assert a == pytest.approx([0.0, -0.006], abs=1e-12)
    assert direct_force_control(
        np.array([1.0, -2.0]), np.array([0.002, 0.002]), 0.0
    ) == pytest.approx([-0.002, 0.004])


def test_clip_planar_keeps_direction():
    a = clip_planar(np.array([0.03, 0.04, 0.1]), 0.01)
    assert a == pytest.approx([0.006, 0.008, 0.1])


def test_k_bin_encoding_averages_consecutive_bins():
    samples = np.arange(12, dtype=float).reshape(6, 2).repeat(3, axis=1)  # 6 x 6
    enc = encode_bins(samples, 3)
    assert enc.shape == (3, 6)
    assert enc[:, 0] == pytest.approx([1.0, 5.0, 9.0])
    assert encode_bins(samples[:2], 4).shape == (4, 6)


def test_dfc_gain_recovers_a_known_gain():
    rng = np.random.default_rng(0)
    n = 200
    f = rng.normal(size=(n, 2))
    yaw = rng.uniform(-0.3, 0.3, n)
    c, s = np.cos(yaw), np.sin(yaw)
    rf = np.stack([c * f[:, 0] - s * f[:, 1], s * f[:, 0] + c * f[:, 1]], axis=1)
    e = rf * np.array([2.0, 3.0]) + rng.normal(scale=0.01, size=(n, 2))
    frame = pd.DataFrame(
        {
            "contact": True,
            "inserted": False,
            "flange_yaw_rad": yaw,
            "f_x_n": f[:, 0],
            "f_y_n": f[:, 1],
            "err_x_mm": e[:, 0],
            "err_y_mm": e[:, 1],
        }
    )
    model = fit_dfc_gain(frame, DFCGainParams())
    assert model["kp_mm_per_n"] == pytest.approx([2.0, 3.0], rel=0.01)
    assert model["clipped"] == [False, False]
    flipped = frame.assign(err_x_mm=-frame["err_x_mm"])
    assert fit_dfc_gain(flipped, DFCGainParams())["clipped"] == [True, False]


def test_dfc_gain_is_fitted_on_the_training_split_only():
    """The held-out episodes are the ones the tables score: their glances cannot move K_p."""
    rng = np.random.default_rng(1)
    n = 100
    f = rng.normal(size=(n, 2))
    train = pd.DataFrame(
        {
            "split": "train",
            "contact": True,
            "inserted": False,
            "flange_yaw_rad": 0.0,
            "f_x_n": f[:, 0],
            "f_y_n": f[:, 1],
            "err_x_mm": 2.0 * f[:, 0],
            "err_y_mm": 3.0 * f[:, 1],
        }
    )
    held_out = train.assign(split="test", err_x_mm=-5.0 * f[:, 0], err_y_mm=9.0 * f[:, 1])
    both = fit_dfc_gain(pd.concat([train, held_out], ignore_index=True), DFCGainParams())
    assert both["kp_mm_per_n"] == pytest.approx([2.0, 3.0])
    assert both["n_glances"] == n
    with pytest.raises(ValueError, match="training split"):
        fit_dfc_gain(held_out, DFCGainParams())
