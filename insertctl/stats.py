"""Interval estimates for the tables."""

from __future__ import annotations

import math

Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % by default), as fractions. Unlike the
    normal approximation it stays inside [0, 1] and is not empty at 0 or n successes."""
    if trials <= 0:
        return math.nan, math.nan
    p = successes / trials
    denom = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def interval_text(successes: int, trials: int) -> str:
    """`[lo, hi]` in percent, for a table cell."""
    lo, hi = wilson(successes, trials)
    return "–" if lo != lo else f"[{100 * lo:.0f}, {100 * hi:.0f}]"


def mean_interval(values, clusters=None) -> tuple[float, float, float]:
    """Mean and its 95 % interval (nan bounds where there are too few values or clusters).

    Independent values: the normal interval, mean ± 1.96·s/√n. With `clusters` (one label per
    value, e.g. the episode a glance came from, whose glances share a grasp and are not
    independent): the cluster-robust standard error (CR1: the residuals summed per cluster,
    scaled by G/(G − 1)) and Student's t with G − 1 degrees of freedom, which a few dozen
    clusters need. An interval from G clusters is as wide as their spread says, however
    many values each holds; correlation between clusters (e.g. the episodes of one object) is
    not covered, and with under about 20 clusters CR1 is still somewhat narrow."""
    import numpy as np
    import pandas as pd

    x = np.asarray(values, dtype=float)
    n = len(x)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = float(x.mean())
    if clusters is None:
        half = Z95 * x.std(ddof=1) / math.sqrt(n) if n > 1 else math.nan
        return mean, mean - half, mean + half
    from scipy.stats import t

    if pd.isna(pd.Series(clusters)).any():
        raise ValueError("mean_interval: a cluster label is missing (NaN or None)")
    _, label = np.unique(np.asarray(clusters), return_inverse=True)
    g = int(label.max()) + 1
    if g < 2:
        return mean, math.nan, math.nan
    sums = np.bincount(label, weights=x - mean, minlength=g)
    se = math.sqrt(g / (g - 1) * float(np.sum(sums * sums))) / n
    half = float(t.ppf(0.975, g - 1)) * se
    return mean, mean - half, mean + half
