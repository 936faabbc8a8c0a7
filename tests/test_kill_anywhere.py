"""Kill anywhere: SIGKILL the whole process group of a run at 20 random points spread over
collect, train and eval; `run --resume` must then give the uninterrupted run's tables byte
for byte."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

import pytest

from tests.conftest import ROOT, cli_command

SIZE = ("--set", "collect.episodes_per_object=4", "--set", "eval.episodes_per_object=3")
KILLS = 20


def _command(recipe: Path, out: Path, *extra: str) -> list[str]:
    return cli_command(
        "run", str(recipe), "--out", str(out), "--quiet", "--workers", "2", *SIZE, *extra
    )


def _tables(out: Path) -> dict[str, bytes]:
    """The tables' bytes, and every episode and glance row of both stages as data (a table of
    aggregates alone could hide a duplicated or missing row)."""
    import pandas as pd

    tables = out / "tiny" / "tables"
    found = {p.name: p.read_bytes() for p in sorted(tables.iterdir())}
    for stage in ("collect", "eval"):
        for name in ("episodes", "glances"):
            frame = pd.read_parquet(out / "tiny" / "data" / stage / f"{name}.parquet")
            found[f"{stage}/{name}"] = frame.to_json(orient="split", double_precision=15).encode()
    return found


def _landed(root: Path) -> str:
    """The stage a kill interrupted, from what the run folder holds."""
    if not (root / "data" / "collect" / "episodes.parquet").exists():
        return "collect"
    if not (root / "models" / "dfc_gain.json").exists():
        return "train"
    if not (root / "data" / "eval" / "episodes.parquet").exists():
        return "eval"
    return "report"


def _trigger(root: Path, stage: str, rng: random.Random) -> tuple[Path, float]:
    """What to wait for before the kill, and the random delay after it: a random number of
    finished episodes into collect or eval, or the end of collect for train (which lasts
    tens of milliseconds)."""
    if stage == "train":
        return root / "data" / "collect" / "episodes.parquet", rng.uniform(0.0, 0.06)
    n = rng.randrange(0, 8 if stage == "collect" else 12)
    return root / "data" / stage / "shards" / f"{n:06d}.episode.json", rng.uniform(0.0, 0.1)


@pytest.mark.slow
def test_resume_after_sigkill_anywhere_gives_the_uninterrupted_tables(tiny_recipe, tmp_path):
    subprocess.run(_command(tiny_recipe, tmp_path / "whole"), cwd=ROOT, check=True, timeout=300)
    whole = _tables(tmp_path / "whole")
    rng = random.Random(20)
    plan = ["collect"] * 7 + ["train"] * 6 + ["eval"] * 7
    landed = Counter()
    for i, stage in enumerate(plan):
        out = tmp_path / f"kill{i}"
        root = out / "tiny"
        proc = subprocess.Popen(
            _command(tiny_recipe, out), cwd=ROOT, start_new_session=True,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        trigger, delay = _trigger(root, stage, rng)
        deadline = time.time() + 120
        while not trigger.exists() and proc.poll() is None and time.time() < deadline:
            time.sleep(0.002)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        landed[_landed(root)] += 1
        resumed = subprocess.run(
            _command(tiny_recipe, out, "--resume"),
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert resumed.returncode == 0, (i, stage, resumed.stderr)
        assert _tables(out) == whole, f"kill {i} ({stage}) changed the tables"
        assert not list(out.rglob(".tmp-*")) and not (out / ".tiny.lock").exists()
    print(f"kills landed in: {dict(landed)}")
    assert sum(landed.values()) == KILLS
    assert landed["collect"] >= 3 and landed["eval"] >= 3 and landed["train"] >= 1, landed
