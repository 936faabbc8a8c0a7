"""Recipe variants: named overrides, each variant's stages under <out>/<recipe>/<variant>/,
earlier variants' data and models reused where the settings match, a joined report."""

from __future__ import annotations

import json

import pandas as pd
from typer.testing import CliRunner

from insertctl.cli import app
from tests.conftest import TINY, run_cli, write_recipe


def _variants_recipe(tmp_path, variants: dict):
    return write_recipe(tmp_path / "v.yaml", TINY | {"name": "tinyv", "variants": variants})


def test_variants_run_and_join(tmp_path):
    recipe = _variants_recipe(tmp_path, {
        "few": {"eval.episodes_per_object": 1},  # differs from "short" in eval only
        "short": {"episode.max_glances": 2},
        "short_few": {"episode.max_glances": 2, "eval.episodes_per_object": 1},
    })  # fmt: skip
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1")
    root = tmp_path / "out" / "tinyv"
    joined = pd.read_csv(root / "tables" / "insertion.csv")
    assert list(joined["variant"].unique()) == ["few", "short", "short_few"]
    assert set(joined.groupby("variant")["episodes"].max()) == {1, 2}
    for v in ("few", "short", "short_few"):
        assert (root / v / "tables" / "insertion.csv").exists()
        resolved = (root / v / "recipe.resolved.yaml").read_text()
        assert "variants: {}" in resolved  # a variant is one setting
    stages = {v: json.loads((root / v / "manifest.json").read_text())["stages"] for v in ("few", "short", "short_few")}  # fmt: skip
    # "short_few" collects and trains as "short" did: reused, not run again
    assert stages["short_few"]["collect"]["reused_from"] == "short"
    assert stages["short_few"]["train"]["reused_from"] == "short"
    assert "reused_from" not in stages["short"]["collect"]  # other glance limit, other data
    a = pd.read_parquet(root / "short" / "data" / "collect" / "glances.parquet")
    b = pd.read_parquet(root / "short_few" / "data" / "collect" / "glances.parquet")
    pd.testing.assert_frame_equal(a, b)
    # and its eval ran with its own settings on the reused model
    ev = pd.read_parquet(root / "short_few" / "data" / "eval" / "episodes.parquet")
    assert len(ev) == 2 * 2 * 1 and ev["n_glances"].max() <= 2
    parent = json.loads((root / "manifest.json").read_text())
    assert list(parent["stages"]["report"]["variants"]) == ["few", "short", "short_few"]


def test_a_bad_variant_is_named_and_nothing_is_written(tmp_path):
    recipe = _variants_recipe(tmp_path, {"ok": {"episode.max_glances": 2},
                                         "bad": {"episode.max_glances": -1}})  # fmt: skip
    result = CliRunner().invoke(app, ["run", str(recipe), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert "variants.bad: episode.max_glances:" in result.output
    assert not (tmp_path / "out" / "tinyv").exists()
    recipe = _variants_recipe(tmp_path, {"tables": {"episode.max_glances": 2}})
    result = CliRunner().invoke(app, ["run", str(recipe), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and "variants.tables: not a usable folder name" in result.output
