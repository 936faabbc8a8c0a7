"""`insertctl/TactileInsertion-v0`: the tactile paper's insertion after the grasp as a gymnasium
environment. It passes gymnasium's checker, the same seed gives the same episode (in this
process and vectorised in others), and Table II's methods played through it end the eval
stage's trials as the stage did."""

from __future__ import annotations

import gymnasium
import numpy as np
import pandas as pd
import pytest
from gymnasium.utils.env_checker import check_env

import insertctl.envs  # noqa: F401  (registers the environments)
from insertctl.envs.tactile_insertion import TactileInsertionEnv, method_policy
from tests.conftest import run_cli, write_recipe
from tests.test_tactile_insertion import tiny_table_ii

ID = "insertctl/TactileInsertion-v0"
PEG = "tactile_peg_m"


def _steps(env, seed: int, n: int = 3):
    obs, info = env.reset(seed=seed, options={"object_name": PEG})
    seen = [obs["tactile"]]
    for _ in range(n):
        obs, *_ = env.step(np.append(info["in_hand"], 1.0).astype(np.float32))
        seen.append(obs["tactile"])
    return np.array(seen)


def test_the_environment_passes_gymnasiums_checker_and_renders():
    env = gymnasium.make(ID, object_name=PEG, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=2)
    assert obs["tactile"].shape == (2, 60, 80, 3) and obs["tactile"].dtype == np.uint8
    assert obs["tactile"].std() > 1  # the pads see the peg
    frame = env.render()
    assert frame.shape == (240, 480, 3) and frame.dtype == np.uint8
    low, high = env.action_space.low, env.action_space.high
    assert list(high) == [5.0, 5.0, 45.0, 1.0] and list(low) == [-5.0, -5.0, -45.0, 0.0]
    env.close()


def test_the_same_seed_is_the_same_episode_in_any_process():
    one, two = TactileInsertionEnv(object_name=PEG), TactileInsertionEnv(object_name=PEG)
    a, b = _steps(one, 4), _steps(two, 4)
    assert np.array_equal(a, b)
    one.close(), two.close()
    vec = gymnasium.vector.AsyncVectorEnv(
        [lambda: TactileInsertionEnv(object_name=PEG)] * 2, context="spawn"
    )
    try:
        obs, _ = vec.reset(seed=[4, 5])
        assert np.array_equal(obs["tactile"][0], a[0])
        assert not np.array_equal(obs["tactile"][1], a[0])
    finally:
        vec.close()
    with pytest.raises(ValueError, match="options: unknown clearance"):
        TactileInsertionEnv().reset(options={"clearance": 1})


def test_table_iis_methods_through_the_environment_meet_the_eval_stages_trials(tmp_path):
    """Vis, Vis + Tac (the tiny table's own pose model) and the pose oracle, played through the
    environment on the eval stage's trials, end each one as the stage did: inserted or not,
    as deep, after as long. `insertctl show` replays any method's trial, those that read the
    pose again over the hole too."""
    from insertctl.episodes.kind import build_controllers
    from insertctl.recipe.loader import load_variant, typed
    from insertctl.rundir import read_models
    from insertctl.stages import required_models

    data = tiny_table_ii(variants=("vertical_2.0",), trials=2)
    data["scene"]["objects"] = data["collect"]["objects"] = [PEG]
    recipe = write_recipe(tmp_path / "t2.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1")
    root = tmp_path / "out" / data["name"] / "vertical_2.0"
    episodes = pd.read_parquet(root / "data" / "eval" / "episodes.parquet")
    loaded = load_variant(recipe, "vertical_2.0")
    comps = typed(loaded.recipe).controllers()
    models = read_models(root / "models", required_models(comps))
    env = TactileInsertionEnv(loaded)
    checked = 0
    try:
        for label, method in build_controllers(comps, models):
            if method.read_at != "grasp":  # reads the pads again on the way: not a policy
                continue
            act = method_policy(env, method)
            for _, row in episodes[episodes["controller"] == label].iterrows():
                obs, info = env.reset(options={"object_name": PEG, "trial": int(row["trial"])})
                done = bool(info["outcome"])
                while not done:
                    obs, _, term, trunc, info = env.step(act(obs, info))
                    done = term or trunc
                assert info["inserted"] == bool(row["success"]), (label, row["trial"])
                if row["failure"] in ("", "insertion"):
                    assert round(info["depth_mm"], 3) == pytest.approx(row["depth_mm"], abs=1e-3)
                    if row["success"]:  # the stage's time stops at the step that went in
                        assert info["time_s"] == pytest.approx(row["insert_time_s"], abs=0.051)
                checked += 1
    finally:
        env.close()
    assert checked == 3 * 2 and set(episodes["controller"]) > {"vis", "vis_tac", "oracle"}
    # `insertctl show` replays a trial of the table by the kind's own code, with a GIF
    gif = tmp_path / "trial.gif"
    for label, trial, record in (("vis_tac", 1, ["--record", str(gif)]), ("vis_tac_hover", 0, [])):
        row = episodes[(episodes["controller"] == label) & (episodes["trial"] == trial)].iloc[0]
        shown = run_cli("show", str(recipe), "--out", str(tmp_path / "out"), "--variant", "vertical_2.0",
                        "--controller", label, "--trial", str(trial), *record)  # fmt: skip
        outcome = "inserted" if row["success"] else row["failure"]
        assert f"{PEG} with {label}: {outcome} after {row['insert_time_s']:.2f} s" in shown.output
        assert f"estimate: dx {row['est_dx_mm']:+.2f} mm" in shown.output
    assert "read (hover)" in shown.output  # the hover method reads the pads again
    assert gif.stat().st_size > 10_000


def test_show_names_a_variant_the_recipe_does_not_have():
    from typer.testing import CliRunner

    from insertctl.cli import app
    from tests.conftest import ROOT

    recipe = str(ROOT / "recipes" / "tactile" / "table_ii.yaml")
    result = CliRunner().invoke(app, ["show", recipe, "--variant", "tilted_9"])
    assert result.exit_code == 2 and "--variant: 'tilted_9' is not among" in result.output


@pytest.mark.slow  # about 200 steps and their updates, a few episodes' pivots and grasps
def test_an_sb3_ppo_agent_with_a_small_cnn_trains_on_the_environment_unchanged():
    sb3 = pytest.importorskip("stable_baselines3")
    import importlib.util

    from tests.conftest import ROOT

    spec = importlib.util.spec_from_file_location("ppo_tactile", ROOT / "examples" / "sb3_ppo_tactile.py")  # fmt: skip
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    env = gymnasium.make(ID, object_name=PEG, overrides=["kind.params.trial_s=1.0"])
    try:
        model = sb3.PPO("MultiInputPolicy", env, n_steps=64, batch_size=32, n_epochs=2, seed=0,
                        policy_kwargs={"features_extractor_class": example.PadsCNN}, verbose=0)  # fmt: skip
        cnn = model.policy.features_extractor.cnn
        before = [p.detach().clone() for p in cnn.parameters()]
        model.learn(total_timesteps=128)
        assert model.num_timesteps >= 128
        assert any(not np.array_equal(a.detach(), b) for a, b in zip(cnn.parameters(), before, strict=True))  # fmt: skip
        action, _ = model.predict(env.reset(seed=1)[0], deterministic=True)
        assert env.action_space.contains(action)
    finally:
        env.close()
