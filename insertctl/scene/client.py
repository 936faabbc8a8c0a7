"""One pybullet DIRECT client, bound to its id: every call passes physicsClientId."""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
from typing import Any


@functools.cache
def _libc():
    import ctypes

    return ctypes.CDLL(None)


def _flush_c_stdio() -> None:
    """C's stdio buffers what goes to a file or pipe; flush it while the descriptor is held,
    or a line printed inside the block would come out after it."""
    _libc().fflush(None)


@contextlib.contextmanager
def held_output(fd: int, drop: tuple[str, ...] = ()):
    """Hold what C code writes to file descriptor `fd` (1 or 2) inside the block, then pass it
    on but for the lines that start with one of `drop`: pybullet prints banners straight to
    the descriptor, which would land in the middle of tables, progress bars and error lines.
    Where the descriptor cannot be held (a closed stream), the block runs as it is."""
    stream = sys.stdout if fd == 1 else sys.stderr
    held = saved = None
    try:
        if stream is not None:
            stream.flush()
        _flush_c_stdio()
        held = tempfile.TemporaryFile()
        saved = os.dup(fd)
    except (OSError, ValueError):
        if held is not None:
            held.close()
        saved = None
    if saved is None:
        yield
        return
    try:
        os.dup2(held.fileno(), fd)
        try:
            yield
        finally:
            _flush_c_stdio()
            os.dup2(saved, fd)
    finally:
        os.close(saved)
        with held:
            held.seek(0)
            text = held.read().decode(errors="replace")
        kept = [line for line in text.splitlines(keepends=True) if not line.startswith(drop)]
        if kept and stream is not None:
            with contextlib.suppress(OSError, ValueError):
                stream.write("".join(kept))
                stream.flush()


def import_pybullet():
    """Import pybullet without its build-date banner, which its C code writes to stderr at
    import. If the import fails, what it wrote is passed on."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with held_output(2, drop=("pybullet build time",)):
        import pybullet
    return pybullet


class BulletClient:
    """`client.stepSimulation()` calls `pybullet.stepSimulation(physicsClientId=client.id)`.

    Bound functions are cached on first use so hot loops pay one attribute lookup. The
    process's first client (id 0, every worker's one) calls pybullet's functions as they are,
    whose client id defaults to 0: a bound partial costs 0.2-0.4 us a call, five times per
    physics step of a hand. Use as a context manager; nothing is kept in module globals.
    """

    def __init__(self, gui: bool = False) -> None:
        pybullet = import_pybullet()
        self._pb = pybullet
        self.id = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if self.id < 0:
            raise RuntimeError("cannot connect to pybullet")

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._pb, name)
        if callable(attr) and self.id != 0:
            attr = functools.partial(attr, physicsClientId=self.id)
        self.__dict__[name] = attr
        return attr

    def close(self) -> None:
        if self.id >= 0:
            self._pb.disconnect(physicsClientId=self.id)
            self.id = -1
            # the cached functions named the closed client's id: a later call must fail, not
            # reach whichever client has that id next
            for name in [k for k in self.__dict__ if k not in ("_pb", "id")]:
                del self.__dict__[name]

    def __enter__(self) -> BulletClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
