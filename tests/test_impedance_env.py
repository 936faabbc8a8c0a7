"""`insertctl/ImpedanceInsertion-v0`: the collaborative paper's autonomous phase as a gymnasium
environment. It passes gymnasium's checker, the same seed gives the same episode (in this
process, in another one, vectorised), and the paper's schemes played through it meet the eval
stage's trials: the same outcomes, at the same times."""

from __future__ import annotations

import gymnasium
import numpy as np
import pandas as pd
import pytest
from gymnasium.utils.env_checker import check_env

import insertctl.envs  # noqa: F401  (registers the environments)
from insertctl.envs.impedance_insertion import ImpedanceInsertionEnv, scheme_policy
from tests.conftest import assert_sb3_trains_unchanged, run_cli, write_recipe
from tests.test_collaborative_kind import tiny_of

ID = "insertctl/ImpedanceInsertion-v0"
SHORT = ["kind.params.trial_s=0.5"]


def _episode(env, seed: int, steps: int = 30, action=(0.02, -0.01, 0.0)) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for _ in range(steps):
        obs, _, term, trunc, _ = env.step(np.asarray(action, dtype=np.float32))
        seen.append(obs)
        if term or trunc:
            break
    return np.array(seen)


def test_the_environment_passes_gymnasiums_checker_and_renders():
    env = gymnasium.make(ID, overrides=SHORT, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=1)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 1
    assert env.observation_space.shape == (6,)
    assert env.action_space.high[0] == pytest.approx(env.unwrapped.p.max_angular_speed_rad_s)
    env.close()
    with_truth = ImpedanceInsertionEnv(overrides=SHORT, observe_axis_error=True)
    obs, info = with_truth.reset(seed=1)
    assert obs.shape == (9,) and np.allclose(obs[6:], info["axis_error_rad"], atol=1e-6)
    with_truth.close()


def test_the_same_seed_is_the_same_episode_in_any_process():
    one, two = ImpedanceInsertionEnv(overrides=SHORT), ImpedanceInsertionEnv(overrides=SHORT)
    a, b = _episode(one, 5), _episode(two, 5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[: len(_episode(one, 6))], _episode(one, 6)[: len(a)])
    singles = [_episode(one, s, steps=10) for s in (3, 4)]
    one.close(), two.close()
    vec = gymnasium.vector.AsyncVectorEnv(
        [lambda: ImpedanceInsertionEnv(overrides=SHORT)] * 2, context="spawn"
    )
    try:
        obs, _ = vec.reset(seed=[3, 4])
        seen = [obs]
        for _ in range(10):
            obs, *_ = vec.step(np.tile(np.float32([0.02, -0.01, 0.0]), (2, 1)))
            seen.append(obs)
    finally:
        vec.close()
    seen = np.array(seen)  # (step, env, 6)
    for k in (0, 1):
        n = len(singles[k])
        assert np.array_equal(seen[:n, k], singles[k])


def test_bad_options_and_overrides_name_the_field():
    env = ImpedanceInsertionEnv(overrides=SHORT)
    with pytest.raises(ValueError, match="options: unknown pair"):
        env.reset(options={"pair": "steel_peg"})
    with pytest.raises(ValueError, match="options.object_name: 'teapot'"):
        env.reset(options={"object_name": "teapot"})
    env.close()
    from insertctl.errors import InvalidInput

    with pytest.raises(InvalidInput, match="kind.params.trial_s"):
        ImpedanceInsertionEnv(overrides=["kind.params.trial_s=-1"])


def test_the_papers_schemes_through_the_environment_meet_the_eval_stages_trials(tmp_path):
    """Each scheme of a tiny Table I (A–E and the axis oracle), played through the environment
    on the eval stage's trials with the stage's models and generators, ends each trial as the
    stage's episode did."""
    from insertctl.episodes.kind import build_controllers
    from insertctl.recipe.loader import load_recipe, typed
    from insertctl.rundir import read_models
    from insertctl.stages import required_models

    data = tiny_of("table_i", trials=2)
    recipe = write_recipe(tmp_path / "t1.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "out"), "--quiet", "--workers", "1")
    root = tmp_path / "out" / data["name"]
    episodes = pd.read_parquet(root / "data" / "eval" / "episodes.parquet")
    loaded = load_recipe(recipe)
    comps = typed(loaded.recipe).controllers()
    models = read_models(root / "models", required_models(comps))
    env = ImpedanceInsertionEnv(recipe=recipe)
    checked = 0
    try:
        for index, (label, scheme) in enumerate(build_controllers(comps, models)):
            act = scheme_policy(env, scheme)
            for _, row in episodes[episodes["controller"] == label].iterrows():
                options = {"object_name": row["object_name"], "trial": int(row["trial"]),
                           "controller_index": index}  # fmt: skip
                obs, info = env.reset(options=options)
                done = bool(info["outcome"])
                while not done:
                    obs, _, term, trunc, info = env.step(act(obs, info))
                    done = term or trunc
                assert info["inserted"] == bool(row["success"]), (label, row["trial"])
                assert info["collapsed"] == bool(row["collapsed"]), (label, row["trial"])
                if row["success"]:
                    assert info["time_s"] == pytest.approx(row["time_s"])
                checked += 1
    finally:
        env.close()
    assert checked == len(episodes) == 6 * 2
    # `insertctl show` replays a trial of the table through the environment, with a GIF
    row = episodes[(episodes["controller"] == "oracle") & episodes["found"]].iloc[0]
    gif = tmp_path / "trial.gif"
    shown = run_cli("show", str(recipe), "--out", str(tmp_path / "out"), "--controller", "oracle",
                    "--trial", str(int(row["trial"])), "--object", row["object_name"],
                    "--record", str(gif))  # fmt: skip
    outcome = "inserted" if row["success"] else ("collapsed" if row["collapsed"] else "timeout")
    assert f"{row['object_name']} with oracle: {outcome} after" in shown.output
    assert "search: found the hole" in shown.output and "depth" in shown.output
    assert gif.stat().st_size > 10_000


@pytest.mark.slow  # 300 control periods and their updates: about half a minute
def test_an_sb3_sac_agent_trains_on_the_environment_unchanged():
    env = gymnasium.make(ID, overrides=["kind.params.trial_s=1.0"])
    assert_sb3_trains_unchanged(
        "SAC", env, 300, learning_starts=100, policy_kwargs={"net_arch": [32, 32]}
    )
