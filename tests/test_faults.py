"""Hard faults a long run meets: a second run on the same folder, damaged files, a full disk,
a worker killed or crashing mid-episode, an error nobody foresaw."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from insertctl.cli import app
from tests.conftest import ROOT, assert_same_data, run_cli, start_collect

runner = CliRunner()
QUIET = ("--quiet", "--workers", "1")


def invoke(*args: str):
    return runner.invoke(app, list(args))


def no_traceback(result) -> None:
    assert "Traceback" not in result.output, result.output
    assert isinstance(result.exception, SystemExit | None), repr(result.exception)


# ---- run-folder lock ----------------------------------------------------------------------
HOLD_LOCK = """
import sys, time
from pathlib import Path
from insertctl.rundir import RunLock
lock = RunLock(Path(sys.argv[1]), "tiny", "insertctl run elsewhere.yaml")
lock.acquire()
print("locked", flush=True)
time.sleep(600)
"""


def test_a_second_run_on_the_same_folder_refuses_and_a_stale_lock_is_taken_over(
    tiny_recipe, tmp_path
):
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD_LOCK, str(tmp_path)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
        assert result.exit_code == 2
        assert (
            f"another insertctl run is writing here (pid {holder.pid}: insertctl run elsewhere.yaml)"
            in result.stderr
        )
        assert not (tmp_path / "tiny").exists()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert (tmp_path / ".tiny.lock").exists(), "a killed run leaves its lock file"
    result = run_cli("collect", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
    assert f"taking over the lock of an ended run (pid {holder.pid}" in result.stderr
    assert not (tmp_path / ".tiny.lock").exists(), "a finished run removes its lock"


def test_runs_into_other_folders_do_not_block_each_other(tiny_recipe, tmp_path):
    from insertctl.rundir import RunLock

    with RunLock(tmp_path, "other", "insertctl run other.yaml"):
        run_cli("collect", str(tiny_recipe), "--out", str(tmp_path), *QUIET)


# ---- damaged files ------------------------------------------------------------------------
def damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    path.write_bytes(
        {"truncated": data[: len(data) // 2], "empty": b"", "garbage": os.urandom(64)}[how]
    )


def test_resume_reruns_the_episodes_whose_shards_are_damaged(tiny_recipe, tmp_path):
    more = ("--set", "collect.episodes_per_object=4", *QUIET)
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "whole"), *more)
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "hurt"), *more)
    shards = tmp_path / "hurt" / "tiny" / "data" / "collect" / "shards"
    damage(shards / "000001.glances.parquet", "truncated")
    damage(shards / "000003.episode.json", "empty")
    damage(shards / "000006.glances.parquet", "garbage")
    damage(shards / "000007.episode.json", "truncated")
    damage(shards.parent / "episodes.parquet", "garbage")
    result = run_cli(
        "collect", str(tiny_recipe), "--out", str(tmp_path / "hurt"), "--resume", *more
    )
    assert (
        "4 damaged episode shards" in result.stderr
        and "(000001, 000003, 000006, 000007)" in result.stderr
    )
    assert_same_data(tmp_path / "whole", tmp_path / "hurt", "collect")
    manifest = json.loads((tmp_path / "hurt" / "tiny" / "manifest.json").read_text())
    assert manifest["stages"]["collect"]["resumed_from"] == 8 - 4


@pytest.mark.parametrize("how", ["truncated", "empty", "garbage"])
def test_a_stage_whose_input_is_damaged_names_the_file(tiny_recipe, tmp_path, how):
    run_cli("run", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
    root = tmp_path / "tiny"
    cases = [
        ("train", root / "data" / "collect" / "glances.parquet"),
        ("eval", root / "models" / "dfc_gain.json"),
        ("report", root / "data" / "eval" / "episodes.parquet"),
        ("report", root / "data" / "eval" / "settings.json"),
    ]
    for stage, path in cases:
        good = path.read_bytes()
        damage(path, how)
        result = invoke(stage, str(tiny_recipe), "--out", str(tmp_path), *QUIET)
        assert result.exit_code == 1, (stage, path, result.output)
        assert f"{path}: damaged" in result.stderr, result.stderr
        no_traceback(result)
        path.write_bytes(good)


def test_a_damaged_manifest_is_kept_aside_and_started_anew(tiny_recipe, tmp_path):
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
    manifest = tmp_path / "tiny" / "manifest.json"
    damage(manifest, "truncated")
    result = run_cli("train", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
    assert "manifest.json: damaged; kept as manifest.json.damaged" in result.stderr
    assert set(json.loads(manifest.read_text())["stages"]) == {"train"}


def test_resume_with_a_damaged_settings_file_rewrites_it(tiny_recipe, tmp_path):
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "a"), *QUIET)
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "b"), *QUIET)
    damage(tmp_path / "b" / "tiny" / "data" / "collect" / "settings.json", "garbage")
    result = run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "b"), "--resume", *QUIET)
    assert "settings.json was damaged; it is written again" in result.stderr
    assert_same_data(tmp_path / "a", tmp_path / "b", "collect")
    # the shards still carry their own settings: other settings refuse the resume
    result = invoke(
        "collect", str(tiny_recipe), "--out", str(tmp_path / "b"), "--resume", "--set", "seed=3"
    )
    assert result.exit_code == 2 and "made with other settings" in result.stderr


# ---- full disk, unwritable folder ---------------------------------------------------------
def _tmpfs(path: Path, size: str) -> bool:
    if os.geteuid() != 0:
        return False
    path.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True
    )
    return done.returncode == 0


@pytest.fixture
def small_disk(tmp_path, monkeypatch):
    """A folder whose disk fills after a few episodes: a small tmpfs where the test may mount
    one, else writes that fail with ENOSPC once a byte budget is spent. Yields (folder, grow)."""
    disk = tmp_path / "disk"
    if _tmpfs(disk, "160k"):
        yield (
            disk,
            lambda: subprocess.run(["mount", "-o", "remount,size=64m", str(disk)], check=True),
        )
        subprocess.run(["umount", "-l", str(disk)], check=False)
        return
    disk.mkdir(exist_ok=True)
    import insertctl.atomic as atomic

    budget = {"left": 160_000}
    real = atomic.os.replace

    def replace(src, dst):
        size = Path(src).stat().st_size
        if str(dst).startswith(str(disk)):
            if budget["left"] < size:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            budget["left"] -= size
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    yield disk, lambda: budget.update(left=10**12)


def test_a_full_disk_fails_naming_the_file_and_resume_continues_once_there_is_space(
    tiny_recipe, tmp_path, small_disk
):
    disk, grow = small_disk
    more = ("--set", "collect.episodes_per_object=12", *QUIET)
    result = invoke("collect", str(tiny_recipe), "--out", str(disk), *more)
    assert result.exit_code == 1, result.output
    assert "No space left on device" in result.stderr and f"{disk}/tiny/" in result.stderr
    no_traceback(result)
    shards = disk / "tiny" / "data" / "collect" / "shards"
    kept = len(list(shards.glob("*.episode.json")))
    assert 0 < kept < 24, "the disk must fill mid-stage"
    grow()
    run_cli("collect", str(tiny_recipe), "--out", str(disk), "--resume", *more)
    run_cli("collect", str(tiny_recipe), "--out", str(tmp_path / "whole"), *more)
    assert_same_data(tmp_path / "whole", disk, "collect")
    assert (
        json.loads((disk / "tiny" / "manifest.json").read_text())["stages"]["collect"][
            "resumed_from"
        ]
        == kept
    )


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_an_unwritable_output_folder_is_named(tiny_recipe, tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o500)
    result = invoke("collect", str(tiny_recipe), "--out", str(out), *QUIET)
    assert result.exit_code == 1 and str(out) in result.stderr
    no_traceback(result)


def test_a_write_that_fails_names_its_file_and_leaves_the_old_content(tmp_path, monkeypatch):
    from insertctl.atomic import WriteFailed, write_text

    target = tmp_path / "a.txt"
    write_text(target, "old")

    def full(self, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(WriteFailed) as info:
        write_text(target, "new")
    monkeypatch.undo()
    assert info.value.filename == str(target) and info.value.errno == errno.ENOSPC
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]


# ---- workers killed or crashing -----------------------------------------------------------
def _worker_pids(parent: int) -> list[int]:
    pids = []
    for child in Path(f"/proc/{parent}/task/{parent}/children").read_text().split():
        try:
            cmd = Path(f"/proc/{child}/cmdline").read_bytes()
        except FileNotFoundError:
            continue
        if b"spawn_main" in cmd:
            pids.append(int(child))
    return pids


def _kill_a_worker_mid_stage(
    tiny_recipe, out: Path, *extra: str, workers: int = 2, episodes: int = 8
) -> subprocess.CompletedProcess:
    """SIGKILL one of the collect stage's `workers` worker processes after 2 episodes."""
    cmd = (
        "--quiet",
        "--workers",
        str(workers),
        "--set",
        f"collect.episodes_per_object={episodes}",
        *extra,
    )
    proc = start_collect(tiny_recipe, out, *cmd)
    pids = _worker_pids(proc.pid)
    assert len(pids) == workers, "the stage runs its episodes in worker processes"
    os.kill(pids[0], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=120)
    return subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)


def _collect(tiny_recipe, out: Path, episodes: int, *extra: str) -> None:
    run_cli(
        "collect",
        str(tiny_recipe),
        "--out",
        str(out),
        "--set",
        f"collect.episodes_per_object={episodes}",
        *QUIET,
        *extra,
    )


def test_a_killed_worker_fails_the_run_naming_its_episode_and_resume_continues(
    tiny_recipe, tmp_path
):
    done = _kill_a_worker_mid_stage(tiny_recipe, tmp_path / "k")
    assert done.returncode == 1, done.stderr
    assert (
        "worker process killed by SIGKILL; finished episodes are kept, use --resume" in done.stderr
    )
    assert "error: collect episode " in done.stderr and "Traceback" not in done.stderr
    _collect(tiny_recipe, tmp_path / "k", 8, "--resume")
    _collect(tiny_recipe, tmp_path / "w", 8)
    assert_same_data(tmp_path / "w", tmp_path / "k", "collect")


def test_with_retries_a_killed_workers_episode_runs_again_in_a_fresh_worker(tiny_recipe, tmp_path):
    done = _kill_a_worker_mid_stage(tiny_recipe, tmp_path / "k", "--retries", "1")
    assert done.returncode == 0, done.stderr
    assert (
        "worker process killed by SIGKILL; re-running it in a fresh worker (1 of 1)" in done.stderr
    )
    _collect(tiny_recipe, tmp_path / "w", 8)
    assert_same_data(tmp_path / "w", tmp_path / "k", "collect")
    manifest = json.loads((tmp_path / "k" / "tiny" / "manifest.json").read_text())
    assert manifest["stages"]["collect"]["episodes"] == 16


def test_a_crashing_episode_fails_the_run_naming_it(tiny_recipe, tmp_path, monkeypatch):
    from insertctl.glance.vertical_press import VerticalPress

    real, calls = VerticalPress.run, {"n": 0}

    def flaky(self, scene):
        calls["n"] += 1
        if calls["n"] == 2:
            raise RuntimeError("sensor cable cut")
        return real(self, scene)

    monkeypatch.setattr(VerticalPress, "run", flaky)
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path / "once"), *QUIET)
    assert result.exit_code == 1
    assert (
        "error: collect episode 0 (cuboid): RuntimeError: sensor cable cut; finished episodes are kept"
        in result.stderr
    )


def test_one_worker_with_retries_is_a_process_whose_death_costs_one_episode(tiny_recipe, tmp_path):
    done = _kill_a_worker_mid_stage(
        tiny_recipe, tmp_path / "k", "--retries", "1", workers=1, episodes=6
    )
    assert done.returncode == 0, done.stderr
    assert (
        "worker process killed by SIGKILL; re-running it in a fresh worker (1 of 1)" in done.stderr
    )
    _collect(tiny_recipe, tmp_path / "w", 6)
    assert_same_data(tmp_path / "w", tmp_path / "k", "collect")


class FakePool:
    """Slots that answer from a script: {episode_id: [kind of 1st try, kind of 2nd, ...]}."""

    lost_retries = 0

    def __init__(self, script: dict[int, list[str]]) -> None:
        self.script = {k: list(v) for k, v in script.items()}
        self.tasks: dict[int, object] = {}
        self.started = self.replaced = 0
        self.closed = False

    def start(self, n):
        self.started = n
        return list(range(n))

    def submit(self, slot, task):
        self.tasks[slot] = task

    def wait(self, busy):
        slot = busy[0]
        task = self.tasks.pop(slot)
        kinds = self.script.get(task.episode_id, [])
        kind = kinds.pop(0) if kinds else "done"
        payload = {"done": (task, {"id": task.episode_id}, []), "error": ("RuntimeError: boom", "tb"),
                   "lost": "worker process killed by SIGKILL", "start_failed": ("ImportError: x", "tb")}[kind]  # fmt: skip
        return [(slot, kind, payload)]

    def replace(self, slot):
        self.replaced += 1
        return 100 + self.replaced

    def close(self, abort=False):
        self.closed = True


def _tasks(n):
    from insertctl.episodes.task import EpisodeTask

    return [EpisodeTask("collect", k, "cuboid", 0, k, 0) for k in range(n)]


def test_the_scheduler_reruns_failed_episodes_within_their_budget_and_yields_each_once():
    from insertctl.runner.backend import schedule

    pool = FakePool({1: ["error", "lost"], 3: ["lost"]})
    done = [t.episode_id for t, _, _ in schedule(pool, 2, _tasks(5), retries=2)]
    assert sorted(done) == [0, 1, 2, 3, 4] and len(done) == 5
    assert pool.started == 2 and pool.replaced == 3 and pool.closed


def test_the_scheduler_fails_past_the_budget_and_on_a_worker_that_cannot_start():
    from insertctl.errors import RunFailure
    from insertctl.runner.backend import schedule

    pool = FakePool({2: ["error", "error"]})
    with pytest.raises(
        RunFailure,
        match=r"collect episode 2 \(cuboid\): RuntimeError: boom \(after 1 re-runs\); finished episodes are kept",
    ):
        list(schedule(pool, 1, _tasks(4), retries=1))
    assert pool.closed
    with pytest.raises(RunFailure, match="worker could not start: ImportError: x"):
        list(schedule(FakePool({0: ["start_failed"]}), 1, _tasks(2), retries=3))
    lost = FakePool({0: ["lost"]})
    lost.lost_retries = 3  # as on Ray: a lost actor's episode runs again even with --retries 0
    assert len(list(schedule(lost, 1, _tasks(2), retries=0))) == 2


# ---- one line, or the traceback with --debug ----------------------------------------------
def test_an_unexpected_error_is_one_line_and_debug_shows_the_traceback(
    tiny_recipe, tmp_path, monkeypatch
):
    import insertctl.stages as stages

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(stages, "_hash", broken)
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(
        "error: insertctl collect failed with an unexpected ZeroDivisionError at insertctl/stages.py:"
    )
    assert lines[0].endswith("division by zero; run again with --debug for the traceback")
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), "--debug", *QUIET)
    assert result.exit_code == 1 and "Traceback (most recent call last)" in result.stderr
    assert not (tmp_path / "tiny").exists()


def test_debug_shows_a_workers_traceback(tiny_recipe, tmp_path, monkeypatch):
    from insertctl.glance.vertical_press import VerticalPress

    def broken(self, scene):
        raise RuntimeError("sensor cable cut")

    monkeypatch.setattr(VerticalPress, "run", broken)
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), *QUIET)
    assert "Traceback" not in result.stderr
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), "--debug", *QUIET)
    assert result.exit_code == 1 and "in broken" in result.stderr and "Traceback" in result.stderr


def test_ray_backend_without_ray_is_an_input_error_naming_the_extra(
    tiny_recipe, tmp_path, monkeypatch
):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "ray" else real(name, *a)
    )
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), "--backend", "ray")
    assert result.exit_code == 2 and "pip install 'insertctl[ray]'" in result.stderr
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), "--backend", "spark")
    assert result.exit_code == 2 and "--backend: 'spark' is not one of local, ray" in result.stderr
    result = invoke("collect", str(tiny_recipe), "--out", str(tmp_path), "--address", "auto")
    assert result.exit_code == 2 and "--address: only with --backend ray" in result.stderr
    assert not (tmp_path / "tiny").exists()
