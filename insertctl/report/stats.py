"""Interval estimates for the tables."""

from __future__ import annotations

import math


def wilson(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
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


def mean_interval(
    values, clusters=None, z: float = 1.959963984540054
) -> tuple[float, float, float]:
    """Mean and its 95 % interval (nan where there are too few values).

    Independent values: the normal interval, mean ± z·s/√n. With `clusters` (one label per
    value, e.g. the episode a glance came from, whose glances share a grasp and are not
    independent): the cluster-robust standard error (CR1: the residuals summed per cluster,
    scaled by G/(G − 1)) and Student's t with G − 1 degrees of freedom, which a few dozen
    clusters need. An interval from G clusters is as wide as their spread says, however
    many values each holds."""
    import numpy as np

    x = np.asarray(values, dtype=float)
    n = len(x)
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = float(x.mean())
    if clusters is None:
        half = z * x.std(ddof=1) / math.sqrt(n) if n > 1 else math.nan
        return mean, mean - half, mean + half
    from scipy.stats import t

    _, label = np.unique(np.asarray(clusters), return_inverse=True)
    g = int(label.max()) + 1
    if g < 2:
        return mean, math.nan, math.nan
    sums = np.bincount(label, weights=x - mean, minlength=g)
    se = math.sqrt(g / (g - 1) * float(np.sum(sums * sums))) / n
    half = float(t.ppf(0.975, g - 1)) * se
    return mean, mean - half, mean + half
