"""The command line through typer's CliRunner, and the quickstart recipe end to end."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
from PIL import Image
from typer.testing import CliRunner

from insertctl.cli import app
from tests.conftest import ROOT

runner = CliRunner()


def test_help_lists_every_command_and_imports_no_heavy_module():
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    for cmd in ("validate", "collect", "train", "eval", "report", "run", "objects", "show"):
        assert cmd in result.stdout
    code = "import sys, insertctl.cli; from insertctl.recipe.loader import load_recipe; print(sorted(m for m in ('torch', 'pybullet', 'pandas') if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "[]"


def test_quickstart_end_to_end(tmp_path):
    result = runner.invoke(
        app, ["run", str(ROOT / "recipes" / "quickstart.yaml"), "--out", str(tmp_path), "--quiet"]
    )
    assert result.exit_code == 0, result.output
    assert "quickstart: insertion" in result.stdout
    table = pd.read_csv(tmp_path / "quickstart" / "tables" / "insertion.csv")
    assert set(table["controller"]) == {"dfc", "random", "oracle"}
    # the ceiling from the true error: every episode goes in, in two glances
    oracle = table[table["controller"] == "oracle"]
    assert (oracle["success_%"] == 100).all() and (oracle["glances_all"] == 2).all()
    assert set(table["object"]) == {"cylinder", "cuboid"}
    assert table["success_%"].between(0, 100).all()
    assert (table["episodes"] == 4).all()
    assert (tmp_path / "quickstart" / "figures" / "success.png").stat().st_size > 1000


def test_show_records_a_gif(tmp_path):
    gif = tmp_path / "episode.gif"
    result = runner.invoke(
        app,
        [
            "show",
            str(ROOT / "recipes" / "quickstart.yaml"),
            "--object",
            "cuboid",
            "--record",
            str(gif),
            "--set",
            "controller.params.kp_source=recipe",
            "--set",
            "episode.max_glances=1",
        ],
    )
    assert result.exit_code == 0, result.output
    assert "glance  1" in result.stdout
    with Image.open(gif) as im:
        assert im.size == (320, 240) and im.n_frames > 5


def test_show_without_trained_model_says_what_to_do(tmp_path):
    result = runner.invoke(
        app, ["show", str(ROOT / "recipes" / "quickstart.yaml"), "--out", str(tmp_path)]
    )
    assert result.exit_code == 1
    assert "run the train stage first" in result.stderr


def test_show_gui_without_display_fails_cleanly(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    result = runner.invoke(app, ["show", str(ROOT / "recipes" / "quickstart.yaml"), "--gui"])
    assert result.exit_code == 2
    assert "--gui: needs a display" in result.stderr


def test_fields_lists_settings_and_part_parameters():
    result = runner.invoke(app, ["fields"])
    assert result.exit_code == 0
    for path in (
        "physics.timestep_s",
        "scene.hole.clearance_mm",
        "glance.params[vertical_press].n_bins",
        "controller.params[dfc].kp_source",
    ):
        assert path in result.stdout


def test_show_replays_the_eval_episode_of_the_table(tmp_path):
    import json

    recipe = str(ROOT / "recipes" / "quickstart.yaml")
    sets = ["--set", "eval.episodes_per_object=2", "--set", "episode.max_glances=3"]
    assert (
        runner.invoke(
            app, ["run", recipe, "--out", str(tmp_path), "--quiet", "--workers", "1", *sets]
        ).exit_code
        == 0
    )
    episodes = pd.read_parquet(tmp_path / "quickstart" / "data" / "eval" / "episodes.parquet")
    row = episodes[
        (episodes["object_name"] == "cuboid")
        & (episodes["trial"] == 1)
        & (episodes["controller"] == "random")
    ].iloc[0]
    result = runner.invoke(
        app,
        [
            "show",
            recipe,
            "--out",
            str(tmp_path),
            "--object",
            "cuboid",
            "--trial",
            "1",
            "--controller",
            "random",
            *sets,
        ],
    )
    assert result.exit_code == 0, result.output
    assert f"eval episode {row['episode_id']}: cuboid, trial 1, controller random" in result.stdout
    assert f"{row['outcome']} after {row['n_glances']} glance(s)" in result.stdout
    assert json.loads((tmp_path / "quickstart" / "models" / "dfc_gain.json").read_text())[
        "kp_mm_per_n"
    ]


def test_an_unknown_kernel_mode_is_an_error_naming_the_variable():
    import os
    import subprocess
    import sys

    env = {**os.environ, "INSERTCTL_KERNELS": "fast"}
    code = "from insertctl.cli import main; main()"
    out = subprocess.run([sys.executable, "-c", code, "objects"], env=env, capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 2
    assert out.stderr.strip() == "INSERTCTL_KERNELS: unknown mode 'fast' (one of: native, portable)"
