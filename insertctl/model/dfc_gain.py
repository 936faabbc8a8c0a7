"""Fit the diagonal gain K_p of eq. (1) from collected glances.

Eq. (1) is meant to send the object to the hole: a = -e, so K_p is the least-squares fit of
e_xy = K_p (R_z f_t) per axis, over the training split's glances that touched the surface
(the held-out split's episodes are the ones the tables score, so they stay out of the fit, as
they stay out of the TCN's). A negative fit (force carrying no usable direction) is clipped to
`min_kp_mm_per_n` and flagged.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from insertctl.model.params import DFCGainParams


def fit_dfc_gain(glances: pd.DataFrame, params: DFCGainParams) -> dict:
    keep = glances["contact"] & ~glances["inserted"]
    if "split" in glances:
        keep &= glances["split"] == "train"
    g = glances[keep]
    if len(g) < 2:
        raise ValueError(
            "dfc_gain: fewer than 2 contact glances in the training split; raise "
            "collect.episodes_per_object"
        )
    c, s = np.cos(g["flange_yaw_rad"].to_numpy()), np.sin(g["flange_yaw_rad"].to_numpy())
    fx, fy = g["f_x_n"].to_numpy(), g["f_y_n"].to_numpy()
    rf = np.stack([c * fx - s * fy, s * fx + c * fy], axis=1)
    e = g[["err_x_mm", "err_y_mm"]].to_numpy()
    kp, r2, clipped = [], [], []
    for axis in range(2):
        denom = float(rf[:, axis] @ rf[:, axis])
        k = float(rf[:, axis] @ e[:, axis]) / denom if denom > 0 else 0.0
        resid = e[:, axis] - k * rf[:, axis]
        ss = float(((e[:, axis] - e[:, axis].mean()) ** 2).sum())
        r2.append(1.0 - float(resid @ resid) / ss if ss > 0 else math.nan)
        clipped.append(k < params.min_kp_mm_per_n)
        kp.append(max(k, params.min_kp_mm_per_n))
    corr = [float(np.corrcoef(rf[:, a], e[:, a])[0, 1]) for a in range(2)]
    return {
        "kp_mm_per_n": kp,
        "r2": r2,
        "corr_force_error": corr,
        "clipped": clipped,
        "n_glances": int(len(g)),
    }
