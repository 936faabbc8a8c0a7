"""Stages end to end on a tiny recipe: determinism across runs and workers, resume after a
kill, invalid episodes counted, outputs laid out as documented."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pandas.testing as pdt
from typer.testing import CliRunner

from insertctl.cli import app
from tests.conftest import ROOT, TINY, frames, run_cli, write_recipe

runner = CliRunner()


def test_same_seed_same_numbers_for_one_and_two_workers(tiny_recipe, tmp_path):
    run_cli("run", str(tiny_recipe), "--out", str(tmp_path / "a"), "--workers", "1", "--quiet")
    run_cli("run", str(tiny_recipe), "--out", str(tmp_path / "b"), "--workers", "1", "--quiet")
    run_cli("run", str(tiny_recipe), "--out", str(tmp_path / "c"), "--workers", "2", "--quiet")
    a, b, c = frames(tmp_path / "a"), frames(tmp_path / "b"), frames(tmp_path / "c")
    for other in (b, c):
        pdt.assert_frame_equal(a[0], other[0])
        pdt.assert_frame_equal(a[1], other[1])
        assert a[2] == other[2]
    run_cli(
        "run",
        str(tiny_recipe),
        "--out",
        str(tmp_path / "d"),
        "--workers",
        "1",
        "--quiet",
        "--set",
        "seed=8",
    )
    assert not frames(tmp_path / "d")[0]["init_x_mm"].equals(a[0]["init_x_mm"])


def test_run_folder_layout_and_manifest(tiny_recipe, tmp_path):
    run_cli(
        "run",
        str(tiny_recipe),
        "--out",
        str(tmp_path),
        "--quiet",
        "--workers",
        "1",
        "--set",
        "report.figures=true",
    )
    root = tmp_path / "tiny"
    for rel in (
        "recipe.resolved.yaml",
        "manifest.json",
        "data/collect/glances.parquet",
        "data/eval/episodes.parquet",
        "models/dfc_gain.json",
        "tables/insertion.csv",
        "tables/insertion.md",
        "figures/success.png",
    ):
        assert (root / rel).is_file(), rel
    manifest = json.loads((root / "manifest.json").read_text())
    assert manifest["seed"] == 7
    assert set(manifest["stages"]) == {"collect", "train", "eval", "report"}
    assert all(
        s["wall_s"] >= 0 and s["command"].startswith("insertctl run")
        for s in manifest["stages"].values()
    )
    assert manifest["versions"]["pybullet"]
    assert "commit" in manifest["code"]
    table = pd.read_csv(root / "tables" / "insertion.csv")
    assert list(table["controller"].unique()) == ["dfc", "random"]
    assert set(table["object"]) == {"cuboid", "cylinder"}
    assert (table["episodes"] == 2).all()
    assert {"paper_success_%", "paper_glances"} <= set(table.columns)
    assert not list(root.rglob(".tmp-*")), "no temporary files are left"


def test_a_failed_stage_writes_nothing(tiny_recipe, tmp_path):
    result = runner.invoke(app, ["eval", str(tiny_recipe), "--out", str(tmp_path)])
    assert result.exit_code == 1 and "model missing; run the train stage first" in result.stderr
    result = runner.invoke(app, ["report", str(tiny_recipe), "--out", str(tmp_path)])
    assert (
        result.exit_code == 1
        and "episodes.parquet: missing; run the eval stage first" in result.stderr
    )
    assert not (tmp_path / "tiny").exists()


def test_invalid_episodes_are_counted_and_the_run_goes_on(tiny_recipe, tmp_path):
    run_cli(
        "run",
        str(tiny_recipe),
        "--out",
        str(tmp_path),
        "--quiet",
        "--workers",
        "1",
        "--set",
        "physics.max_speed_m_s=0.0001",
        "--set",
        "train.models=[]",
        "--set",
        "controller.params.kp_source=recipe",
    )
    episodes = pd.read_parquet(tmp_path / "tiny" / "data" / "eval" / "episodes.parquet")
    assert episodes["invalid"].all()
    assert episodes["invalid_reason"].str.contains("max_speed").all()
    table = pd.read_csv(tmp_path / "tiny" / "tables" / "insertion.csv")
    assert (table["invalid"] == table["episodes"]).all()


def test_stage_order_is_enforced(tiny_recipe, tmp_path):
    result = runner.invoke(app, ["train", str(tiny_recipe), "--out", str(tmp_path), "--quiet"])
    assert result.exit_code == 1
    assert "run the collect stage first" in result.stderr


def test_resume_after_kill_gives_the_uninterrupted_table(tiny_recipe, tmp_path):
    more = ["--set", "collect.episodes_per_object=8", "--quiet", "--workers", "1"]
    cmd = [
        sys.executable,
        "-m",
        "insertctl",
        "collect",
        str(tiny_recipe),
        "--out",
        str(tmp_path / "killed"),
        *more,
    ]
    proc = subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    shards = tmp_path / "killed" / "tiny" / "data" / "collect" / "shards"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(shards.glob("*.episode.json"))) < 3:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = len(list(shards.glob("*.episode.json")))
    assert 3 <= finished < 16, "the kill must land mid-stage"
    assert not (shards.parent / "episodes.parquet").exists()
    # each shard says when in its invocation it finished: the killed invocation's time counts
    before = [json.loads(p.read_text())["made"] for p in shards.glob("*.json")]
    killed_s = max(m["elapsed_s"] for m in before)

    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "killed"), "--resume", *more)
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "whole"), *more)
    for name in ("episodes", "glances"):
        killed = pd.read_parquet(
            tmp_path / "killed" / "tiny" / "data" / "collect" / f"{name}.parquet"
        )
        whole = pd.read_parquet(
            tmp_path / "whole" / "tiny" / "data" / "collect" / f"{name}.parquet"
        )
        pdt.assert_frame_equal(killed, whole)
    manifest = json.loads((tmp_path / "killed" / "tiny" / "manifest.json").read_text())
    record = manifest["stages"]["collect"]
    assert record["resumed_from"] == finished
    assert record["invocations"] == 2 and "untimed_episodes" not in record
    resumed = [json.loads(p.read_text())["made"] for p in shards.glob("*.json")]
    resumed_s = max(m["elapsed_s"] for m in resumed if m["invocation"] != before[0]["invocation"])
    assert record["wall_s"] >= killed_s + resumed_s and killed_s > 0
    for out in ("killed", "whole"):
        for stage in ("train", "eval", "report"):
            run_cli(stage, str(tiny_recipe), "--out", str(tmp_path / out), *more)
    assert frames(tmp_path / "killed")[2] == frames(tmp_path / "whole")[2]


def test_resume_keeps_finished_stages_and_rebuilds_a_damaged_merged_file(tiny_recipe, tmp_path):
    more = ["--out", str(tmp_path), "--workers", "1"]
    run_cli("run", str(tiny_recipe), *more, "--quiet")
    manifest = tmp_path / "tiny" / "manifest.json"
    first = json.loads(manifest.read_text())["stages"]
    first_table = frames(tmp_path)[2]
    resumed = run_cli("run", str(tiny_recipe), *more, "--resume")
    for stage in ("collect", "train", "eval"):
        assert f"{stage}: finished with the same settings; kept (--resume)" in resumed.stderr
    again = json.loads(manifest.read_text())["stages"]
    for stage in ("collect", "train", "eval"):
        assert again[stage] == first[stage], stage  # not run again: its wall time stays
    assert again["report"]["finished_utc"] >= first["report"]["finished_utc"]

    merged = tmp_path / "tiny" / "data" / "collect" / "episodes.parquet"
    whole = pd.read_parquet(merged)
    merged.write_bytes(b"PAR1 cut short")
    resumed = run_cli("collect", str(tiny_recipe), *more, "--resume")
    assert "kept" not in resumed.stderr
    pdt.assert_frame_equal(pd.read_parquet(merged), whole)
    record = json.loads(manifest.read_text())["stages"]["collect"]
    assert record["resumed_from"] == record["episodes"] and record["invocations"] == 2
    shards = merged.parent / "shards"
    ran_s = max(json.loads(p.read_text())["made"]["elapsed_s"] for p in shards.glob("*.json"))
    assert record["wall_s"] >= ran_s > 0  # the first invocation's time, not the rebuild's

    # a stage run again without --resume (as after a change of code) drops the records of
    # the stages after it: the next --resume trains and evaluates again instead of keeping them
    run_cli("collect", str(tiny_recipe), *more, "--quiet")
    assert set(json.loads(manifest.read_text())["stages"]) == {"collect"}
    resumed = run_cli("run", str(tiny_recipe), *more, "--resume")
    assert "collect: finished with the same settings; kept" in resumed.stderr
    assert "train: finished" not in resumed.stderr and "eval: finished" not in resumed.stderr
    assert frames(tmp_path)[2] == first_table


def test_resume_refuses_changed_settings(tiny_recipe, tmp_path):
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path), "--quiet", "--workers", "1")
    (tmp_path / "tiny" / "data" / "collect" / "shards" / "000000.episode.json").unlink()
    result = runner.invoke(
        app,
        [
            "collect",
            str(tiny_recipe),
            "--out",
            str(tmp_path),
            "--resume",
            "--set",
            "seed=99",
            "--set",
            "glance.params.n_bins=5",
        ],
    )
    assert result.exit_code == 2
    assert (
        "made with other settings (glance, seed differ); repeat the interrupted command's settings"
        in result.stderr
    )


def test_stages_refuse_inputs_made_with_other_settings(tiny_recipe, tmp_path):
    run_cli("run", str(tiny_recipe), "--out", str(tmp_path), "--quiet", "--workers", "1")
    # a changed world invalidates the collected data, hence the model trained on it
    result = runner.invoke(
        app,
        ["eval", str(tiny_recipe), "--out", str(tmp_path), "--set", "physics.solver_iterations=40"],
    )
    assert (
        result.exit_code == 1
        and "trained with other settings (physics differ); run the collect and train stages again"
        in result.stderr
    )
    # more eval episodes: the model still holds, but the old eval data does not feed a report
    result = runner.invoke(
        app,
        ["report", str(tiny_recipe), "--out", str(tmp_path), "--set", "eval.episodes_per_object=3"],
    )
    assert (
        result.exit_code == 1
        and "made with other settings (eval differ); run the eval stage again" in result.stderr
    )
    run_cli(
        "eval",
        str(tiny_recipe),
        "--out",
        str(tmp_path),
        "--quiet",
        "--workers",
        "1",
        "--set",
        "eval.episodes_per_object=3",
    )
    run_cli(
        "report",
        str(tiny_recipe),
        "--out",
        str(tmp_path),
        "--quiet",
        "--set",
        "eval.episodes_per_object=3",
    )
    assert (pd.read_csv(tmp_path / "tiny" / "tables" / "insertion.csv")["episodes"] == 3).all()


def test_notes_of_an_object_do_not_invalidate_data(tmp_path):
    import yaml

    from tests.conftest import TINY, write_recipe

    objs = tmp_path / "objs"
    objs.mkdir()
    spec = yaml.safe_load((ROOT / "objects" / "cuboid.yaml").read_text()) | {
        "name": "mybox",
        "paper": "user",
    }
    (objs / "mybox.yaml").write_text(yaml.safe_dump(spec))
    data = {**TINY, "scene": {"objects": ["mybox"], "objects_dir": "objs"}}
    recipe = write_recipe(tmp_path / "r.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "o"), "--quiet", "--workers", "1")
    (objs / "mybox.yaml").write_text(
        yaml.safe_dump(spec | {"notes": "measured again", "role": "test"})
    )
    run_cli("report", str(recipe), "--out", str(tmp_path / "o"), "--quiet")
    (objs / "mybox.yaml").write_text(yaml.safe_dump(spec | {"mass_g": 80}))
    result = runner.invoke(app, ["report", str(recipe), "--out", str(tmp_path / "o")])
    assert result.exit_code == 1 and "objects/mybox" in result.stderr
    resolved = yaml.safe_load((tmp_path / "o" / "tiny" / "objects.resolved.yaml").read_text())
    assert resolved["mybox"]["mass_g"] == 50


def test_fixed_gain_eval_needs_no_training(tiny_recipe, tmp_path):
    run_cli(
        "eval",
        str(tiny_recipe),
        "--out",
        str(tmp_path),
        "--quiet",
        "--workers",
        "1",
        "--set",
        "controller.params.kp_source=recipe",
        "--set",
        "train.models=[]",
    )
    assert (tmp_path / "tiny" / "data" / "eval" / "episodes.parquet").exists()


def test_worker_failure_is_a_run_failure_naming_the_episode(tiny_recipe, tmp_path, monkeypatch):
    from insertctl.glance.vertical_press import VerticalPress

    def broken(self, scene):
        raise RuntimeError("sensor cable cut")

    monkeypatch.setattr(VerticalPress, "run", broken)
    result = runner.invoke(
        app, ["collect", str(tiny_recipe), "--out", str(tmp_path), "--quiet", "--workers", "1"]
    )
    assert result.exit_code == 1
    assert "collect episode 0 (cuboid): RuntimeError: sensor cable cut" in result.stderr


def test_labels_tell_one_controller_apart_and_eval_objects_pick_a_subset(tmp_path):
    """The same controller twice, with other params under a label, evaluated on one of the
    two collected objects."""
    import copy

    data = copy.deepcopy(TINY)
    data["eval"] = {
        "episodes_per_object": 1,
        "objects": ["cylinder"],
        "baselines": [
            {"name": "random"},
            {"name": "random", "label": "random_wide", "params": {"max_step_mm": 9}},
        ],
    }
    recipe = write_recipe(tmp_path / "tiny.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path), "--quiet")
    table = pd.read_csv(tmp_path / "tiny" / "tables" / "insertion.csv")
    assert list(table["controller"]) == ["dfc", "random", "random_wide"]
    assert set(table["object"]) == {"cylinder"}
    collected = pd.read_parquet(tmp_path / "tiny" / "data" / "collect" / "episodes.parquet")
    assert set(collected["object_name"]) == {"cuboid", "cylinder"}


class _EndsItsProcess:
    """Unpickled in a fit's process, it ends that process (as a kill or a native crash does)."""

    def __reduce__(self):
        return (os._exit, (3,))


def test_fits_in_processes_come_back_in_order_and_a_failing_one_stops_the_stage(tmp_path):
    """insertctl.runner.fits: the models of fits run side by side are those of fits run one
    after the other, in the recipe's order; a fit's error (and a damaged data file) comes back
    as it was raised, with the other fits stopped; a fit whose process ends without an answer
    fails the stage, naming the model."""
    import numpy as np
    import pytest

    from insertctl.errors import DamagedFile, RunFailure
    from insertctl.model.params import TCNParams
    from insertctl.runner.fits import fit_all
    from tests.conftest import synthetic_glances

    data = tmp_path / "glances.parquet"
    synthetic_glances(60, 8, np.random.default_rng(0), signal="linear").to_parquet(data)
    jobs = [(f"tcn_{s}", "tcn", TCNParams(channels=8, epochs=2, seed=s)) for s in (0, 1, 2)]
    apart, together = fit_all(jobs, data, 1), fit_all(jobs, data, 2)
    for a, b in zip(apart, together, strict=True):
        assert a["curve"] == b["curve"]
        assert all(np.array_equal(a["arrays"][k], b["arrays"][k]) for k in a["arrays"])
    assert apart[0]["curve"] != apart[1]["curve"]  # each seed its own fit, in order
    # alone, the slow fit would run for hours
    slow = ("slow", "tcn", TCNParams(channels=64, epochs=100000, patience=10000))
    failing = ("clf", "tcn", TCNParams(task="classifier", channels=8, epochs=2))  # none inside
    started = time.perf_counter()
    with pytest.raises(ValueError, match="fewer than 2 glances inside the hole"):
        fit_all([slow, failing], data, 2)
    assert time.perf_counter() - started < 60  # the slow fit was stopped, not waited for
    with pytest.raises(RunFailure, match="the fit of gone ended without an answer .*code 3"):
        fit_all([slow, ("gone", "tcn", _EndsItsProcess())], data, 2)
    (tmp_path / "empty.parquet").write_bytes(b"")
    with pytest.raises(DamagedFile, match="empty file"):
        fit_all(jobs[:2], tmp_path / "empty.parquet", 2)
