"""What 2 processes can give on this machine: pure-Python work on 1 and on 2 processes.

These vCPUs do not scale like real cores, so a parallel speed-up means something only beside
this figure, measured in the same run."""

from __future__ import annotations

import statistics
import time


def spin(n: int) -> int:
    """Pure-Python CPU work: the calibration load."""
    acc = 0
    for i in range(n):
        acc = (acc + i * i) % 1000003
    return acc


def calibration_speedup(n: int = 4_000_000, rounds: int = 3) -> float:
    """Throughput of 2 processes over 1 on pure Python (median of interleaved rounds)."""
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    ratios = []
    with ctx.Pool(2) as pool:
        pool.map(spin, [1000, 1000])  # start both processes before timing
        for _ in range(rounds):
            t = time.perf_counter()
            pool.map(spin, [n])
            one = time.perf_counter() - t
            t = time.perf_counter()
            pool.map(spin, [n, n], chunksize=1)
            two = time.perf_counter() - t
            ratios.append(2 * one / two)
    return statistics.median(ratios)
