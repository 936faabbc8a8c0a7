from __future__ import annotations

from pathlib import Path

import pytest
import yaml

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
