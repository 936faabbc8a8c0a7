"""The compliant-hand recipes run every stage on tiny settings and report the paper's
layout: Table II joined over its primitive variants with the classifier table and claims,
Table III with its claims, Tables IV and V on Table III's models, the hand study's one row
per setting."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from tests.conftest import run_cli

ROOT = Path(__file__).resolve().parents[1]


def tiny(name: str, tmp_path: Path, objects=("cylinder", "cuboid"), collect=None) -> Path:
    # (2 objects, 3 + 1 collected and 2 eval episodes of at most 3 short glances each)
    """The committed recipe with small numbers (the same stages, parts and layout); `collect`
    replaces its collect section. A recipe whose data comes from collect.from_recipe gets that
    recipe beside it, made tiny with the same objects, and its objects."""
    r = yaml.safe_load((ROOT / "recipes" / "compliant_hand" / f"{name}.yaml").read_text())
    if collect is not None:
        r["collect"] = collect
    source = r.get("collect", {}).get("from_recipe")
    novel = [o for o in r.get("collect", {}).get("test_objects", [])][:1]
    r["scene"]["objects"] = [*objects, *novel]
    if source:
        made = yaml.safe_load(tiny(Path(source).stem, tmp_path, objects).read_text())
        r["scene"]["objects"], r["eval"]["objects"] = made["scene"]["objects"], list(objects)
    elif "collect" in r:  # (not in a recipe whose models come from train.from_recipe)
        r["collect"] |= {"episodes_per_object": 3, "test_episodes_per_object": 1}
        if "test_object_episodes" in r["collect"]:
            r["collect"]["test_object_episodes"] = 1
        r["collect"]["policy"]["params"] |= {
            "inside_fraction": 0.5,
            "inside_mm": 0.1,
            "inside_deg": 0.1,
        }
    if novel:
        r["collect"]["test_objects"] = novel
        r["eval"]["objects"] = list(objects)
    r["eval"]["episodes_per_object"] = 2
    r["episode"]["max_glances"] = 3
    for m in r["train"].get("models", []):
        if m["name"] == "tcn":
            m["params"] |= {"epochs": 4, "channels": 8}
        if m["name"] == "td3":  # 2 training episodes, the first frozen; a curriculum of the
            m["params"] |= {  # levels whose pairs are among the tiny objects
                "episodes": 2, "frozen_episodes": 1, "checkpoint_every": 1,
                "td3": {"batch_size": 4, "warmup_transitions": 4, "updates_per_step": 1},
            }  # fmt: skip
            if "curriculum" in m["params"]:
                levels = m["params"]["curriculum"]["levels"]
                kept = [
                    lv | {"pairs": [p for p in lv["pairs"] if set(p) <= set(objects)]}
                    for lv in levels
                ]
                m["params"]["curriculum"]["levels"] = [lv for lv in kept if lv["pairs"]]
    for settings in [r["glance"]["params"]] + [
        v["glance.params"] for v in r.get("variants", {}).values() if "glance.params" in v
    ]:
        settings["pushdown_hold_s"] = 0.1
        for key, short in (
            ("finger_period_s", 0.2),
            ("tilt_period_s", 0.2),
            ("press_duration_s", 0.6),
        ):
            if key in settings or (key == "finger_period_s" and settings is r["glance"]["params"]):
                settings[key] = short
    r["scene"]["hand"].setdefault("params", {})["settle_s"] = 0.3
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(r, sort_keys=False))
    return path


def test_table_ii_runs_and_joins_primitives(tmp_path):
    out = tmp_path / "out"
    (out / "bench").mkdir(parents=True)  # the capture bench's radii on Table III's hand
    bench = {f"t:{o}": {"recipe": "recipes/compliant_hand/table_iii.yaml", "variant": None,
                        "object": o, "capture_radius_mm": r}
             for o, r in (("cylinder", 1.0), ("cuboid", None))}  # fmt: skip
    (out / "bench" / "capture.json").write_text(
        json.dumps({"code": {"commit": "0123abc"}, "kinds": {"glance_loop": bench}})
    )
    run_cli("run", str(tiny("table_ii", tmp_path)), "--out", str(out), "--workers", "2", "--quiet")
    root = out / "compliant_hand_table_ii"
    table = pd.read_csv(root / "tables" / "compliant_hand_table_ii.csv")
    assert list(dict.fromkeys(table["primitive"])) == [
        "vertical_press",
        "arm_tilts",
        "finger_perturbations",
        "any",  # the capture radius: the hand's, whatever the primitive
    ]
    assert set(table["metric"]) == {
        "mean error, position",
        "mean absolute error, x / y",
        "mean error, orientation",
        "success",
        "glances",
        "classifier false positives / negatives",
        "success, oracle",
        "success, oracle_tcn",
        "capture radius (capture bench)",
    }
    capture = table[table["metric"] == "capture radius (capture bench)"].iloc[0]
    assert (capture["cylinder"], capture["cuboid"]) == ("1 mm", "0 mm")
    assert (
        "capture bench's (`python -m insertctl.bench.capture`, at 0123abc)"
        in (root / "tables" / "compliant_hand_table_ii.md").read_text()
    )
    assert "(paper 93 %)" in table[table["metric"] == "success"]["cylinder"].iloc[-1]
    # the ceilings beside SL, per primitive, with their own intervals and no paper value
    ceiling = table[table["metric"] == "success, oracle"]
    assert len(ceiling) == 3 and ceiling["all"].str.fullmatch(r"\d+ % \[\d+, \d+\]").all()
    assert (
        "success, oracle …: not in the paper"
        in (root / "tables" / "compliant_hand_table_ii.md").read_text()
    )
    from insertctl.report.fidelity import score_run

    oracle = score_run(root).row()["oracle_ceiling"]
    assert (
        oracle.startswith("vertical_press oracle ") and "(best method vertical_press sl " in oracle
    )
    # the error both ways: the planar norm's mean and, per axis, the mean absolute error
    per_axis = table[table["metric"] == "mean absolute error, x / y"]["all"]
    assert len(per_axis) == 3 and per_axis.str.fullmatch(r"\d+\.\d / \d+\.\d mm").all()
    clf = pd.read_csv(root / "tables" / "compliant_hand_classifier.csv")
    assert set(clf["objects"]) == {"train objects", "test objects"}
    # the baseline of answering "on the surface" to every scored glance
    np.testing.assert_allclose(
        clf["always_surface_%"], 100 * (clf["glances"] - clf["inside"]) / clf["glances"]
    )
    claims = pd.read_csv(root / "tables" / "claims.csv")
    assert len(claims) == 4 and set(claims["reproduced"]) <= {"yes", "no", "not checked"}
    # the localisation claim is settled by the clustered intervals the models carry
    assert claims["apart_95"].iloc[0] in {"yes", "no", "against"}
    for figure in ("traces.png", "success_95ci.png", "localisation_95ci.png"):
        assert (root / "figures" / figure).stat().st_size > 0, figure
    for v in ("vertical_press", "arm_tilts", "finger_perturbations"):
        assert (root / v / "figures" / "training_curves.png").exists()
        summary = pd.read_csv(root / v / "tables" / "summary.csv").iloc[0]
        assert summary["primitive"] == v and summary["loc_n"] > 0
        # each training object's cell: its own glances' mean error, as its setting's model has it
        rows = table[table["primitive"] == v].set_index("metric")
        scored = [o for o in ("cylinder", "cuboid") if f"loc_obj_{o}_pos_mm" in summary]
        assert scored
        for obj in scored:
            want = summary[f"loc_obj_{obj}_pos_mm"]
            assert rows.loc["mean error, position", obj] == f"{want:.1f} mm"
        # false positives / negatives: the setting's own SL episodes, per object
        own = pd.read_csv(root / v / "tables" / "compliant_hand_table_ii.csv")
        own = own[own["controller"] == own["controller"].iloc[0]].set_index("object")
        fp, fn = int(own["false_positives"]["all"]), int(own["false_negatives"]["all"])
        assert rows.loc["classifier false positives / negatives", "all"] == f"{fp} / {fn}"
        assert (
            summary["loc_pos_err_lo_mm"] < summary["loc_pos_err_mm"] < summary["loc_pos_err_hi_mm"]
        )
        # a collected glance's action is the move made after it: the resample policy aims
        # from where the lifted object hangs, so its act() draw is not what the wrist did
        g = pd.read_parquet(root / v / "data" / "collect" / "glances.parquet")
        g = g.sort_values(["episode_id", "glance"])
        turned = np.degrees(g.groupby("episode_id")["flange_yaw_rad"].diff().shift(-1))
        moved = turned.notna() & (g["glance"].shift(-1) == g["glance"] + 1)
        assert moved.sum() > 0
        np.testing.assert_allclose(g["action_dyaw_deg"][moved], turned[moved], atol=1e-6)


def test_a_recipe_trains_on_the_collection_of_another_ones_variant(tmp_path):
    """collect.from_recipe: Table III on Table II's finger-perturbation glances. Its collect
    stage runs that variant's collection first (only that variant's) and links it in, the same
    files; run again, it keeps them; its models train on the first episodes of each object
    that the recipe names, and their fingerprint follows this recipe's seed."""
    out = tmp_path / "out"
    iii = tiny("table_iii", tmp_path, collect=SOURCED)
    r = yaml.safe_load(iii.read_text())
    for m in r["train"]["models"]:
        if m.get("label") == "tcn":
            m["params"]["max_episodes_per_object"] = 2
    r["train"]["models"] = [m for m in r["train"]["models"] if m["name"] != "td3"]
    r["eval"]["baselines"] = [b for b in r["eval"]["baselines"] if b["name"] != "rl"]
    iii.write_text(yaml.safe_dump(r, sort_keys=False))
    run_cli("collect", str(iii), "--out", str(out), "--workers", "2", "--quiet")
    source = out / "compliant_hand_table_ii" / "finger_perturbations"
    lent = json.loads((source / "manifest.json").read_text())["stages"]["collect"]
    mine = out / "compliant_hand_table_iii"
    record = json.loads((mine / "manifest.json").read_text())["stages"]["collect"]
    assert record["from_recipe"] == str(source)
    assert record["fingerprint"] == lent["fingerprint"] and record["episodes"] == lent["episodes"]
    glances = Path("data", "collect", "glances.parquet")
    assert (mine / glances).stat().st_ino == (source / glances).stat().st_ino
    assert sorted(p.name for p in (out / "compliant_hand_table_ii").iterdir()) == [
        "finger_perturbations"
    ]
    result = run_cli("collect", str(iii), "--out", str(out), "--workers", "2")
    assert "is here; kept" in result.stderr
    assert json.loads((source / "manifest.json").read_text())["stages"]["collect"] == lent
    from typer.testing import CliRunner

    from insertctl.cli import app
    from insertctl.rundir import RunLock

    # a run of Table II holds its lock: its data could change under the links, none are made
    shutil.rmtree(mine / "data" / "collect")
    with RunLock(out, "compliant_hand_table_ii", "insertctl run elsewhere.yaml"):
        result = CliRunner().invoke(app, ["collect", str(iii), "--out", str(out), "--quiet"])
    assert result.exit_code == 2, result.output
    assert "compliant_hand_table_ii: another insertctl run is writing here" in result.stderr
    assert not (mine / "data" / "collect").exists()
    run_cli("collect", str(iii), "--out", str(out), "--quiet")
    assert (mine / glances).stat().st_ino == (source / glances).stat().st_ino
    run_cli("train", str(iii), "--out", str(out), "--workers", "2", "--quiet")
    tcn = json.loads((mine / "models" / "tcn.json").read_text())
    collected = pd.read_parquet(mine / glances)
    train = collected[(collected["split"] == "train")]
    firsts = {
        e for _, g in train.groupby("object_name") for e in sorted(g["episode_id"].unique())[:2]
    }
    assert set(tcn["validation_episodes"]) <= firsts
    taken = train[train["episode_id"].isin(firsts) & train["contact"] & ~train["inserted"]]
    assert tcn["n_train"] + tcn["n_val"] == len(taken) < len(train)
    # the data's fingerprint leaves this recipe's seed out; its models' carries it
    moved = ["eval", str(iii), "--out", str(out), "--quiet", "--set", "seed=9"]
    result = CliRunner().invoke(app, moved)
    assert result.exit_code != 0
    assert "tcn.json: trained with other settings (seed differ)" in result.stderr


SOURCED = {"from_recipe": "table_ii.yaml", "from_variant": "finger_perturbations"}


def test_a_models_weights_are_the_same_on_one_worker_and_on_two(tmp_path):
    """torch's CPU kernels add up in an order set by the thread count: a fit's threads come
    from its params, so --workers changes the train stage's wall time, not the weights."""
    import shutil

    path = tiny("table_iii", tmp_path)
    r = yaml.safe_load(path.read_text())
    r["train"]["models"] = [
        m | {"params": m["params"] | {"channels": 64, "epochs": 2}}
        for m in r["train"]["models"]
        if m.get("label") in ("tcn", "insertion_classifier")
    ]
    r["eval"]["baselines"] = []
    path.write_text(yaml.safe_dump(r, sort_keys=False))
    run_cli("collect", str(path), "--out", str(tmp_path / "one"), "--workers", "1", "--quiet")
    shutil.copytree(tmp_path / "one", tmp_path / "two")
    weights = {}
    for out, workers in (("one", "1"), ("two", "2")):
        run_cli("train", str(path), "--out", str(tmp_path / out), "--workers", workers, "--quiet")
        models = tmp_path / out / "compliant_hand_table_iii" / "models"
        weights[out] = [
            json.loads((models / f"{m}.json").read_text())["arrays_sha256"]
            for m in ("tcn", "insertion_classifier")
        ]
    assert weights["one"] == weights["two"]


def policy_levels(root) -> list:
    recipe = yaml.safe_load((root / "recipe.resolved.yaml").read_text())
    model = next(m for m in recipe["train"]["models"] if m.get("label") == "resrl_cl_policy")
    return model["params"]["curriculum"]["levels"]


def test_table_iii_runs_with_its_claims(tmp_path):
    out = tmp_path / "out"
    run_cli("run", str(tiny("table_iii", tmp_path)), "--out", str(out), "--workers", "2", "--quiet")
    tables = out / "compliant_hand_table_iii" / "tables"
    t = pd.read_csv(tables / "compliant_hand_table_iii.csv")
    controllers = ["sl", "dfc", "random", "rl", "resrl", "resrl_cl", "oracle", "oracle_tcn"]
    assert list(dict.fromkeys(t["controller"])) == controllers
    # the oracle rows say what they are, the noisy one at the TCN's own held-out error
    tcn = json.loads((out / "compliant_hand_table_iii" / "models" / "tcn.json").read_text())
    md = (tables / "compliant_hand_table_iii.md").read_text()
    assert "oracle: no noise, ended by ground truth" in md
    assert f"the held-out mean errors of tcn ({tcn['test']['pos_err_mm']:.2f} mm" in md
    assert {"success_lo_%", "success_hi_%", "false_positives", "false_negatives"} <= set(t)
    claims = pd.read_csv(tables / "claims.csv")
    assert list(claims["claim"]) == [
        "sl beats dfc in success", "dfc beats random in success",
        "resrl_cl has the highest success", "resrl_cl has the fewest glances",
        "resrl beats rl in success", "random has the lowest success",
    ]  # fmt: skip
    assert (tables / "insertion.csv").exists()  # the glance loop's own table beside it
    root = out / "compliant_hand_table_iii"
    assert (root / "figures" / "learning_curves.png").stat().st_size > 0
    assert (root / "figures" / "success_heatmap.png").stat().st_size > 0  # Fig. 7
    policy = json.loads((root / "models" / "resrl_cl_policy.json").read_text())
    assert [r["episode"] for r in policy["log"]] == [0, 1] and policy["log"][0]["frozen"]
    assert policy["prior"]["kp_mm_per_n"] and policy["log"][0]["level"] == 1
    # the bootstrap: every training object in equal share, both residual choices measured
    # on held-out glances (the recipe's, sl_minus_prior, keeps its weights)
    counts = set(policy["bootstrap_objects"].values())
    assert len(policy["bootstrap_objects"]) >= 2 and len(counts) == 1
    assert set(policy["bootstrap_heldout_gap_to_sl_mm"]) == {"zero", "sl_minus_prior"}
    rl = json.loads((root / "models" / "rl_policy.json").read_text())
    assert set(rl["bootstrap_heldout_gap_to_sl_mm"]) == {"bootstrapped"}
    assert policy["curriculum_levels"] == {
        "reached": 1,
        "of": len(policy_levels(root)),
        "episodes_per_level": {"1": 2},
    }
    assert "resrl_cl_policy: bootstrapped from SL" in md and "curriculum level 1 of" in md


def test_tables_iv_and_v_evaluate_the_models_of_table_iii(tmp_path):
    """Table IV's command runs Table III's collect and train first (train.from_recipe) and
    evaluates its SL and ResRL + CL policies on novel objects; Table V's then finds them
    finished and uses them as they are."""
    out = tmp_path / "out"
    tiny("table_iii", tmp_path)  # the recipe named by train.from_recipe, beside them
    iv = tiny("table_iv", tmp_path, objects=("gum_box", "wire_roll"))
    run_cli("run", str(iv), "--out", str(out), "--workers", "2", "--quiet")
    upstream = out / "compliant_hand_table_iii"
    trained = json.loads((upstream / "manifest.json").read_text())["stages"]
    assert set(trained) == {"collect", "train"}  # and no eval: only what Table IV needs
    root = out / "compliant_hand_table_iv"
    t = pd.read_csv(root / "tables" / "compliant_hand_table_iv.csv")
    assert list(dict.fromkeys(t["controller"])) == ["sl", "resrl_cl", "oracle", "oracle_tcn"]
    assert list(dict.fromkeys(t["object"])) == ["gum_box", "wire_roll", "all"]
    cells = t.set_index(["controller", "object"])
    assert "(paper 77 %)" in cells["success"]["sl", "gum_box"]
    assert "(paper 93 %)" in cells["success"]["resrl_cl", "gum_box"]
    assert {"insertion_time_s", "insertion_time_s_lo", "paper_insertion_time_s"} <= set(t)
    assert cells["paper_insertion_time_s"]["sl", "all"] == 47.6
    claims = pd.read_csv(root / "tables" / "claims.csv")
    assert list(claims["claim"]) == [
        "resrl_cl beats sl in success", "resrl_cl is lower than sl in insertion time",
    ]  # fmt: skip
    manifest = json.loads((root / "manifest.json").read_text())
    assert manifest["stages"]["train"]["from_recipe"] == str(upstream)
    policy = root / "models" / "resrl_cl_policy.npz"  # linked, not trained again
    assert policy.stat().st_ino == (upstream / "models" / "resrl_cl_policy.npz").stat().st_ino

    v = tiny("table_v", tmp_path)
    run_cli("run", str(v), "--out", str(out), "--workers", "2", "--quiet")
    again = json.loads((upstream / "manifest.json").read_text())["stages"]
    assert again == trained  # Table III's stages did not run again
    t = pd.read_csv(out / "compliant_hand_table_v" / "tables" / "compliant_hand_table_v.csv")
    assert list(dict.fromkeys(t["controller"])) == ["sl", "resrl_cl", "oracle", "oracle_tcn"]
    assert "(paper 87 %)" in t.set_index(["controller", "object"])["success"]["sl", "cylinder"]
    episodes = pd.read_parquet(
        out / "compliant_hand_table_v" / "data" / "eval" / "episodes.parquet"
    )
    tilt = np.hypot(episodes["init_roll_deg"], episodes["init_pitch_deg"])
    assert (tilt > 0.5).mean() > 0.5 and tilt.max() <= 10 * 2**0.5 + 1e-6  # the induced tilt


def test_in_grasp_tilt_is_measured_from_the_tilt_the_grasp_was_given(tmp_path):
    """Each contact glance's loaded in-grasp tilt counts against the tilt its episode's grasp
    was set to (uncertainty.roll_pitch_deg), so the first contact glance is not 0 by
    construction, and glances that never met the surface are left out."""
    from types import SimpleNamespace

    from insertctl.report.compliant_hand import in_grasp_tilt

    stage = tmp_path / "collect"
    stage.mkdir()
    glances = pd.DataFrame({
        "episode_id": [0, 0, 1, 1],
        "contact": [True, False, True, True],
        "grasp_roll_deg": [3.0, 40.0, 5.0, 5.0],
        "grasp_pitch_deg": [4.0, 0.0, 2.0, 10.0],
        "explore_tilt_deg": [1.0, 9.0, 2.0, 3.0],
    })  # fmt: skip
    glances.to_parquet(stage / "glances.parquet")
    pd.DataFrame(
        {"episode_id": [0, 1], "init_roll_deg": [0.0, 5.0], "init_pitch_deg": [0.0, 2.0]}
    ).to_parquet(stage / "episodes.parquet")
    ctx = SimpleNamespace(
        rows_path=lambda s: tmp_path / s / "glances.parquet",
        episodes_path=lambda s: tmp_path / s / "episodes.parquet",
    )
    tilt = in_grasp_tilt(ctx)  # per contact glance: 5 (3-4-5), 0, 8
    assert tilt["tilt_median_deg"] == 5.0
    assert np.isclose(tilt["tilt_p90_deg"], np.percentile([5.0, 0.0, 8.0], 90))
    # the exploration's further turn, over the same contact glances
    assert tilt["explore_tilt_median_deg"] == 2.0
    assert np.isclose(tilt["explore_tilt_p90_deg"], np.percentile([1.0, 2.0, 3.0], 90))


def test_table_iis_collection_gives_the_training_objects_their_held_out_episodes_and_the_novel_ones_theirs():
    from insertctl.recipe.loader import load_variant
    from insertctl.stages import stage_tasks

    def trials(*overrides):
        loaded = load_variant(
            ROOT / "recipes" / "compliant_hand" / "table_ii.yaml", None, overrides
        )
        out = {}
        for t in stage_tasks(loaded, "collect")[0]:
            out.setdefault(t.object_name, []).append(t.trial)
        return loaded.recipe.collect, out

    c, got = trials()
    assert (c.episodes_per_object, c.test_episodes_per_object, c.test_object_episodes) == (
        76,
        14,
        8,
    )
    assert sorted(got) == sorted(c.test_objects + ["cylinder", "hex_prism", "elliptical_cylinder", "square_prism", "cuboid"])  # fmt: skip
    for name, seen in got.items():  # held-out trials follow the training ones: their own seeds
        assert seen == (list(range(76, 84)) if name in c.test_objects else list(range(90)))
    # unset, the novel objects get as many held-out episodes as the training objects, as before
    c, got = trials("collect.test_object_episodes=null")
    assert all(got[name] == list(range(76, 90)) for name in c.test_objects)


def test_a_novel_objects_episode_count_at_its_default_leaves_earlier_runs_fingerprints_as_they_were():
    from insertctl.recipe.loader import load_variant
    from insertctl.stages import Context

    hand = ROOT / "recipes" / "compliant_hand"
    run = ROOT / "results" / "compliant_hand_table_iii" / "manifest.json"
    committed = json.loads(run.read_text())["stages"]["collect"]["fingerprint"]

    def collect(recipe, variant, *overrides):
        loaded = load_variant(hand / recipe, variant, overrides)
        return Context(loaded, Path("unused"), 1, False, True).fingerprint("collect")

    # Table III's glances are Table II's finger perturbations' (collect.from_recipe)
    assert collect("table_iii.yaml", None) == committed
    fp = ("table_ii.yaml", "finger_perturbations")
    assert collect(*fp) == committed
    assert collect(*fp, "collect.test_object_episodes=3") != committed
    # a recipe that leaves it at its default keeps the fingerprint it had before the field
    quick = json.loads((ROOT / "results" / "quickstart" / "manifest.json").read_text())
    assert collect("../quickstart.yaml", None) == quick["stages"]["collect"]["fingerprint"]
    assert (
        collect("../quickstart.yaml", None, "collect.test_object_episodes=null")
        == (quick["stages"]["collect"]["fingerprint"])
    )


def test_the_train_stages_fingerprints_are_the_committed_runs():
    """A changed default of a model's params changes the train stage's fingerprint, and
    `--resume` would then fit the committed runs' models again."""
    from insertctl.recipe.loader import load_variant
    from insertctl.stages import Context, _hash

    for name, variant in (("table_iii", None), ("table_ii", "arm_tilts")):
        loaded = load_variant(ROOT / "recipes" / "compliant_hand" / f"{name}.yaml", variant, [])
        run = ROOT / "results" / f"compliant_hand_{name}" / (variant or "") / "manifest.json"
        committed = json.loads(run.read_text())["stages"]["train"]["fingerprint"]
        ctx = Context(loaded, Path("unused"), 1, False, True)
        assert _hash(ctx.train_settings()) == committed, name


def test_the_hand_study_joins_one_row_per_setting_from_each_settings_tables(tmp_path):
    """hand_study_join: a setting's row takes its localisation, pooled SL success, invalid
    count and in-grasp tilts (under the push-down and during the exploration) from the
    setting's own tables; a setting whose glances lack the explore tilt shows none."""
    from types import SimpleNamespace

    from insertctl.report.compliant_hand import hand_study_join

    def setting(name, hand, primitive, pos, success, invalid, explore, oracles=False):
        tables = tmp_path / name / "tables"
        tables.mkdir(parents=True)
        rows = {
            "controller": ["sl", "sl"], "object": ["cylinder", "all"],
            "success": ["x", success], "success_%": [0.0, 10.0], "invalid": [0, invalid],
        }  # fmt: skip
        if oracles:  # the ceilings' rows come first: the SL row is found by its label
            rows = {k: [*v] for k, v in rows.items()}
            for label, cell in (("oracle", "100 % [98, 100]"), ("oracle_tcn", "40 % [32, 48]")):
                for key, value in zip(rows, (label, "all", cell, 50.0, 0), strict=True):
                    rows[key].insert(0, value)
        pd.DataFrame(rows).to_csv(tables / "compliant_hand_hand_study.csv", index=False)
        summary = {"hand": hand, "primitive": primitive, "loc_pos_err_mm": pos,
                   "tilt_median_deg": 1.5, "tilt_p90_deg": 4.0}  # fmt: skip
        if explore is not None:
            summary |= {"explore_tilt_median_deg": explore, "explore_tilt_p90_deg": 2 * explore}
        pd.DataFrame([summary]).to_csv(tables / "summary.csv", index=False)
        return SimpleNamespace(variant=name, run=SimpleNamespace(tables=tables))

    out = tmp_path / "out"
    parent_tables = out / "compliant_hand_hand_study" / "tables"
    parent_tables.mkdir(parents=True)
    parent = SimpleNamespace(
        run=SimpleNamespace(tables=parent_tables, root=parent_tables.parent),
        recipe=SimpleNamespace(name="compliant_hand_hand_study", description="d",
                               report=SimpleNamespace(reference="compliant_hand_hand_study")),
        loaded=SimpleNamespace(path=ROOT / "recipes" / "compliant_hand" / "hand_study.yaml"),
    )  # fmt: skip
    # the capture bench's radii beside them, per object (None: not even from the centre)
    (out / "bench").mkdir()
    bench = {f"{v}:{o}": {"recipe": "recipes/compliant_hand/hand_study.yaml", "variant": v, "object": o,
                          "capture_radius_mm": r}
             for v, o, r in (("seated_finger_perturbations", "cylinder", 1.0),
                             ("seated_finger_perturbations", "hex_prism", None),
                             ("seated_finger_perturbations", "cuboid", 0.5))}  # fmt: skip
    bench["table_iii:cylinder"] = {"recipe": "recipes/compliant_hand/table_iii.yaml", "variant": None, "capture_radius_mm": 5.0}  # fmt: skip
    doc = {"code": {"commit": "abcdef0123"}, "kinds": {"glance_loop": bench}}
    (out / "bench" / "capture.json").write_text(json.dumps(doc))
    variants = [
        setting("rigid_vertical_press", "rigid_holder", "vertical_press", 7.4, "9 % [6, 15]", 0, None),
        setting("seated_finger_perturbations", "model_o", "finger_perturbations", 7.6, "12 % [8, 18]", 1, 3.0, oracles=True),
    ]  # fmt: skip
    table = hand_study_join(parent, variants).set_index("setting")
    assert list(table.index) == ["rigid_vertical_press", "seated_finger_perturbations"]
    row = table.loc["seated_finger_perturbations"]
    assert (row["hand"], row["primitive"], row["pos_err_mm"]) == ("model_o", "finger_perturbations", 7.6)  # fmt: skip
    assert (row["sl_success"], row["invalid"]) == ("12 % [8, 18]", 1)
    assert (row["explore_tilt_median_deg"], row["explore_tilt_p90_deg"]) == (3.0, 6.0)
    assert np.isnan(table.loc["rigid_vertical_press", "explore_tilt_median_deg"])
    # the ceilings beside SL, where the setting ran them; none where it did not
    assert (row["oracle_success"], row["oracle_tcn_success"]) == (
        "100 % [98, 100]",
        "40 % [32, 48]",
    )
    assert pd.isna(table.loc["rigid_vertical_press", "oracle_success"])
    assert (row["capture_min_mm"], row["capture_max_mm"]) == (0.0, 1.0)
    assert pd.isna(table.loc["rigid_vertical_press", "capture_min_mm"])  # not measured
    md = (parent_tables / "compliant_hand_hand_study.md").read_text()
    assert "capture bench's radius (`python -m insertctl.bench.capture`, at abcdef0" in md
    assert "oracle_success, oracle_tcn_success: not in the paper" in md
    assert "| seated_finger_perturbations | model_o | finger_perturbations |" in md
