"""The Ray backend on a real two-node cluster on the loopback range (127.0.0.2 and .3; this
machine's other addresses are never used): same tables as the local backend, lost actors and
nodes, and no Ray process left behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import pytest

from tests.conftest import ROOT, assert_same_data, cli_command, run_cli, start_collect

pytest.importorskip("ray")

from insertctl.runner.ray_cluster import LoopbackCluster, ray_env  # noqa: E402


@pytest.fixture
def cluster():
    c = LoopbackCluster().head()
    try:
        yield c
    finally:
        c.stop()
        assert not c.processes(), "Ray processes were left behind"


QUICKSTART = ROOT / "recipes" / "quickstart.yaml"


def _run(recipe: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        cli_command("run", str(recipe), "--out", str(out), "--quiet", *args),
        cwd=ROOT,
        env=ray_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )


def _backend(out: Path, name: str) -> dict:
    return json.loads((out / name / "manifest.json").read_text())["stages"]["eval"]["backend"]


@pytest.mark.slow  # a two-node cluster: about 75 s, most of it Ray's start-ups
def test_the_quickstart_on_one_and_two_ray_nodes_gives_the_local_tables_byte_for_byte(
    tmp_path, cluster
):
    for workers in ("1", "2"):
        run_cli(
            "run",
            str(QUICKSTART),
            "--out",
            str(tmp_path / f"local{workers}"),
            "--quiet",
            "--workers",
            workers,
        )
    one = _run(QUICKSTART, tmp_path / "ray1", "--backend", "ray", "--address", cluster.address)
    assert one.returncode == 0, one.stderr
    cluster.add_node()
    two = _run(QUICKSTART, tmp_path / "ray2", "--backend", "ray", "--address", cluster.address)
    assert two.returncode == 0, two.stderr
    assert _backend(tmp_path / "ray1", "quickstart")["nodes"] == 1
    assert _backend(tmp_path / "ray2", "quickstart") == {
        "name": "ray",
        "address": cluster.address,
        "nodes": 2,
        "cpus": 2.0,
        "workers": 2,
    }
    reference = tmp_path / "local1"
    for out in ("local2", "ray1", "ray2"):
        for name in ("insertion.csv", "insertion.md"):
            a = (reference / "quickstart" / "tables" / name).read_bytes()
            assert a == (tmp_path / out / "quickstart" / "tables" / name).read_bytes(), (out, name)
        assert_same_data(reference, tmp_path / out, "eval", "quickstart")


def test_a_lost_actor_is_replaced_and_its_episode_run_again(tiny_recipe, tmp_path):
    """A local Ray instance; one actor's process is killed mid-stage."""
    more = ("--set", "collect.episodes_per_object=8", "--workers", "2", "--quiet")
    proc = start_collect(tiny_recipe, tmp_path / "r", "--backend", "ray", *more, env=ray_env())
    actors = [
        int(p.name)
        for p in Path("/proc").iterdir()
        if p.name.isdigit() and _cmdline(p).startswith("ray::EpisodeActor")
    ]
    assert actors, "episodes run in Ray actors"
    os.kill(actors[0], signal.SIGKILL)
    _, stderr = proc.communicate(timeout=180)
    assert proc.returncode == 0, stderr
    assert "Ray actor lost" in stderr and "re-running it in a fresh worker" in stderr
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "w"), *more)
    assert_same_data(tmp_path / "w", tmp_path / "r", "collect")


def _cmdline(proc: Path) -> str:
    try:
        return (proc / "cmdline").read_bytes().decode(errors="replace")
    except OSError:
        return ""


@pytest.mark.slow
def test_with_no_node_left_the_stage_fails_and_resume_continues(tiny_recipe, tmp_path):
    c = LoopbackCluster().head(cpus=0)  # the head keeps the cluster; episodes run on node 1
    try:
        c.add_node()
        more = ("--set", "collect.episodes_per_object=10", "--quiet")
        proc = start_collect(
            tiny_recipe, tmp_path / "r", "--backend", "ray", "--address", c.address, *more,
            env=ray_env(),
        )  # fmt: skip
        shards = tmp_path / "r" / "tiny" / "data" / "collect" / "shards"
        c.kill_node(1)
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 1, stderr
        assert (
            "no Ray node with CPUs is left to run on; finished episodes are kept, use --resume"
            in stderr
        )
        assert "Traceback" not in stderr
        kept = len(list(shards.glob("*.episode.json")))
        assert 2 <= kept < 20
        run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "r"), "--resume", *more)
        run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "w"), *more)
        assert_same_data(tmp_path / "w", tmp_path / "r", "collect")
    finally:
        c.stop()
        assert not c.processes(), "Ray processes were left behind"


def test_a_recipe_with_variants_on_ray_gives_the_local_joined_table(tmp_path):
    """Every variant's stages run on the one Ray backend of the command (a local instance);
    the joined table and each variant's data are the local backend's."""
    from tests.conftest import TINY, write_recipe

    data = TINY | {"name": "tinyv", "variants": {"few": {"eval.episodes_per_object": 1},
                                                 "short": {"episode.max_glances": 2}}}  # fmt: skip
    recipe = write_recipe(tmp_path / "v.yaml", data)
    run_cli("run", str(recipe), "--out", str(tmp_path / "local"), "--quiet", "--workers", "2")
    ray = _run(recipe, tmp_path / "ray", "--backend", "ray", "--workers", "2")
    assert ray.returncode == 0, ray.stderr
    for rel in ("tables/insertion.csv", "few/tables/insertion.csv", "short/tables/insertion.csv"):
        assert (tmp_path / "local" / "tinyv" / rel).read_bytes() == (tmp_path / "ray" / "tinyv" / rel).read_bytes(), rel  # fmt: skip
    for variant in ("few", "short"):
        assert _backend(tmp_path / "ray" / "tinyv", variant)["name"] == "ray"
        assert_same_data(tmp_path / "local" / "tinyv", tmp_path / "ray" / "tinyv", "eval", variant)
