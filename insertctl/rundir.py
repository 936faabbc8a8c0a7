"""The run folder `<out>/<recipe name>/` and its manifest.

recipe.resolved.yaml, manifest.json, data/<stage>/ (parquet), models/, tables/, figures/.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

from insertctl.atomic import write_atomic, write_json, write_text
from insertctl.errors import DamagedFile, InvalidInput, RunFailure

CODE_PATHS = ["insertctl", "recipes", "objects", "pyproject.toml"]
PACKAGES = [
    "insertctl",
    "pybullet",
    "numpy",
    "pandas",
    "pyarrow",
    "pydantic",
    "shapely",
    "scikit-learn",
    "torch",
    "typer",
]


def git_commit() -> dict:
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5
        )
        # only what makes the numbers counts: a run rewriting results/ or an edited README
        # leaves the code clean
        dirty = subprocess.run(
            [
                "git",
                "--no-optional-locks",
                "status",
                "--porcelain",
                "--",
                *CODE_PATHS,
            ],  # untracked code counts too
            cwd=root,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    if head.returncode != 0:
        return {"commit": None, "dirty": None}
    return {"commit": head.stdout.strip(), "dirty": bool(dirty.stdout.strip())}


def versions() -> dict:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def kernels() -> dict:
    """The CPU kernels the numbers came from: the mode (INSERTCTL_KERNELS), numpy's OpenBLAS
    (the architecture it picked, and OPENBLAS_CORETYPE where set) and its SIMD level, and,
    where torch is loaded, its CPU capability and oneDNN's and MKL's switches where set. Two runs
    on different kernels can differ in their last bits, and through contact and training by
    more: `insertctl compare` says so beside its verdict."""
    import sys

    out: dict = {
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "mode": os.environ.get("INSERTCTL_KERNELS", "native"),
    }
    try:  # numpy's best SIMD level in use (its runtime dispatch; AVX-512 ones can be disabled)
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

        used = [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]
        out["numpy_simd"] = used[-1] if used else "baseline"
    except Exception:  # noqa: BLE001 - a record, never a reason to fail a run
        pass
    try:
        from threadpoolctl import threadpool_info

        blas = [i for i in threadpool_info() if i.get("internal_api") == "openblas"]
        out["openblas"] = blas[0].get("architecture") if blas else None
    except Exception:  # noqa: BLE001 - a record, never a reason to fail a run
        out["openblas"] = None
    torch = sys.modules.get("torch")
    if torch is not None:
        try:
            out["torch_cpu"] = torch.backends.cpu.get_cpu_capability()
        except Exception:  # noqa: BLE001 - a record, never a reason to fail a run
            out["torch_cpu"] = None
        # oneDNN's and MKL's dispatch have no query: the switches they were started with
        for name in ("ONEDNN_MAX_CPU_ISA", "MKL_CBWR"):
            if name in os.environ:
                out[name.lower()] = os.environ[name]
    return out


class RunDir:
    def __init__(self, out: Path, name: str, command: str = "") -> None:
        self.root = out / name
        self.command = command

    def stage_dir(self, stage: str) -> Path:
        return self.root / "data" / stage

    @property
    def models(self) -> Path:
        return self.root / "models"

    @property
    def tables(self) -> Path:
        return self.root / "tables"

    @property
    def figures(self) -> Path:
        return self.root / "figures"

    @property
    def manifest_path(self) -> Path:
        return self.root / "manifest.json"

    def manifest(self) -> dict:
        """The manifest so far. A damaged one (it is a record, not an input) is kept aside as
        manifest.json.damaged and started anew, with a warning."""
        path = self.manifest_path
        if not path.exists():
            return {}
        try:
            m = read_json(path, "")
            if isinstance(m, dict):
                return m
        except DamagedFile:
            pass
        aside = path.with_name(path.name + ".damaged")
        os.replace(path, aside)
        print(f"{path}: damaged; kept as {aside.name} and started anew", file=sys.stderr)
        return {}

    def clear_temps(self) -> None:
        """Remove the `.tmp-*` files that writes interrupted by a kill left (the run lock
        guarantees no other run is writing them)."""
        if self.root.exists():
            for stale in self.root.rglob(".tmp-*"):
                stale.unlink(missing_ok=True)

    def begin(self, resolved_yaml: str, seed: int, objects: dict) -> None:
        self.clear_temps()
        write_text(self.root / "recipe.resolved.yaml", resolved_yaml)
        import yaml

        write_text(self.root / "objects.resolved.yaml", yaml.safe_dump(objects, sort_keys=False))
        m = self.manifest()
        m.update({"seed": seed, "code": git_commit(), "versions": versions()})
        m.setdefault("stages", {})
        write_json(self.manifest_path, m)

    def drop_stages(self, stages) -> None:
        """Remove these stages' records: a stage that runs again makes them stale."""
        m = self.manifest()
        if any(stage in m.get("stages", {}) for stage in stages):
            for stage in stages:
                m["stages"].pop(stage, None)
            write_json(self.manifest_path, m)

    def record_stage(self, stage: str, started: float, **info) -> None:
        m = self.manifest()
        code = git_commit()
        m.setdefault("stages", {})[stage] = {
            "command": self.command,
            "finished_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "wall_s": round(time.time() - started, 3),
            "code": code,  # the code that made this stage's outputs
            "kernels": kernels(),  # and the CPU kernels it ran on
            **info,
        }
        m["code"] = code
        write_json(self.manifest_path, m)


def read_json(path: Path, remedy: str):
    """JSON written by a stage; a file that does not parse is `DamagedFile` naming it."""
    try:
        text = path.read_bytes().decode()
        if not text.strip():
            raise DamagedFile(path, "empty file", remedy)
        return json.loads(text)
    except UnicodeDecodeError:
        raise DamagedFile(path, "not text", remedy) from None
    except json.JSONDecodeError as exc:
        raise DamagedFile(path, f"not JSON: {exc.msg} at line {exc.lineno}", remedy) from None


# what to do about damaged collected rows (the stages that read them say it)
COLLECT_REMEDY = "run `collect --resume` to rebuild it"


def read_table(path: Path, remedy: str):
    """A parquet file written by a stage; truncated, empty or garbage is `DamagedFile`."""
    import pandas as pd
    import pyarrow as pa

    if path.stat().st_size == 0:  # a missing or unreadable file is an OSError, not damage
        raise DamagedFile(path, "empty file", remedy)
    try:
        return pd.read_parquet(path)
    except (pa.ArrowException, ValueError, OSError) as exc:
        if isinstance(exc, OSError) and exc.errno is not None:
            raise  # a real I/O error; pyarrow's format errors come as OSError without errno
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DamagedFile(path, f"not a parquet table: {reason}", remedy) from None


def write_model(models_dir: Path, name: str, record: dict, arrays: dict | None) -> None:
    """A fitted model: `<name>.json` (settings, fingerprint, small parameters) and, for a model
    with weights, `<name>.npz` beside it, written first; the record holds the npz's SHA-256, so
    a record never names weights it was not written with."""
    import hashlib
    import io

    import numpy as np

    record = dict(record)
    if arrays:
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        data = buf.getvalue()
        write_atomic(models_dir / f"{name}.npz", lambda p: p.write_bytes(data))
        record["arrays_sha256"] = hashlib.sha256(data).hexdigest()
    write_json(models_dir / f"{name}.json", record)


def read_models(models_dir: Path, names: list[str]) -> dict:
    """The fitted models by name, with their weights under "arrays" where they have any; a
    missing one is a run failure naming the stage to run."""
    import hashlib
    import io

    import numpy as np

    models = {}
    for name in names:
        path = models_dir / f"{name}.json"
        if not path.exists():
            raise RunFailure(f"{path}: model missing; run the train stage first")
        model = read_json(path, "run the train stage again")
        if not isinstance(model, dict) or "fingerprint" not in model:
            raise DamagedFile(path, "not a model record", "run the train stage again")
        if "arrays_sha256" in model:
            weights = path.with_suffix(".npz")
            if not weights.exists():
                raise RunFailure(f"{weights}: model weights missing; run the train stage again")
            data = weights.read_bytes()
            if hashlib.sha256(data).hexdigest() != model["arrays_sha256"]:
                raise DamagedFile(weights, "not the weights its record was written with",
                                  "run the train stage again")  # fmt: skip
            with np.load(io.BytesIO(data)) as npz:
                model = model | {"arrays": {k: npz[k] for k in npz.files}}
        models[name] = model
    return models


class RunLock:
    """One run at a time writes into a run folder: an exclusive `flock` on `<out>/.<name>.lock`,
    which holds the writer's pid and command. The kernel drops the lock when its process ends,
    however it ends, so a lock left by a killed run is stale and is taken over."""

    def __init__(self, out: Path, name: str, command: str) -> None:
        self.path = out / f".{name}.lock"
        self.folder = out / name
        self.command = command
        self.fd: int | None = None
        self.made_out = False

    @staticmethod
    def _holder(fd: int) -> dict:
        os.lseek(fd, 0, os.SEEK_SET)
        try:
            holder = json.loads(os.read(fd, 65536).decode() or "{}")
        except (UnicodeDecodeError, json.JSONDecodeError):
            return {}
        return holder if isinstance(holder, dict) else {}

    def acquire(self) -> None:
        import fcntl
        import socket

        self.made_out = False
        for attempt in range(10):
            try:  # a run ending now may remove the (empty) folder between these two calls
                if not self.path.parent.exists():
                    self.path.parent.mkdir(parents=True, exist_ok=True)
                    self.made_out = True
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except FileNotFoundError:
                if attempt == 9:
                    raise
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = self._holder(fd)
                os.close(fd)
                raise InvalidInput(
                    [
                        f"{self.folder}: another insertctl run is writing here (pid {holder.get('pid', '?')}: {holder.get('command', '?')}); wait for it to end or stop it"
                    ]
                ) from None
            try:  # a run releasing the lock unlinks the file: hold the file the path names now
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        stale = self._holder(fd)
        if stale.get("pid"):
            print(
                f"{self.folder}: taking over the lock of an ended run (pid {stale['pid']}: {stale.get('command', '?')})",
                file=sys.stderr,
            )
        record = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "command": self.command,
            "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        }
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, json.dumps(record).encode())
        self.fd = fd

    def release(self) -> None:
        if self.fd is None:
            return
        self.path.unlink(missing_ok=True)
        os.close(self.fd)
        self.fd = None
        if self.made_out:  # leave no empty results folder behind a run that wrote nothing
            try:
                self.path.parent.rmdir()
            except OSError:
                pass

    def __enter__(self) -> RunLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()
