"""The tactile_insertion kind (tactile paper V-C, Table II): pivot, grasp at a vision estimate,
push, regrasp, tactile correction, insertion; variants per setting and clearance."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
import yaml

from tests.conftest import ROOT, run_cli, write_recipe

TABLE_II = ROOT / "recipes" / "tactile" / "table_ii.yaml"


def tiny_table_ii(variants=("vertical_1.0", "tilted_2.0"), trials: int = 1) -> dict:
    """The committed Table II recipe, cut down: two variants, a one-layer pose model trained
    two epochs on 3 × 6 pairs, `trials` trials per peg and method."""
    data = yaml.safe_load(TABLE_II.read_text())
    data["name"] = "tiny_t2"
    data["kind"]["params"]["data"]["pairs_per_episode"] = 6
    data["collect"]["episodes_per_object"] = 3
    data["eval"]["episodes_per_object"] = trials
    data["train"]["models"][0]["params"].update(validation_episodes=1, epochs=2, dim=16, depth=1, heads=2)  # fmt: skip
    data["variants"] = {k: v for k, v in data["variants"].items() if k in variants}
    return data


def test_a_tiny_table_ii_runs_every_stage_and_joins_its_variants(tmp_path):
    data = tiny_table_ii()
    recipe = write_recipe(tmp_path / "t2.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet")
    root = tmp_path / "out" / "tiny_t2"
    # the pose data and model are made once: the tilted variant reuses them
    stages = json.loads((root / "tilted_2.0" / "manifest.json").read_text())["stages"]
    assert stages["collect"]["reused_from"] == "vertical_1.0"
    assert stages["train"]["reused_from"] == "vertical_1.0"
    vertical = pd.read_parquet(root / "vertical_1.0" / "data" / "eval" / "episodes.parquet")
    tilted = pd.read_parquet(root / "tilted_2.0" / "data" / "eval" / "episodes.parquet")
    hover = ["vis_tac_hover"]
    assert list(vertical["controller"].unique()) == ["vis", "vis_tac", *hover, "oracle", "oracle_hover"]  # fmt: skip
    assert list(tilted["controller"].unique()) == ["vis", "vis_tac", *hover, "regrasp", "oracle", "oracle_hover"]  # fmt: skip
    assert set(vertical["clearance_mm"]) == {1.0} and set(tilted["clearance_mm"]) == {2.0}
    assert vertical["pivot_upright"].all()  # every trial starts with the pivot
    ok = tilted[~tilted["invalid"] & (tilted["failure"] != "grasp")]
    assert len(ok) >= 6 and (ok["push_deg"].abs() > 5).all()  # the push turned the peg in hand
    regrasped = ok[ok["controller"] == "regrasp"].dropna(subset=["in_hand_dtheta_deg"])
    # placed and grasped again: the push's turn is (mostly) undone
    assert (regrasped["in_hand_dtheta_deg"].abs() < 0.5 * regrasped["push_deg"].abs()).all()
    # Vis believes the peg sits centred; Vis + Tac reads an estimate from the pads
    held = vertical[vertical["failure"] != "grasp"]
    assert len(held) >= 4
    assert (held[held["controller"] == "vis"]["est_dx_mm"] == 0).all()
    assert (held[held["controller"] == "vis_tac"]["est_dx_mm"] != 0).all()
    # the oracle's estimate is the true in-hand pose (no noise in the recipe)
    oracle = held[held["controller"] == "oracle"].dropna(subset=["in_hand_dx_mm"])
    assert len(oracle) >= 2 and set(oracle["method"]) == {"oracle"}
    for c in ("dx_mm", "dz_mm"):
        assert np.allclose(oracle[f"est_{c}"], oracle[f"in_hand_{c}"])
    assert np.allclose(oracle["est_dtheta_deg"], oracle["in_hand_dtheta_deg"])
    table = pd.read_csv(root / "tables" / "tactile_table_ii.csv")
    assert list(table["peg"]) == ["S", "M", "L"] * 2
    assert "tilted regrasp" in table.columns and "paper tilted regrasp" in table.columns
    assert table.loc[0, "paper vertical vis_tac"] == "10/10"
    assert set(table["vertical vis"].dropna()) <= {"0/1", "1/1"}
    claims = pd.read_csv(root / "tables" / "claims.csv")
    assert len(claims) == 18 + 9 + 1
    checked = claims[claims["reproduced"] != "not checked"]
    assert len(checked) == 3 + 3 + 3 + 1  # the cells of the two variants run, and the L claim
    assert "vertical oracle" in table.columns and "tilted oracle" in table.columns
    # the columns not in the paper come after the paper's, each setting's with its own
    columns = [c for c in table.columns if c.startswith(("vertical ", "tilted "))]
    assert columns.index("vertical oracle_hover") < columns.index("tilted vis")
    assert columns[-1] == "tilted oracle_hover_95ci_%" or "tilted oracle_hover" in columns
    # the trials say how far the carry moved the peg in the hand, and its tilt out of the pads
    assert ok["hover_dtheta_deg"].notna().all() and ok["hover_tilt_out_deg"].notna().all()
    own = pd.read_csv(root / "tilted_2.0" / "tables" / "tactile_table_ii.csv")
    assert {"carry_turn_deg", "carry_shift_mm", "tilt_out_deg", "failed_tilted_out"} <= set(
        own.columns
    )
    md = (root / "tables" / "tactile_table_ii.md").read_text()
    assert md.count("/10") >= 6 and "oracle (not in the paper, a ceiling)" in md
    assert (root / "figures" / "pivot.png").stat().st_size > 10_000  # the paper's Fig. 4


def test_trials_are_the_same_for_every_method(tmp_path):
    """Vision errors and the push depend on the trial, not the method: each method meets the
    same in-hand error after the grasp."""
    data = tiny_table_ii(variants=("tilted_2.0",), trials=1)
    data["scene"]["objects"] = ["tactile_peg_m"]
    data["collect"]["objects"] = ["tactile_peg_m"]
    recipe = write_recipe(tmp_path / "t2.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1")
    ev = pd.read_parquet(tmp_path / "out" / "tiny_t2" / "tilted_2.0" / "data" / "eval" / "episodes.parquet")  # fmt: skip
    for col in ("grasp_dx_mm", "grasp_dz_mm", "grasp_dtheta_deg", "push_deg"):
        assert ev[col].nunique() == 1, col


def test_a_vision_error_becomes_the_in_hand_error_and_the_estimate_corrects_it():
    """On the rig alone: a grasp with the gripper turned 6° from the peg leaves the peg turned
    about 6° in the hand; inserting with the true in-hand pose as the belief goes in at 1 mm
    clearance, with a belief 8° off it does not."""
    from insertctl.planner.pivot import plan_pivot
    from insertctl.recipe.loader import load_variants, typed
    from insertctl.scene.client import BulletClient
    from insertctl.scene.insertion_rig import InsertionRig

    loaded = dict(load_variants(TABLE_II))["vertical_1.0"]
    recipe = typed(loaded.recipe)
    with BulletClient() as c:
        spec = loaded.objects["tactile_peg_m"]
        rig = InsertionRig(recipe, spec, c, plan_pivot(spec, recipe.kind.params.pivot))
        results, forces = [], []
        for belief_off in (0.0, 8.0):
            rig.reset()
            run = rig.pivot.run(rig.plan, rig.dt, restore=False)
            assert run.upright
            c.resetBasePositionAndOrientation(rig.pivot.finger, [0.35, 0.25, 0.01], [0, 0, 0, 1])
            peg = rig.peg_state()
            rig.grasp_at(peg.centre, peg.tilt + math.radians(6.0))
            v = rig.gripper.pad_views(rig.peg)[0]
            assert math.degrees(v.theta_rad) == pytest.approx(-6.0, abs=1.5)
            belief = (v.u_mm, v.v_mm, math.degrees(v.theta_rad) + belief_off)
            inserted, _, _, ft = rig.insert(belief, np.random.default_rng(0))
            results.append(inserted)
            # the wrist's F/T sensor feels the rim: a jammed peg presses with at most the force
            # limit plus the weight the wrist no longer carries (palm, fingers, peg)
            weight = (0.3 + 2 * 0.06 + 0.025) * 9.81
            assert (
                0 < ft["contact_force_peak_n"] <= recipe.kind.params.insert_force_n + weight + 0.5
            )
            forces.append(ft["contact_force_peak_n"])
    assert results == [True, False]
    assert forces[1] > forces[0]  # the jammed one pushed harder


def test_the_vision_error_has_the_recipes_spread():
    from insertctl.episodes.params import TactileInsertionParams
    from insertctl.episodes.tactile_insertion import vision_error

    p = TactileInsertionParams(vision_pos_std_mm=1.0, vision_angle_std_deg=1.5)
    rng = np.random.default_rng(0)
    draws = np.array([vision_error(rng, p) for _ in range(4000)])
    np.testing.assert_allclose(draws[:, :3].std(axis=0), 1e-3, rtol=0.05)
    assert draws[:, 3].std() == pytest.approx(math.radians(1.5), rel=0.05)
    assert np.abs(draws.mean(axis=0)[:3]).max() < 1e-4


def test_a_trial_does_not_depend_on_the_trials_its_worker_ran_before():
    """Workers run different trials before a given one (1 worker or many): each trial starts
    from a world built anew (Bullet's restoreState keeps contact caches), so it is the same."""
    from insertctl.controller.tactile import InsertionMethod
    from insertctl.episodes.tactile_insertion import TactileInsertionWorker
    from insertctl.episodes.task import EpisodeTask
    from insertctl.recipe.loader import load_variants, typed

    class Centred:
        def estimate(self, images):
            return np.zeros((len(images), 3))

    loaded = dict(load_variants(TABLE_II))["tilted_1.0"]
    recipe = typed(loaded.recipe)
    methods = [("vis", InsertionMethod("vis")),
               ("regrasp", InsertionMethod("regrasp", Centred(), regrasp=True))]  # fmt: skip

    def run(order):
        worker = TactileInsertionWorker(recipe, loaded.objects, [], {})
        worker.built = methods
        try:
            return [worker.run(EpisodeTask("eval", t, "tactile_peg_m", 1, t, ci))[0] for t, ci in order][-1]  # fmt: skip
        finally:
            worker.close()

    alone = run([(1, 0)])
    after = run([(0, 1), (1, 0)])  # a regrasp trial first: the longest, with a release
    keys = ("pivot_tilt_deg", "grasp_dx_mm", "grasp_dtheta_deg", "push_deg", "in_hand_dx_mm", "depth_mm", "success")  # fmt: skip
    assert {k: alone.get(k) for k in keys} == {k: after.get(k) for k in keys}


@pytest.mark.parametrize("read_at", ["grasp", "hover"])
def test_a_method_reading_at_the_hover_reads_the_pose_there_and_corrects_before_descending(
    read_at,
):
    """`read_at: hover`: the pose is read again over the hole, after the turn and the carry,
    and the wrist corrects to it; the trial logs the true in-hand pose at the hover either way
    (what the carry did to the grasp), and the second read as its own row. The noiseless
    oracle's second read is the truth at the hover."""
    from insertctl.controller.params import PoseOracleParams
    from insertctl.controller.tactile import PoseOracle
    from insertctl.episodes.tactile_insertion import TactileInsertionWorker
    from insertctl.episodes.task import EpisodeTask
    from insertctl.recipe.loader import load_variant

    loaded = load_variant(TABLE_II, "vertical_2.0")
    worker = TactileInsertionWorker(loaded.recipe, loaded.objects, [], {})
    worker.built = [("oracle", PoseOracle(PoseOracleParams(read_at=read_at)))]
    index = list(loaded.objects).index("tactile_peg_m")
    try:
        record, rows = worker.trial(EpisodeTask("eval", 0, "tactile_peg_m", index, 0, 0))
    finally:
        worker.close()
    assert not record["invalid"] and record["failure"] != "grasp"
    for c in ("dx_mm", "dz_mm", "dtheta_deg"):
        assert math.isfinite(record[f"hover_{c}"])
    assert [r["phase"] for r in rows] == (["insert", "hover"] if read_at == "hover" else ["insert"])
    if read_at == "hover":
        hover = rows[1]
        for c in ("dx_mm", "dz_mm", "dtheta_deg"):
            assert record[f"hover_est_{c}"] == hover[f"est_{c}"] == hover[f"true_{c}"]
            assert hover[f"true_{c}"] == pytest.approx(record[f"hover_{c}"], abs=1e-3)
    else:
        assert "hover_est_dx_mm" not in record
