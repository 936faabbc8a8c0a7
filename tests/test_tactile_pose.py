"""The tactile_pose kind (tactile paper V-B): displaced grasps → image pairs → ViT estimators →
Table I."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
import yaml

from insertctl.objects.library import PACKAGE_OBJECTS, load_library
from tests.conftest import ROOT, run_cli, write_recipe

TABLE_I = ROOT / "recipes" / "tactile" / "table_i.yaml"
LIBRARY = load_library(PACKAGE_OBJECTS)


def tiny_table_i(pairs: int = 6, collect: int = 3) -> dict:
    """The committed Table I recipe, cut down: `collect` episodes of `pairs` grasps on peg M
    (the last validates), one eval episode per peg, a one-layer ViT for two epochs."""
    data = yaml.safe_load(TABLE_I.read_text())
    data["name"] = "tiny_tactile"
    data["kind"]["params"]["pairs_per_episode"] = pairs
    data["collect"]["episodes_per_object"] = collect
    data["eval"]["episodes_per_object"] = 1
    for m in data["train"]["models"]:
        m["params"].update(validation_episodes=1, epochs=2, dim=16, depth=1, heads=2)
    return data


def test_a_tiny_table_i_runs_every_stage(tmp_path):
    data = tiny_table_i()
    recipe = write_recipe(tmp_path / "t1.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet")
    root = tmp_path / "out" / "tiny_tactile"
    pairs = pd.read_parquet(root / "data" / "collect" / "pairs.parquet")
    assert len(pairs) == 6 * 3 and set(pairs["object_name"]) == {"tactile_peg_m"}
    # images: two pads at the stored resolution, uint8
    assert (pairs["image_h"].iloc[0], pairs["image_w"].iloc[0]) == (60, 80)
    assert len(pairs["images"].iloc[0]) == 2 * 60 * 80 * 3
    # labels are the physics-reported pose: near the command, not equal to it
    for label, cmd, tol in (("dx_mm", "cmd_dx_mm", 1.0), ("dz_mm", "cmd_dz_mm", 1.0), ("dtheta_deg", "cmd_dtheta_deg", 3.0)):  # fmt: skip
        gap = (pairs[label] - pairs[cmd]).abs()
        assert gap.max() < tol and gap.max() > 0
    assert pairs["force_0_n"].between(15, 25).all()  # the 20 N squeeze
    assert pairs[["cmd_dx_mm", "cmd_dz_mm"]].abs().max().max() <= 5
    assert pairs["cmd_dtheta_deg"].abs().max() <= 45
    estimates = pd.read_parquet(root / "data" / "eval" / "pairs.parquet")
    assert "images" not in estimates.columns
    assert set(estimates["controller"]) == {"regression", "contrastive"}
    assert len(estimates) == 2 * 3 * 6  # estimators × pegs × pairs
    # both estimators saw the same grasps
    by = {k: g.reset_index(drop=True) for k, g in estimates.groupby("controller")}
    pd.testing.assert_series_equal(by["regression"]["dx_mm"], by["contrastive"]["dx_mm"])
    table = pd.read_csv(root / "tables" / "tactile_table_i.csv")
    assert list(table["peg"]) == ["S"] * 3 + ["M"] * 3 + ["L"] * 3
    assert list(table["coordinate"][:3]) == ["dx", "dz", "dθ"]
    assert table.loc[(table["peg"] == "S") & (table["coordinate"] == "dθ"), "paper_contrastive"].item() == 12.0  # fmt: skip
    # the mean beside the median, and on dθ the share of estimates off by more than 40°
    spread = pd.read_csv(root / "tables" / "errors.csv").set_index(["peg", "coordinate"])
    m = estimates[(estimates["controller"] == "regression") & (estimates["object_name"] == "tactile_peg_m")]  # fmt: skip
    err = (m["est_dtheta_deg"] - m["dtheta_deg"]).abs()
    assert spread.loc[("M", "dθ"), "regression_median"] == round(err.median(), 3)
    assert spread.loc[("M", "dθ"), "regression_over_40deg_%"] == round(100 * (err > 40).mean(), 2)
    assert pd.isna(spread.loc[("M", "dx"), "regression_over_40deg_%"])
    claims = pd.read_csv(root / "tables" / "claims.csv")
    assert len(claims) == 9 and set(claims["reproduced"]) <= {"yes", "no"}
    assert set(claims["apart_95"]) <= {"yes", "no", "against"}
    for figure in ("sensor_images.png", "training.png", "estimates.png"):
        assert (root / "figures" / figure).stat().st_size > 5_000
    model = json.loads((root / "models" / "vit_contrastive.json").read_text())
    assert model["arch"]["head"] == "contrastive" and model["train_pairs"] == 12
    assert (root / "models" / "vit_contrastive.npz").exists()
    # `insertctl show` replays an eval trial by the kind's own code: the same grasps, the
    # same estimates, their errors, a GIF of the grasps with the pads' images
    gif = tmp_path / "grasps.gif"
    shown = run_cli("show", str(recipe), "--out", str(tmp_path / "out"), "--object", "tactile_peg_s",
                    "--controller", "contrastive", "--record", str(gif))  # fmt: skip
    row = estimates[(estimates["controller"] == "contrastive") & (estimates["object_name"] == "tactile_peg_s")].iloc[0]  # fmt: skip
    assert f"in hand dx {row['dx_mm']:+.2f} mm" in shown.output
    assert f"estimate dx {row['est_dx_mm']:+.2f} mm" in shown.output
    assert "tactile_peg_s with contrastive: mean absolute error" in shown.output
    assert gif.stat().st_size > 10_000


def test_same_seed_same_pairs_for_one_worker_or_two(tmp_path):
    data = tiny_table_i(pairs=3, collect=2)
    recipe = write_recipe(tmp_path / "t1.yaml", data)
    frames = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}"
        run_cli("collect", str(recipe), "--out", str(out), "--quiet", "--workers", workers)
        frames.append(pd.read_parquet(out / "tiny_tactile" / "data" / "collect" / "pairs.parquet"))
    pd.testing.assert_frame_equal(*frames)


def _rendered_rows(n: int, seed: int = 0) -> pd.DataFrame:
    """n pairs of peg M's images at known poses, rendered without physics (noise-free)."""
    from insertctl.scene.gripper import PadView
    from insertctl.scene.tactile import Face, GelSight, GelSightParams, downsample, pad_images

    sensor = GelSight(GelSightParams(noise_std=0.0, width_px=80, height_px=60))
    face = Face.of(LIBRARY["tactile_peg_m"])
    rng = np.random.default_rng(seed)
    rows = []
    for dx, dz, th in rng.uniform(-1, 1, (n, 3)) * [5, 5, 45]:
        views = [PadView(dx, dz, math.radians(th), 20.0), PadView(-dx, dz, -math.radians(th), 20.0)]  # fmt: skip
        pair = np.array([downsample(im, 1) for im in pad_images(sensor, face, views, None)])
        rows.append({"episode_id": 0, "object_name": "tactile_peg_m", "dx_mm": dx, "dz_mm": dz,
                     "dtheta_deg": th, "image_h": 60, "image_w": 80, "images": pair.tobytes()})  # fmt: skip
    return pd.DataFrame(rows)


def test_regression_overfits_a_tiny_set():
    from insertctl.model.params import PoseViTParams
    from insertctl.model.pose_vit import PoseEstimator, fit_pose_vit
    from insertctl.scene.tactile import decode_images

    train = _rendered_rows(24)
    rows = pd.concat([train, train.assign(episode_id=1)], ignore_index=True)  # validate on it
    params = PoseViTParams(dim=32, depth=2, heads=2, epochs=150, patience=150, batch_size=8,
                           lr=2e-3, validation_episodes=1, threads=1)  # fmt: skip
    model = fit_pose_vit(rows, params)
    first, best = model["curve"][0]["val_mae"], model["best_val_mae"]
    assert best < 0.15 * first  # the error on its own training pairs all but vanishes
    estimate = PoseEstimator(model).estimate(decode_images(train))
    truth = train[["dx_mm", "dz_mm", "dtheta_deg"]].to_numpy()
    assert np.abs(estimate - truth).mean(axis=0)[:2].max() < 0.8  # mm, against U(-5, 5)


def test_nearest_neighbour_lookup_returns_the_right_label():
    from insertctl.model.pose_vit import nearest_labels

    bank = np.eye(4, dtype=np.float32)  # four unit embeddings
    labels = np.array([[1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]], dtype=np.float32)
    queries = np.array([[0.1, 0.9, 0.1, 0], [0, 0, 0.2, 0.98], [0.99, 0, 0.1, 0]], np.float32)
    np.testing.assert_array_equal(nearest_labels(queries, bank, labels)[:, 0], [2, 4, 1])


def test_info_nce_is_lower_when_the_pose_neighbours_agree():
    import torch

    from insertctl.model.pose_vit import info_nce

    g = torch.Generator().manual_seed(0)
    a = torch.nn.functional.normalize(torch.randn(16, 8, generator=g), dim=1)
    noise = torch.nn.functional.normalize(torch.randn(16, 8, generator=g), dim=1)
    aligned = info_nce(a, torch.nn.functional.normalize(a + 0.05 * noise, dim=1), 0.1)
    shuffled = info_nce(a, noise, 0.1)
    assert float(aligned) < 0.5 * float(shuffled)


def test_damaged_or_missing_weights_are_named(tmp_path):
    from insertctl.errors import DamagedFile, RunFailure
    from insertctl.rundir import read_models, write_model

    write_model(tmp_path, "m", {"fingerprint": "x"}, {"w": np.arange(4.0)})
    np.testing.assert_array_equal(read_models(tmp_path, ["m"])["m"]["arrays"]["w"], np.arange(4.0))
    data = (tmp_path / "m.npz").read_bytes()
    (tmp_path / "m.npz").write_bytes(data[:-8] + b"garbage!")
    with pytest.raises(DamagedFile, match=r"m\.npz"):
        read_models(tmp_path, ["m"])
    (tmp_path / "m.npz").unlink()
    with pytest.raises(RunFailure, match="weights missing"):
        read_models(tmp_path, ["m"])


@pytest.mark.parametrize(
    "override,message",
    [
        ({"scene": {"hand": {"name": "rigid_holder"}}}, "scene.hand.name: hand 'rigid_holder' lacks parallel_jaw, tactile_pads, which episode kind 'tactile_pose' needs"),
        ({"kind": {"params": {"store_downsample": 7}}}, "kind.params.store_downsample: 7 does not divide scene.tactile.params.width_px"),
        ({"collect": {"objects": ["cuboid"]}}, "collect.objects.0: 'cuboid' is not among scene.objects"),
        ({"scene": {"tactile": None}}, "scene.tactile: episode kind 'tactile_pose' needs a tactile sensor that provides tactile_image"),
        ({"scene": {"objects": ["tactile_peg_m", "cylinder"]}}, "scene.objects.1: 'cylinder' is a cylinder"),
    ],
)  # fmt: skip
def test_recipes_that_do_not_fit_the_kind_are_refused(tmp_path, override, message):
    from typer.testing import CliRunner

    from insertctl.cli import app

    data = tiny_table_i()

    def merge(into, new):
        for k, v in new.items():
            if isinstance(v, dict) and isinstance(into.get(k), dict) and "name" not in v:
                merge(into[k], v)
            else:
                into[k] = v

    merge(data, override)
    recipe = write_recipe(tmp_path / "bad.yaml", data)
    result = CliRunner().invoke(app, ["run", str(recipe), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert not (tmp_path / "out" / "tiny_tactile").exists()
