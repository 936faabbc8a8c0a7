"""What the portable kernels cost: the recipes' torch fits and numpy's float64 loops under
INSERTCTL_KERNELS=native (the default) and =portable, in one run.

Each mode runs in its own process (the switches act before numpy and torch load), on the same
work: `steps` Adam steps of the localisation TCN of the compliant-hand tables (Table II's
size: 128 channels, 3 blocks, 20 bins of the 6-axis wrench, batches of 64), of the tactile
tables' ViT (regression head, both pads' 60 × 80 images, batches of 64) and of the TD3 critic
(batches of 256, five times the steps); and numpy's exp, log1p, arccos, sin and arctan2 on a million float64
values; and the collaborative kind's control periods (Table I's trials 0 and 1 after their
searches, 15 × `steps` periods each: the impedance law, the wrench, pybullet's steps). The
torch data are random and seeded, the weights after the last step hashed (the peg's end state
for the control periods), on the threads the train stage gives a fit (2). Interleaved rounds,
the fastest kept per mode.

Per workload: `native_s`, `portable_s`, `cost` (portable / native: above 1 the portable
kernels are slower) and `same_bits` (whether the two modes give the same bytes on this CPU:
where they do, the committed tables, made in the native mode, come out of the portable mode
unchanged on machines like this one; where they do not, a portable run differs from them in
the last bits, and through training and contact by more).

    python -m insertctl.bench.kernels [--rounds 3] [--steps 40]
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
from typing import Any

from insertctl.bench.harness import bench_main

WORKLOADS = ("tcn", "vit", "critic", "numpy", "impedance")


def _digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def _fit(torch, net, x, y, steps: int) -> tuple[float, str]:
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    t0 = time.perf_counter()
    for _ in range(steps):
        loss = torch.nn.functional.mse_loss(net(x), y)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    seconds = time.perf_counter() - t0
    return seconds, _digest(p.detach().numpy() for p in net.parameters())


def child(steps: int) -> dict[str, Any]:
    """One mode's measurements, in this process (its switches set at its start)."""
    import numpy as np
    import torch

    from insertctl.model.params import TRAIN_THREADS
    from insertctl.model.pose_vit import build_network
    from insertctl.model.tcn import build_tcn
    from insertctl.model.td3 import build_critic
    from insertctl.rundir import kernels

    torch.set_num_threads(TRAIN_THREADS)
    out: dict[str, Any] = {}
    gen = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    tcn = build_tcn({"task": "localisation", "inputs": 6, "outputs": 3, "bins": 20,
                     "channels": 128, "blocks": 3, "kernel_size": 3, "dropout": 0.1})  # fmt: skip
    out["tcn"] = _fit(torch, tcn, torch.randn(64, 20, 6, generator=gen), torch.rand(64, 3, generator=gen) - 0.5, steps)  # fmt: skip
    torch.manual_seed(0)
    arch = {"head": "regression", "patch_px": 10, "dim": 64, "depth": 4, "heads": 4,
            "mlp_ratio": 2, "embedding_dim": 16}  # fmt: skip
    vit = build_network(arch, 60, 80)
    out["vit"] = _fit(torch, vit, torch.randn(64, 6, 60, 80, generator=gen), torch.randn(64, 3, generator=gen), steps)  # fmt: skip
    torch.manual_seed(0)
    critic = build_critic((128, 128, 64))  # error and action in, Q out
    out["critic"] = _fit(torch, critic, torch.randn(256, 6, generator=gen), torch.randn(256, 1, generator=gen), 5 * steps)  # fmt: skip
    x = np.random.default_rng(0).normal(size=1_000_000) * 3
    t0 = time.perf_counter()
    ys = [
        np.exp(x / 4),
        np.log1p(np.abs(x)),
        np.arccos(np.tanh(x)),
        np.sin(x),
        np.arctan2(x, 1 + x),
    ]
    out["numpy"] = (time.perf_counter() - t0, _digest(ys))
    out["impedance"] = _impedance(steps)
    out["kernels"] = kernels()
    return out


def _impedance(steps: int) -> tuple[float, str]:
    """The collaborative kind's control periods (the impedance law at every physics step, the
    wrench read, the verdict), trials 0 and 1 of Table I after their searches: the simulation's
    own numpy work, with pybullet's."""
    import numpy as np

    from insertctl.bench.envs import RECIPE, TRIALS
    from insertctl.envs.impedance_insertion import ImpedanceInsertionEnv
    from insertctl.episodes.collaborative import control_step, verdict

    n = 15 * steps  # 600 periods at the default 40 steps: 6 s of a trial
    env = ImpedanceInsertionEnv(recipe=RECIPE, overrides=[f"kind.params.trial_s={n / 100 + 1:g}", "kind.params.collapse_deg=90"])  # fmt: skip
    wall, ends = 0.0, []
    try:
        for trial in TRIALS:
            env.reset(options={"trial": trial})
            scene, orn, omega = env.scene, env.orn, np.zeros(3)
            t0 = time.perf_counter()
            for _ in range(n):
                scene.wrench()
                orn, _ = control_step(scene, orn, omega, env.ref_xy, env.p, env.rates)
                if verdict(scene, env.p):
                    break
            wall += time.perf_counter() - t0
            ends.append(np.asarray([*scene.tip(), *orn], dtype=np.float64))
    finally:
        env.close()
    return wall, _digest(ends)


def _run(mode: str, steps: int) -> dict[str, Any]:
    env = {k: v for k, v in os.environ.items() if k not in _SWITCHES}
    env["INSERTCTL_KERNELS"] = mode
    code = (
        "import json, insertctl; from insertctl.bench.kernels import child; "
        f"print(json.dumps(child({steps})))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def _switches() -> tuple[str, ...]:
    from insertctl import PORTABLE

    return tuple(PORTABLE)


_SWITCHES = _switches()


def measure(args) -> dict[str, Any]:
    best: dict[str, dict[str, Any]] = {}
    for _ in range(args.rounds):
        for mode in ("native", "portable"):
            got = _run(mode, args.steps)
            keep = best.setdefault(mode, got)
            for w in WORKLOADS:
                if got[w][1] != keep[w][1]:
                    raise RuntimeError(f"{mode} {w}: two rounds gave other bytes")
                if got[w][0] < keep[w][0]:
                    keep[w] = got[w]
    flags = open("/proc/cpuinfo").read().split() if os.path.exists("/proc/cpuinfo") else []
    res: dict[str, Any] = {
        "rounds": args.rounds,
        "steps": args.steps,
        "cpu_avx512f": "avx512f" in flags,
        "kernels": {m: best[m]["kernels"] for m in best},
    }
    for w in WORKLOADS:
        n, p = best["native"][w], best["portable"][w]
        res[w] = {
            "native_s": round(n[0], 4),
            "portable_s": round(p[0], 4),
            "cost": round(p[0] / n[0], 3),
            "same_bits": n[1] == p[1],
        }
    return res


def summary(res: dict[str, Any]):
    yield f"CPU with AVX-512: {res['cpu_avx512f']}"
    for w in WORKLOADS:
        r = res[w]
        yield (
            f"{w}: native {r['native_s']:.3f} s, portable {r['portable_s']:.3f} s "
            f"(cost {r['cost']:.2f}×), same bits: {r['same_bits']}"
        )


def options(ap) -> None:
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=40)


main = bench_main(
    "insertctl.bench.kernels", __doc__, options, measure, summary, at_least_one=("rounds", "steps")
)

if __name__ == "__main__":
    raise SystemExit(main())
