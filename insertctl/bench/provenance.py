"""Where a bench file's figures came from: the command, the code, the versions, the machine and
the wall time.

Machines differ by factors of two and more (and one machine from day to day), so a bench
figure means something only beside a measure of the machine it ran on, taken in the same run.
`machine` gives two fixed loads, timed just before the file is written: Bullet stepping a
fixed world (what every episode of insertctl spends its time on) and pure Python (the
calibration's spin, what the code around the steps costs). Two files whose references agree
ran on machines of the same speed; where they differ, their ratio says roughly by how much.
"""

from __future__ import annotations

import os
import platform
import shlex
import sys
import time

from insertctl.bench.calibration import spin
from insertctl.recipe.schema import PhysicsConfig
from insertctl.rundir import git_commit, versions
from insertctl.scene.client import BulletClient
from insertctl.scene.scene import configure_physics

REFERENCE_STEPS = 2000
REFERENCE_SPIN = 1_000_000
REFERENCE_ROUNDS = 5


def _best_rate(run, n: int, rounds: int) -> float:
    best = float("inf")
    for _ in range(rounds):
        t = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t)
    return n / best


def reference_bullet_steps_per_s(steps: int = REFERENCE_STEPS, rounds: int = REFERENCE_ROUNDS):
    """Steps per second of a fixed world: four 4 cm boxes resting on a plane, with the physics
    of a recipe that sets none (1/240 s, 50 iterations of Bullet's sequential-impulse solver,
    its 20 mm contact threshold: set here, since an earlier recipe in this process may have
    changed that process-wide value), DIRECT, best of `rounds`."""

    physics = PhysicsConfig()
    with BulletClient() as c:
        configure_physics(c, physics, physics.timestep_s)
        plane = c.createCollisionShape(c.GEOM_PLANE)
        c.createMultiBody(0, plane)
        box = c.createCollisionShape(c.GEOM_BOX, halfExtents=[0.02, 0.02, 0.02])
        for i in range(4):
            c.createMultiBody(0.1, box, basePosition=[0.06 * i, 0, 0.02])
        step = c.stepSimulation
        for _ in range(240):  # settle: the timed steps are resting contact
            step()

        def run():
            for _ in range(steps):
                step()

        return round(_best_rate(run, steps, rounds))


def reference_python_loops_per_s(n: int = REFERENCE_SPIN, rounds: int = REFERENCE_ROUNDS) -> float:
    """Iterations per second of the calibration's pure-Python loop, best of `rounds`."""

    return round(_best_rate(lambda: spin(n), n, rounds))


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict:
    """The machine this process runs on, with its reference speeds measured now."""
    return {
        "cpu_count": os.cpu_count(),
        "cpu_model": _cpu_model(),
        "reference_bullet_steps_per_s": reference_bullet_steps_per_s(),
        "reference_python_loops_per_s": reference_python_loops_per_s(),
    }


def stamp(res: dict, t0: float, argv: list[str] | None, module: str) -> dict:
    """`res` with the command that made it, the code commit, the package versions (a run
    manifest's), the machine and the wall time since `t0` (perf_counter), as every bench
    file carries them."""

    args = sys.argv[1:] if argv is None else argv
    res["command"] = shlex.join(["python", "-m", module, *args])
    res["code"] = git_commit()
    res["versions"] = versions()
    res["bench_wall_s"] = round(time.perf_counter() - t0, 1)
    res["machine"] = machine()
    return res
