"""The collaborative paper as an episode kind: its recipes run every stage, bad recipes are
refused, episodes are reset by seed, and the report's intervals and claims check."""

from __future__ import annotations

import copy
import json

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from insertctl.cli import app
from tests.conftest import ROOT, run_cli, write_recipe

runner = CliRunner()
TABLES = {
    "table_i": ROOT / "recipes" / "collaborative" / "table_i.yaml",
    "table_ii": ROOT / "recipes" / "collaborative" / "table_ii.yaml",
}


def tiny_of(table: str, trials: int = 1) -> dict:
    """The committed recipe of a table, cut down: 2 demonstrations per pair, `trials` eval
    trials per scheme, 2.5 s per trial, tilts of at most 4°."""
    data = yaml.safe_load(TABLES[table].read_text())
    data["name"] = f"tiny_{table}"
    p = data["kind"]["params"]
    p.update(trial_s=2.5, eval_grid=[trials, 1])
    p["perturbation_deg"] = p["eval_range_deg"] = 4
    data["collect"]["episodes_per_object"] = 2
    data["eval"]["episodes_per_object"] = trials
    for m in data["train"]["models"]:
        # 2.5 s demonstrations seldom complete: the tiny GMMs take the failed ones too
        m.setdefault("params", {}).update(k_max=2, completed_only=False, demonstrations=None)
    return data


@pytest.mark.parametrize("table", ["table_i", "table_ii"])
def test_a_tiny_recipe_of_each_table_runs_every_stage(tmp_path, table):
    data = tiny_of(table)
    recipe = write_recipe(tmp_path / f"{table}.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet")
    root = tmp_path / "out" / data["name"]
    reference = data["report"]["reference"]
    demos = pd.read_parquet(root / "data" / "collect" / "samples.parquet")
    assert list(demos.columns[4:]) == [
        "t_s", "f_x_n", "f_y_n", "f_z_n", "t_x_nm", "t_y_nm", "t_z_nm",
        "w_x_rad_s", "w_y_rad_s", "w_z_rad_s", "e_x_rad", "e_y_rad", "e_z_rad", "episode_success",
    ]  # fmt: skip
    assert np.allclose(np.diff(demos[demos["episode_id"] == 0]["t_s"]), 0.01)  # 100 Hz
    episodes = pd.read_parquet(root / "data" / "eval" / "episodes.parquet")
    labels = [data["controller"]["label"], *(b["label"] for b in data["eval"]["baselines"])]
    assert list(dict.fromkeys(episodes["controller"])) == labels
    assert set(episodes["object_name"]) == set(
        data["eval"].get("objects", data["scene"]["objects"])
    )
    out = pd.read_csv(root / "tables" / f"{reference}.csv")
    assert list(out["scheme"]) == labels
    assert {"success_95ci_%", "paper_success_%", "time_s", "force_n", "torque_nm"} <= set(
        out.columns
    )
    # the oracle's row is not in the paper: no paper values, a note, left out of the claims
    oracle = out[out["scheme"] == "oracle"].iloc[0]
    assert oracle["paper_success_%"] == "–"
    assert (
        "oracle: not in the paper, a ceiling" in (root / "tables" / f"{reference}.md").read_text()
    )
    claims = pd.read_csv(root / "tables" / "claims.csv")
    assert len(claims) == {"table_i": 5, "table_ii": 1}[table]
    assert not claims["evidence"].str.contains("oracle").any()
    assert set(claims["reproduced"]) <= {"yes", "no"}
    assert "## Claims" in (root / "tables" / f"{reference}.md").read_text()
    for figure in ("forces.png", "wrench_states.png", "bic.png"):
        assert (root / "figures" / figure).stat().st_size > 1000
    for m in data["train"]["models"]:
        model = json.loads((root / "models" / f"{m.get('label', m['name'])}.json").read_text())
        assert model["k"] in (1, 2) and len(model["bic"]["bic"]) == 2
        assert model["objects"] == sorted(m["params"].get("objects", data["scene"]["objects"]))


BAD = [
    ("scheme in a glance recipe", None, {"controller": {"name": "gmr"}},
     "controller.name: controller 'gmr' does not fit episode kind 'glance_loop'"),
    ("glance robot", "table_i", {"scene.robot": {"name": "floating"}},
     "scene.robot.name: robot 'floating' lacks torque_controlled, which episode kind 'collaborative' needs"),
    ("unknown scheme", "table_i", {"controller": {"name": "F"}},
     "controller.name: unknown controller 'F'; valid for episode kind 'collaborative': axis_oracle, gaussian, gmm_sample, gmr, no_correction, teacher, uniform"),
    ("square peg", "table_i", {"scene.objects": ["cuboid"], "scene.hole": {}},
     "scene.objects.0: 'cuboid' is a box; episode kind 'collaborative' holds cylinder pegs"),
    ("teacher in eval", "table_i", {"controller": {"name": "teacher"}},
     "controller.name: controller 'teacher' drives the collect stage only"),
    ("scheme collecting", "table_i", {"collect.policy": {"name": "gmr"}},
     "collect.policy.name: controller 'gmr' drives the eval stage only"),
    ("glance section", "table_i", {"glance": {"name": "vertical_press"}},
     "glance: not read by episode kind 'collaborative'; remove it"),
    ("eval object not in the scene", "table_i", {"eval.objects": ["wooden_peg"]},
     "eval.objects.0: 'wooden_peg' is not among scene.objects"),
    ("control rate", "table_i", {"kind.params.control_hz": 70},
     "kind.params.control_hz: the physics rate (1 / physics.timestep_s) must be a whole multiple of it"),
    ("two schemes one label", "table_i", {"eval.baselines": [{"name": "gmr", "label": "D"}]},
     "eval.baselines.0.name: 'D' is already evaluated"),
    ("model of no one", "table_i", {"controller": {"name": "gmr", "params": {"model": "gmm_x"}}},
     "controller.params: needs model 'gmm_x'"),
    ("sensor rate", "table_i", {"scene.ft_sensor": {"rate_hz": 50}},
     "scene.ft_sensor.rate_hz: the collaborative kind samples the wrist sensor at kind.params.control_hz (100)"),
    ("unknown kind", "table_i", {"kind": {"name": "fluid"}},
     "kind.name: unknown episode kind 'fluid'; valid: collaborative, glance_loop"),
]  # fmt: skip


@pytest.mark.parametrize("label,table,changes,expected", BAD, ids=[b[0] for b in BAD])
def test_a_part_that_does_not_fit_the_kind_is_refused(tmp_path, label, table, changes, expected):
    from tests.conftest import TINY

    data = copy.deepcopy(TINY) if table is None else yaml.safe_load(TABLES[table].read_text())
    for dotted, value in changes.items():
        node, keys = data, dotted.split(".")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    path = write_recipe(tmp_path / "bad.yaml", data)
    result = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    assert result.exit_code == 2, result.output
    assert expected in result.stderr
    assert not (tmp_path / "out").exists()


def test_episodes_are_reset_by_seed_in_a_reused_worker():
    """A worker that ran other episodes first gives the numbers of a fresh one."""
    import tempfile
    from pathlib import Path

    from insertctl.episodes.task import EpisodeTask
    from insertctl.recipe.loader import load_recipe
    from insertctl.runner.worker import Worker, WorkerSpec

    data = tiny_of("table_i")
    data["kind"]["params"].update(trial_s=1.0)
    with tempfile.TemporaryDirectory() as d:
        loaded = load_recipe(write_recipe(Path(d) / "r.yaml", data))
    spec = WorkerSpec.of(loaded, [loaded.recipe.collect.policy], {})
    first = EpisodeTask("collect", 0, "steel_peg", 0, 0, 0)
    second = EpisodeTask("collect", 1, "steel_peg", 0, 1, 0)
    reused = Worker(spec)
    try:
        a1 = reused.run(first)
        reused.run(second)
        a2 = reused.run(first)
    finally:
        reused.close()
    assert a1[0] == a2[0]
    pd.testing.assert_frame_equal(pd.DataFrame(a1[1]), pd.DataFrame(a2[1]))
    assert a1[0]["sim_time_s"] > 2 and len(a1[1]) > 10


def test_the_wrist_sensor_averages_the_steps_of_a_sample_and_adds_the_recipes_noise():
    """At rest the reading is the peg's weight; noise as the recipe sets it, seeded."""
    from insertctl.episodes.collaborative import CollaborativeWorker
    from insertctl.recipe.loader import load_recipe, typed

    loaded = load_recipe(TABLES["table_i"])
    typed(loaded.recipe)
    worker = CollaborativeWorker(loaded.recipe, loaded.objects, [], {})
    try:
        scene, state = worker.scene_for("steel_peg")
        readings = []
        for seed in (1, 1, 2):
            scene.reset(state)
            scene.sensor_rng = np.random.default_rng(seed)
            scene.advance(900)  # 3 s to settle
            scene.wrench()
            readings.append(np.array([(scene.advance(3), scene.wrench())[1] for _ in range(300)]))
    finally:
        worker.close()
    weight = 9.81 * loaded.objects["steel_peg"].mass_g * 1e-3
    noise = loaded.recipe.scene.ft_sensor
    assert readings[0][:, 2].mean() == pytest.approx(-weight, abs=0.01)
    assert readings[0][:, :3].std(axis=0) == pytest.approx([noise.force_noise_n] * 3, rel=0.2)
    np.testing.assert_array_equal(readings[0], readings[1])  # same seed, same noise
    assert not np.array_equal(readings[0], readings[2])


def test_eval_tilts_lie_on_an_equally_spaced_grid():
    from insertctl.episodes.collaborative import grid_tilt

    points = [grid_tilt(k, (5, 10), 20.0) for k in range(50)]
    assert len(set(points)) == 50
    xs, ys = sorted({p[0] for p in points}), sorted({p[1] for p in points})
    np.testing.assert_allclose(xs, np.linspace(-20, 20, 5))
    np.testing.assert_allclose(ys, np.linspace(-20, 20, 10))
    assert grid_tilt(50, (5, 10), 20.0) == points[0]
    assert grid_tilt(3, (1, 1), 20.0) == (0.0, 0.0)


def test_claims_check_says_holds_not_and_whether_intervals_are_apart():
    from insertctl.report.claims import Beats, Best, check

    table = pd.DataFrame(
        {"successes": [45, 10, 12], "trials": [50] * 3, "time_s": [8.0, 17.0, 9.5]},
        index=["D", "A", "E"],
    )
    table["success_%"] = 100 * table["successes"] / table["trials"]
    out = check(
        [Best("success_%", "D"), Best("time_s", "D", higher=False), Beats("success_%", "A", "E"),
         Beats("success_%", "E", "A"), Beats("success_%", "C", "A")],
        table,
    )  # fmt: skip
    assert list(out["reproduced"]) == ["yes", "yes", "no", "yes", "not checked"]
    assert list(out["apart_95"]) == ["yes", "–", "no", "no", "–"]
    assert out["claim"][0] == "D has the highest success"
    assert out["claim"][1] == "D has the shortest completion time"


def test_claims_check_says_against_when_the_intervals_are_apart_the_other_way():
    from insertctl.report.claims import AtLeast, Best, check

    table = pd.DataFrame(
        {"successes": [5, 45, 20], "trials": [50] * 3, "pos_err_mm": [9.0, 6.8, 7.0]},
        index=["F", "T", "V"],
    )
    table["success_%"] = 100 * table["successes"] / table["trials"]
    table["pos_err_mm_lo"] = table["pos_err_mm"] - 0.4
    table["pos_err_mm_hi"] = table["pos_err_mm"] + 0.4
    table.loc["clf", ["accuracy_%", "accuracy_%_lo", "accuracy_%_hi"]] = (11.0, 8.0, 15.0)
    table.loc["clf2", ["accuracy_%", "accuracy_%_lo", "accuracy_%_hi"]] = (99.0, 97.0, 99.5)
    table.loc["clf3", ["accuracy_%", "accuracy_%_lo", "accuracy_%_hi"]] = (96.0, 93.0, 98.0)
    out = check(
        [Best("success_%", "F", among=("F", "T", "V")),  # T clearly higher: against
         Best("pos_err_mm", "F", higher=False, among=("F", "T", "V")),  # apart, other way
         Best("pos_err_mm", "T", higher=False, among=("F", "T", "V")),  # V overlaps T: no
         Best("success_%", "T", among=("F", "T", "V")),  # apart the claim's way: yes
         AtLeast("accuracy_%", "clf", 95.0), AtLeast("accuracy_%", "clf2", 95.0),
         AtLeast("accuracy_%", "clf3", 95.0)],
        table,
    )  # fmt: skip
    assert list(out["reproduced"]) == ["no", "no", "yes", "yes", "no", "yes", "yes"]
    assert list(out["apart_95"]) == ["against", "against", "no", "yes", "against", "yes", "no"]
    # a row without an interval (a model trained before its figures had one) settles nothing
    table.loc["V", "pos_err_mm_lo"] = float("nan")
    table.loc["clf3", "accuracy_%_hi"] = float("nan")
    out = check([Best("pos_err_mm", "F", higher=False, among=("F", "T", "V")),
                 AtLeast("accuracy_%", "clf3", 95.0)], table)  # fmt: skip
    assert list(out["reproduced"]) == ["no", "yes"] and list(out["apart_95"]) == ["–", "–"]


def test_claims_have_their_size_here_and_in_the_paper():
    from insertctl.report.claims import AtLeast, Beats, Best, check

    table = pd.DataFrame(
        {"successes": [45, 10, 12, 12], "trials": [50] * 4, "time_s": [8.0, 16.0, 10.0, 9.0]},
        index=["D", "A", "E", "F"],
    )
    table["success_%"] = 100 * table["successes"] / table["trials"]
    table["paper_success_%"] = ["85", "8", "60 (3)", None]
    table["paper_time_s"] = [8.8, 17.6, 11.0, 4.4]
    out = check(
        [Best("success_%", "D", among=("D", "A", "E")), Best("time_s", "D", higher=False),
         Beats("success_%", "A", "E"), Beats("success_%", "E", "F"),
         AtLeast("success_%", "D", 95.0)],
        table,
    ).set_index("claim")  # fmt: skip
    # a rate: the claimed row less its strongest rival (E at 24 %, the paper's E at 60 %)
    assert out["sim_effect"]["D has the highest success"] == "+66.0 pp"
    assert out["paper_effect"]["D has the highest success"] == "+25.0 pp"
    # a time: the ratio to the quickest rival (F at 9 s; the paper's F 4.4 s: D is slower there)
    assert out["sim_effect"]["D has the shortest completion time"] == "0.89×"
    assert out["paper_effect"]["D has the shortest completion time"] == "2.00×"
    assert out["sim_effect"]["A beats E in success"] == "-4.0 pp"
    # the paper has no F: no size there; a tie does not hold a strict claim
    assert out["paper_effect"]["E beats F in success"] == "–"
    assert out["reproduced"]["E beats F in success"] == "no"
    assert out["sim_effect"]["E beats F in success"] == "+0.0 pp"
    # "at least": the value against the bound
    assert out["sim_effect"]["D: success at least 95"] == "-5.0 pp"
    assert out["paper_effect"]["D: success at least 95"] == "-10.0 pp"


def test_gmm_model_fits_the_chosen_pairs_demonstrations():
    from insertctl.model.gmm import OMEGA, PHI, fit_gmm
    from insertctl.model.params import GMMParams

    rng = np.random.default_rng(0)
    n = 400
    frame = pd.DataFrame(rng.normal(size=(n, 9)), columns=PHI + OMEGA)
    frame["object_name"] = np.where(np.arange(n) < 300, "steel_peg", "wooden_peg")
    frame["episode_id"] = np.arange(n) // 100
    steel = fit_gmm(frame, GMMParams(k_max=3, objects=["steel_peg"]))
    assert steel["n_samples"] == 300 and steel["n_demonstrations"] == 3
    assert steel["objects"] == ["steel_peg"] and steel["k"] == 1  # one Gaussian made them
    assert np.allclose(np.array(steel["omega_cov"]), np.cov(frame[OMEGA][:300].to_numpy().T))
    with pytest.raises(ValueError, match="no demonstrations of tactile_peg_s"):
        fit_gmm(frame, GMMParams(objects=["tactile_peg_s"]))
    # only the completed demonstrations enter (the paper's 15 were completed insertions)
    frame["episode_success"] = frame["episode_id"].isin([0, 2])
    done = fit_gmm(frame, GMMParams(k_max=2, objects=["steel_peg"]))
    assert (done["n_demonstrations"], done["n_attempts"], done["n_samples"]) == (2, 3, 200)
    every = fit_gmm(frame, GMMParams(k_max=2, objects=["steel_peg"], completed_only=False))
    assert (every["n_demonstrations"], every["n_samples"]) == (3, 300)
    # the first n completed per object, a failed attempt replaced by the next: 0 and 2 of 0-2
    frame["episode_success"] = frame["episode_id"].isin([0, 2, 3])
    first = fit_gmm(frame, GMMParams(k_max=2, demonstrations=1, decimate=1))
    assert (first["n_demonstrations"], first["n_attempts"]) == (2, 2)  # 0 (steel), 3 (wood)
    assert "k_decimated" not in first
    two = fit_gmm(frame, GMMParams(k_max=2, objects=["steel_peg"], demonstrations=2))
    assert (two["n_demonstrations"], two["n_attempts"], two["n_samples"]) == (2, 3, 200)
    # the BIC check on every 10th sample of each demonstration: 20 samples here
    assert two["bic_decimated"]["every"] == 10 and len(two["bic_decimated"]["bic"]) == 2
    assert two["k_decimated"] in (1, 2)
    with pytest.raises(ValueError, match="2 of the 3 attempts on steel_peg completed, 3 asked"):
        fit_gmm(frame, GMMParams(objects=["steel_peg"], demonstrations=3))
    frame["episode_success"] = False
    with pytest.raises(ValueError, match="0 completed demonstrations' samples of 3 attempts"):
        fit_gmm(frame, GMMParams(objects=["steel_peg"]))


def test_the_bench_loops_integrate_the_same_trajectory(monkeypatch):
    """`make bench`'s collaborative sides: insertctl and the bare loop, one round."""
    from insertctl.bench import collaborative as bench

    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(bench, "SECONDS", 1.0)
    res = bench.measure(bench.RECIPE, rounds=1)
    assert res["replay_max_abs_diff_m"] < 1e-9  # same physics on both sides
    # the ratio's size is the bench's to judge (`make bench`), not a timed test's
    assert res["ratio_vs_raw"] > 0 and res["sim_s"] == pytest.approx(1.0)
    assert set(bench.gmm_step_us(queries=50, rounds=1)) == {"gmr_step_us", "sample_step_us"}


def test_same_seed_same_samples_for_one_and_two_workers_and_after_a_resume(tmp_path):
    import pandas.testing as pdt

    data = tiny_of("table_i")
    recipe = write_recipe(tmp_path / "r.yaml", data)
    for workers in ("1", "2"):
        run_cli("collect", str(recipe), "--out", str(tmp_path / workers), "--quiet", "--workers", workers)  # fmt: skip
    # an episode lost (its record never written): --resume runs it again, the rest is kept
    shards = tmp_path / "2" / data["name"] / "data" / "collect" / "shards"
    (shards / "000001.episode.json").unlink()
    kept = (shards / "000000.samples.parquet").stat().st_mtime_ns
    run_cli("collect", str(recipe), "--out", str(tmp_path / "2"), "--quiet", "--resume")
    assert (shards / "000000.samples.parquet").stat().st_mtime_ns == kept
    for table in ("episodes", "samples"):
        a, b = (
            pd.read_parquet(tmp_path / w / data["name"] / "data" / "collect" / f"{table}.parquet")
            for w in ("1", "2")
        )
        pdt.assert_frame_equal(a, b)


def test_the_attempts_behind_a_gmm_count_those_whose_search_failed():
    """The note's "of N attempts" counts the collect stage's episodes up to each object's last
    demonstration the GMM took, the attempts that left no samples (a failed search) too."""
    import pandas as pd

    from insertctl.report.collaborative import _attempts

    collected = pd.DataFrame({
        "episode_id": [0, 1, 2, 3, 4, 10, 11, 12, 13],
        "object_name": ["steel_peg"] * 5 + ["wooden_peg"] * 4,
    })  # fmt: skip
    model = {"episodes": [0, 1, 3, 10, 12], "n_attempts": 5}  # 2 and 11 left no samples
    assert _attempts(model, collected) == 4 + 3
    assert _attempts({"episodes": [10, 12]}, collected) == 3  # a GMM of one pair
    assert _attempts(model, None) == 5  # the model's own count where the records are gone
