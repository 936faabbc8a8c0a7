"""Atomic file writes: write beside the target, fsync, then rename over it."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_MODE = 0o666 & ~_umask()  # what a plain open() would give (mkstemp makes 0600)


def write_atomic(path: Path, writer: Callable[[Path], None]) -> None:
    """A reader sees the old file or the whole new one, never a part; a kill leaves at most a
    `.tmp-*` file beside it, which the stages clear."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".tmp-{path.name}.", dir=path.parent)
    except OSError as exc:
        raise WriteFailed(path, exc) from exc
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        writer(tmp_path)
        os.chmod(tmp_path, _MODE)
        with open(tmp_path, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp_path, path)
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)  # the rename itself survives a power cut
        finally:
            os.close(dir_fd)
    except OSError as exc:  # a full disk, a read-only folder: name the file, not the temp
        raise WriteFailed(path, exc) from exc
    finally:
        tmp_path.unlink(missing_ok=True)


class WriteFailed(OSError):
    """A write that did not happen; the target keeps its old content (or stays absent)."""

    def __init__(self, path: Path, exc: OSError) -> None:
        super().__init__(exc.errno, exc.strerror or str(exc), str(path))


def write_text(path: Path, text: str) -> None:
    write_atomic(path, lambda p: p.write_text(text))


def write_json(path: Path, data: Any) -> None:
    write_text(path, json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")


def write_parquet(path: Path, frame: Any) -> None:
    write_atomic(path, lambda p: frame.to_parquet(p, index=False))
