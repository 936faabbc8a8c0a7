"""The Ray backend on a real two-node cluster on the loopback range (127.0.0.2 and .3; this
machine's other addresses are never used): same tables as the local backend, lost actors and
nodes, and no Ray process left behind."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import pandas.testing as pdt
import pytest

from tests.conftest import ROOT, cli_command, frames, run_cli

pytest.importorskip("ray")

HEAD_IP, NODE_IP = "127.0.0.2", "127.0.0.3"


def _ray() -> str:
    return str(Path(os.sys.executable).with_name("ray"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind((HEAD_IP, 0))
        return s.getsockname()[1]


def _env() -> dict:
    return os.environ | {"RAY_USAGE_STATS_ENABLED": "0", "RAY_DEDUP_LOGS": "0"}


def _pids_under(marks: list[str]) -> set[int]:
    """Processes whose command line names one of `marks` (a node's temp folder), with all
    their descendants."""
    parents: dict[int, int] = {}
    roots = set()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmd = (proc / "cmdline").read_bytes().decode(errors="replace")
            state, ppid = (proc / "stat").read_text().rsplit(")", 1)[1].split()[:2]
        except (OSError, ValueError, IndexError):
            continue
        if state == "Z":  # ended, waiting for its parent to reap it
            continue
        ppid = int(ppid)
        parents[int(proc.name)] = ppid
        if any(m in cmd for m in marks):
            roots.add(int(proc.name))
    found, grew = set(roots), True
    while grew:
        kids = {p for p, pp in parents.items() if pp in found} - found
        grew = bool(kids)
        found |= kids
    return found


class Cluster:
    def __init__(self, tmp: Path) -> None:
        self.port = _free_port()
        self.address = f"{HEAD_IP}:{self.port}"
        self.dirs: list[Path] = []
        self.tmp = tmp

    def _start(self, *args: str, cpus: int = 1) -> None:
        # short: Ray's socket paths under it must fit AF_UNIX's 107 bytes
        folder = Path(tempfile.mkdtemp(prefix=f"icr{len(self.dirs)}-", dir="/tmp"))
        self.dirs.append(folder)
        done = subprocess.run(
            [
                _ray(),
                "start",
                *args,
                "--num-cpus",
                str(cpus),
                "--temp-dir",
                str(folder),
                "--disable-usage-stats",
            ],
            env=_env(),
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 0, done.stdout + done.stderr

    def head(self, cpus: int = 1) -> Cluster:
        self._start(
            "--head", "--port", str(self.port), "--node-ip-address", HEAD_IP,
            "--include-dashboard=false", cpus=cpus,
        )  # fmt: skip
        return self

    def add_node(self) -> None:
        self._start("--address", self.address, "--node-ip-address", NODE_IP)

    def nodes(self) -> int:
        code = f"import ray; ray.init(address={self.address!r}, logging_level='ERROR'); print(sum(n['Alive'] for n in ray.nodes()))"
        out = subprocess.run(
            [os.sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=60
        )
        return int(out.stdout.strip().splitlines()[-1])

    def kill_node(self, index: int) -> None:
        for pid in _pids_under([str(self.dirs[index])]):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass

    def stop(self) -> None:
        marks = [str(d) for d in self.dirs]
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for pid in _pids_under(marks):
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.time() + (2 if sig == signal.SIGTERM else 10)
            while _pids_under(marks) and time.time() < deadline:
                time.sleep(0.2)
        for folder in self.dirs:
            shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def cluster(tmp_path):
    c = Cluster(tmp_path).head()
    try:
        yield c
    finally:
        c.stop()
        assert not _pids_under([str(d) for d in c.dirs]), "Ray processes were left behind"


QUICK = ("--quiet", "--set", "eval.episodes_per_object=3", "--set", "collect.episodes_per_object=3")


def _run(recipe: Path, out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        cli_command("run", str(recipe), "--out", str(out), *QUICK, *args),
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )


def _backend(out: Path, name: str = "tiny") -> dict:
    return json.loads((out / name / "manifest.json").read_text())["stages"]["eval"]["backend"]


def test_ray_with_one_and_two_nodes_gives_the_local_tables_byte_for_byte(
    tiny_recipe, tmp_path, cluster
):
    for workers in ("1", "2"):
        run_cli(
            "run",
            str(tiny_recipe),
            "--out",
            str(tmp_path / f"local{workers}"),
            *QUICK,
            "--workers",
            workers,
        )
    one = _run(tiny_recipe, tmp_path / "ray1", "--backend", "ray", "--address", cluster.address)
    assert one.returncode == 0, one.stderr
    cluster.add_node()
    assert cluster.nodes() == 2
    two = _run(tiny_recipe, tmp_path / "ray2", "--backend", "ray", "--address", cluster.address)
    assert two.returncode == 0, two.stderr
    assert _backend(tmp_path / "ray1")["nodes"] == 1
    assert _backend(tmp_path / "ray2") | {} == {
        "name": "ray",
        "address": cluster.address,
        "nodes": 2,
        "cpus": 2.0,
        "workers": 2,
    }
    reference = tmp_path / "local1"
    for out in ("local2", "ray1", "ray2"):
        for name in ("insertion.csv", "insertion.md"):
            a = (reference / "tiny" / "tables" / name).read_text()
            b = (tmp_path / out / "tiny" / "tables" / name).read_text()
            assert a == b.replace(str(tmp_path / out), str(reference)), (out, name)
        for x, y in zip(frames(reference)[:2], frames(tmp_path / out)[:2], strict=True):
            pdt.assert_frame_equal(x, y)


def test_a_lost_actor_is_replaced_and_its_episode_run_again(tiny_recipe, tmp_path):
    """A local Ray instance; one actor's process is killed mid-stage."""
    more = ("--set", "collect.episodes_per_object=8", "--workers", "2", "--quiet")
    cmd = cli_command(
        "collect", str(tiny_recipe), "--out", str(tmp_path / "r"), "--backend", "ray", *more
    )
    proc = subprocess.Popen(
        cmd, cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    shards = tmp_path / "r" / "tiny" / "data" / "collect" / "shards"
    deadline = time.time() + 180
    while time.time() < deadline and len(list(shards.glob("*.episode.json"))) < 2:
        time.sleep(0.05)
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
    for x, y in zip(
        frames(tmp_path / "w", stage="collect")[:2],
        frames(tmp_path / "r", stage="collect")[:2],
        strict=True,
    ):
        pdt.assert_frame_equal(x, y)


def _cmdline(proc: Path) -> str:
    try:
        return (proc / "cmdline").read_bytes().decode(errors="replace")
    except OSError:
        return ""


@pytest.mark.slow
def test_with_no_node_left_the_stage_fails_and_resume_continues(tiny_recipe, tmp_path):
    c = Cluster(tmp_path).head(cpus=0)  # the head keeps the cluster; episodes run on node 1
    try:
        c.add_node()
        more = ("--set", "collect.episodes_per_object=10", "--quiet")
        cmd = cli_command(
            "collect",
            str(tiny_recipe),
            "--out",
            str(tmp_path / "r"),
            "--backend",
            "ray",
            "--address",
            c.address,
            *more,
        )
        proc = subprocess.Popen(
            cmd, cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        shards = tmp_path / "r" / "tiny" / "data" / "collect" / "shards"
        deadline = time.time() + 180
        while time.time() < deadline and len(list(shards.glob("*.episode.json"))) < 2:
            time.sleep(0.05)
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
        for x, y in zip(
            frames(tmp_path / "w", stage="collect")[:2],
            frames(tmp_path / "r", stage="collect")[:2],
            strict=True,
        ):
            pdt.assert_frame_equal(x, y)
    finally:
        c.stop()
        assert not _pids_under([str(d) for d in c.dirs]), "Ray processes were left behind"
