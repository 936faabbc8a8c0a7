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


def test_replicates_train_again_on_the_same_data_and_pool_into_one_table(tmp_path):
    """train.replicates: variants seed_0, seed_1 that set train.seed (added to each model's
    own seed), share the collection and the evaluation's starts, and pool into one table:
    the mean rate, the spread across replicates, the Wilson interval of all episodes; the
    claims on the means."""
    tcn = {"name": "tcn", "params": {"task": "localisation", "channels": 4, "blocks": 1, "epochs": 1}}  # fmt: skip
    train = {"models": [{"name": "dfc_gain"}, tcn], "replicates": 2}
    recipe = write_recipe(tmp_path / "r.yaml", TINY | {"name": "tinyr", "train": train})
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1")
    root = tmp_path / "out" / "tinyr"
    stages = {v: json.loads((root / v / "manifest.json").read_text())["stages"] for v in ("seed_0", "seed_1")}  # fmt: skip
    assert stages["seed_1"]["collect"]["reused_from"] == "seed_0"  # the same data
    assert "reused_from" not in stages["seed_1"]["train"]  # trained again
    sha = {v: json.loads((root / v / "models" / "tcn.json").read_text())["arrays_sha256"] for v in stages}  # fmt: skip
    assert sha["seed_0"] != sha["seed_1"]
    starts = [pd.read_parquet(root / v / "data" / "eval" / "episodes.parquet") for v in stages]
    cols = [c for c in starts[0].columns if c.startswith("init_")] or ["object_name"]
    pd.testing.assert_frame_equal(starts[0][cols], starts[1][cols])
    pooled = pd.read_csv(root / "tables" / "compliant_hand_table_iii.csv")
    each = [pd.read_csv(root / v / "tables" / "compliant_hand_table_iii.csv") for v in stages]
    assert (pooled["trials"] == each[0]["trials"] + each[1]["trials"]).all()
    rates = pd.concat([100 * e["successes"] / e["trials"] for e in each], axis=1)
    assert pooled["success_%"].tolist() == rates.mean(axis=1).tolist()
    assert pooled["success_sd_%"].round(9).tolist() == rates.std(axis=1).round(9).tolist()
    assert (pooled["success_lo_%"] <= pooled["success_%"] + 1e-9).all()
    assert "success" in pooled and "replicates" in pooled and (pooled["replicates"] == 2).all()
    md = (root / "tables" / "compliant_hand_table_iii.md").read_text()
    assert "Over 2 replicates (seed_0, seed_1" in md and "Claims, on the means" in md
    assert (root / "tables" / "claims.csv").exists()


def test_replicates_with_variants_or_models_from_elsewhere_are_refused(tmp_path):
    train = {"models": [{"name": "dfc_gain"}], "replicates": 2}
    recipe = write_recipe(tmp_path / "r.yaml", TINY | {"train": train, "variants": {"a": {"seed": 1}}})  # fmt: skip
    result = CliRunner().invoke(app, ["validate", str(recipe)])
    assert result.exit_code == 2 and "train.replicates: a recipe with variants" in result.output
    recipe = write_recipe(tmp_path / "s.yaml", TINY | {"train": {"from_recipe": "r.yaml", "replicates": 2}})  # fmt: skip
    result = CliRunner().invoke(app, ["validate", str(recipe)])
    assert result.exit_code == 2 and "replicate them there" in result.output


def test_a_replicates_seed_counts_from_the_recipes_whatever_the_command_line_sets(tmp_path):
    """--set train.seed=5 moves every replicate (5, 6), never makes them one; a replicate is
    one training whatever --set train.replicates says; a replicated run's resolved recipe
    loads again."""
    from insertctl.recipe.loader import load_variants, resolved_yaml

    train = {"models": [{"name": "dfc_gain"}], "replicates": 2}
    recipe = write_recipe(tmp_path / "r.yaml", TINY | {"train": train})
    got = load_variants(recipe, ["train.seed=5"])
    assert [(n, v.recipe.train.seed, v.recipe.train.replicates) for n, v in got] == [
        ("seed_0", 5, 1),
        ("seed_1", 6, 1),
    ]
    got = load_variants(recipe, ["train.replicates=3"])
    assert [(n, v.recipe.train.seed, v.recipe.train.replicates) for n, v in got] == [
        ("seed_0", 0, 1), ("seed_1", 1, 1), ("seed_2", 2, 1),
    ]  # fmt: skip
    base = load_variants(recipe)[0][1]
    from insertctl.recipe.loader import load_recipe

    parent = load_recipe(recipe)
    again = tmp_path / "resolved.yaml"
    again.write_text(resolved_yaml(parent.recipe, tmp_path, tmp_path, None))
    assert list(load_recipe(again).recipe.variants) == ["seed_0", "seed_1"]
    assert base.recipe.variants == {}


def test_pooled_replicates_refuse_tables_of_other_rows():
    import pytest

    from insertctl.report.paper import pooled_replicates

    a = pd.DataFrame({"controller": ["sl", "rl"], "successes": [1, 2], "trials": [10, 10]})
    b = a.assign(controller=["rl", "sl"])
    with pytest.raises(ValueError, match="differ in their rows"):
        pooled_replicates([a, b])
    one = pooled_replicates([a, a.assign(successes=[3, 2], trials=[10, 0])])
    assert one["trials"].tolist() == [20, 10]
    assert one["success_%"].tolist() == [20.0, 20.0]  # a replicate without trials has no rate
    assert one["success"].tolist()[1] == "–"  # one rate: no spread
