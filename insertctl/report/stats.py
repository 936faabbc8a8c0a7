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
