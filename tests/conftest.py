from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parents[1]

TINY = {
    "name": "tiny",
    "seed": 7,
    "scene": {"objects": ["cuboid", "cylinder"]},
    "episode": {"max_glances": 3},
    "glance": {
        "name": "vertical_press",
        "params": {"pushdown_hold_s": 0.1, "press_duration_s": 0.3, "n_bins": 4},
    },
    "controller": {"name": "dfc", "params": {"kp_source": "trained"}},
    "collect": {"episodes_per_object": 2, "policy": {"name": "random"}},
    "train": {"models": [{"name": "dfc_gain"}]},
    "eval": {"episodes_per_object": 2, "baselines": [{"name": "random"}]},
    "report": {"reference": "compliant_hand_table_iii", "figures": False},
}


def write_recipe(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture
def tiny_recipe(tmp_path: Path) -> Path:
    return write_recipe(tmp_path / "tiny.yaml", TINY)


def run_cli(*args: str):
    """The CLI in this process; fails the test unless it exits 0."""
    from insertctl.cli import app

    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 0, result.output + str(result.exception)
    return result


def frames(
    out: Path, name: str = "tiny", stage: str = "eval"
) -> tuple[pd.DataFrame, pd.DataFrame, str]:
    """(episodes, glances, table csv) of a run folder."""
    root = out / name
    episodes = pd.read_parquet(root / "data" / stage / "episodes.parquet")
    glances = pd.read_parquet(root / "data" / stage / "glances.parquet")
    table = root / "tables" / "insertion.csv"
    return episodes, glances, table.read_text() if table.exists() else ""


def assert_same_data(a: Path, b: Path, stage: str = "eval", name: str = "tiny") -> None:
    """The episodes and glances of a stage are the same in two run folders."""
    import pandas.testing as pdt

    for x, y in zip(frames(a, name, stage)[:2], frames(b, name, stage)[:2], strict=True):
        pdt.assert_frame_equal(x, y)


def cli_command(*args: str) -> list[str]:
    """The CLI as a separate process (for kills), run from the repository root."""
    import sys

    return [sys.executable, "-m", "insertctl", *args]


def start_collect(recipe: Path, out: Path, *args: str, env: dict | None = None, episodes: int = 2):
    """`insertctl collect` in its own process, returned once `episodes` episodes are done."""
    import subprocess
    import time

    proc = subprocess.Popen(
        cli_command("collect", str(recipe), "--out", str(out), *args),
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    shards = out / "tiny" / "data" / "collect" / "shards"
    deadline = time.time() + 180
    while time.time() < deadline and len(list(shards.glob("*.episode.json"))) < episodes:
        time.sleep(0.02)
    return proc


def assert_sb3_trains_unchanged(algorithm: str, env, steps: int, **kwargs) -> None:
    """A Stable-Baselines3 agent (`algorithm`: TD3, SAC, ...) learns `steps` steps on `env`
    as it comes: every step reaches its replay buffer, its actor's weights move, and its action
    lies in the env's action space. Closes the env."""
    sb3 = pytest.importorskip("stable_baselines3")
    import numpy as np

    try:
        model = getattr(sb3, algorithm)(
            "MlpPolicy", env, train_freq=1, gradient_steps=1, batch_size=32, seed=0, verbose=0,
            **kwargs,
        )  # fmt: skip
        before = [p.detach().clone() for p in model.actor.parameters()]
        model.learn(total_timesteps=steps)
        assert model.num_timesteps == steps and model.replay_buffer.size() == steps
        after = list(model.actor.parameters())
        assert any(not np.array_equal(a.detach(), b) for a, b in zip(after, before, strict=True))
        action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
        assert env.action_space.contains(action)
    finally:
        env.close()


def synthetic_glances(n, k, rng, inserted=None, signal=None, split="train"):
    """n glances of k bins of noise, 5 per episode, on the cylinder; `signal="linear"` adds
    the targets into three axes, so that the error can be read from the bins."""
    obs = rng.normal(size=(n, k, 6)).astype(np.float32)
    err = rng.uniform(-15, 15, size=(n, 3))
    if signal == "linear":
        obs[:, :, 0] += err[:, :1] / 5
        obs[:, :, 1] += err[:, 1:2] / 5
        obs[:, :, 5] += err[:, 2:3] / 4
    ins = np.zeros(n, bool) if inserted is None else inserted
    return pd.DataFrame(
        {
            "episode_id": np.arange(n) // 5,
            "object_name": ["cylinder"] * n,
            "split": [split] * n,
            "contact": ~ins,
            "inserted": ins,
            "err_x_mm": err[:, 0],
            "err_y_mm": err[:, 1],
            "err_yaw_deg": err[:, 2],
            "obs": [o.ravel().tolist() for o in obs],
            "obs_bins": k,
        }
    )
