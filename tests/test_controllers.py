"""Controllers of the glance loop, unit by unit."""

from __future__ import annotations

import numpy as np
import pytest


def test_the_noisy_oracles_mean_errors_are_the_localisation_models():
    """noise_from: σ chosen so that the aim's mean planar and yaw errors are the TCN's
    held-out mean errors (Rayleigh and half-normal means)."""
    from insertctl.controller.oracle import OracleController, sigma_of
    from insertctl.controller.params import OracleParams

    model = {"test": {"pos_err_mm": 4.93, "orn_err_deg": 2.5}}
    mm, deg = sigma_of(model)
    draws = np.random.default_rng(0).standard_normal((200_000, 3)) * [mm, mm, deg]
    assert np.hypot(draws[:, 0], draws[:, 1]).mean() == pytest.approx(4.93, rel=0.01)
    assert np.abs(draws[:, 2]).mean() == pytest.approx(2.5, rel=0.01)
    oracle = OracleController(OracleParams(noise_from="tcn"), {"tcn": model})
    assert oracle.sigma == pytest.approx([mm / 1e3, mm / 1e3, np.radians(deg)])
    with pytest.raises(ValueError, match="noise_from sets the noise"):
        OracleParams(noise_from="tcn", noise_mm=1.0)
    with pytest.raises(ValueError, match="not a localisation TCN"):
        sigma_of({"test": {"train_objects": {}}})
