"""A Ray cluster of several nodes on this machine, on loopback addresses only (127.0.0.2 for
the head, 127.0.0.3 for the others): what the tests and the bench run the Ray backend on.

Ray turns the literal 127.0.0.1 into the machine's network address, so the nodes take other
addresses of the loopback range, which it leaves alone. Each node has its own temporary
folder; `stop` ends every process started under them, and nothing else on the machine.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HEAD_IP, NODE_IP = "127.0.0.2", "127.0.0.3"


def ray_env() -> dict:
    return os.environ | {"RAY_USAGE_STATS_ENABLED": "0", "RAY_DEDUP_LOGS": "0"}


def ray_cli() -> str:
    """This environment's `ray` command."""
    return str(Path(sys.executable).with_name("ray"))


def _free_port(host: str) -> int:
    with socket.socket() as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def pids_under(marks: list[str]) -> set[int]:
    """Running processes whose command line names one of `marks`, with their descendants."""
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
        parents[int(proc.name)] = int(ppid)
        if any(m in cmd for m in marks):
            roots.add(int(proc.name))
    found, grew = set(roots), True
    while grew:
        kids = {p for p, pp in parents.items() if pp in found} - found
        grew = bool(kids)
        found |= kids
    return found


def _signal_all(pids: set[int], sig: int) -> None:
    for pid in pids:
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            pass


class LoopbackCluster:
    def __init__(self) -> None:
        self.port = _free_port(HEAD_IP)
        self.address = f"{HEAD_IP}:{self.port}"
        self.dirs: list[Path] = []

    def _start(self, *args: str, cpus: int) -> None:
        # short: Ray's socket paths under it must fit AF_UNIX's 107 bytes
        folder = Path(tempfile.mkdtemp(prefix=f"icr{len(self.dirs)}-", dir="/tmp"))
        self.dirs.append(folder)
        done = subprocess.run(
            [ray_cli(), "start", *args, "--num-cpus", str(cpus), "--temp-dir", str(folder)]
            + ["--disable-usage-stats"],
            env=ray_env(),
            capture_output=True,
            text=True,
            timeout=120,
        )
        if done.returncode != 0:
            raise RuntimeError(f"ray start failed: {done.stdout[-2000:]}{done.stderr[-2000:]}")

    def head(self, cpus: int = 1) -> LoopbackCluster:
        # Ray's token authentication (on by default in recent releases): `ray.init()` makes
        # the token of a local cluster where none exists, `ray start` refuses to; make it
        # first, as ray.init would (~/.ray/auth_token, or RAY_AUTH_TOKEN_PATH), so that every
        # node and this process's driver share it. Nothing is printed (it prints the token).
        subprocess.run(
            [ray_cli(), "get-auth-token", "--generate"],
            env=ray_env(),
            capture_output=True,
            timeout=60,
        )
        self._start(
            "--head", "--port", str(self.port), "--node-ip-address", HEAD_IP,
            "--include-dashboard=false", cpus=cpus,
        )  # fmt: skip
        return self

    def add_node(self, cpus: int = 1) -> None:
        self._start("--address", self.address, "--node-ip-address", NODE_IP, cpus=cpus)

    def kill_node(self, index: int) -> None:
        """SIGKILL every process of node `index` (0 is the head), as a lost machine."""
        _signal_all(pids_under([str(self.dirs[index])]), signal.SIGKILL)

    def processes(self) -> set[int]:
        return pids_under([str(d) for d in self.dirs])

    def stop(self) -> None:
        # the raylets leave on SIGTERM; the GCS and the monitor need SIGKILL
        for sig, wait_s in ((signal.SIGTERM, 2.0), (signal.SIGKILL, 10.0)):
            _signal_all(self.processes(), sig)
            deadline = time.time() + wait_s
            while self.processes() and time.time() < deadline:
                time.sleep(0.2)
        for folder in self.dirs:
            shutil.rmtree(folder, ignore_errors=True)

    def __enter__(self) -> LoopbackCluster:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
