"""python -m insertctl.bench [--only glance_loop|scale|collaborative|tactile|glances|hold|tilt|rl|capture|carry|envs|preparation|kernels]: every bench, in one run."""

from __future__ import annotations

import argparse
from pathlib import Path

from insertctl.bench import (
    capture,
    carry,
    collaborative,
    envs,
    glance_loop,
    glances,
    hold,
    kernels,
    preparation,
    rl,
    scale,
    tactile,
    tilt,
)

BENCHES = {
    "glance_loop": glance_loop.main,
    "scale": scale.main,
    "collaborative": collaborative.main,
    "tactile": tactile.main,
    "glances": glances.main,
    "hold": hold.main,
    "tilt": tilt.main,
    "rl": rl.main,
    "capture": capture.main,
    "carry": carry.main,
    "envs": envs.main,
    "preparation": preparation.main,
    "kernels": kernels.main,
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m insertctl.bench", description=__doc__)
    ap.add_argument("--out-dir", type=Path, default=Path("results/bench"))
    ap.add_argument("--only", choices=sorted(BENCHES), action="append")
    args = ap.parse_args(argv)
    worst = 0
    for name in args.only or list(BENCHES):
        worst = max(worst, BENCHES[name](["--out", str(args.out_dir / f"{name}.json")]))
    return worst


if __name__ == "__main__":
    raise SystemExit(main())
