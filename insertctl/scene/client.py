"""One pybullet DIRECT client, bound to its id: every call passes physicsClientId."""

from __future__ import annotations

import functools
from typing import Any


def import_pybullet():
    """Import pybullet without its build-date banner, which its C code writes to stderr at
    import and which would land in the middle of tables, progress bars and error lines.
    If the import fails, what it wrote is passed on."""
    import os
    import sys
    import tempfile

    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), 2)
        try:
            import pybullet
        except BaseException:
            os.dup2(saved, 2)
            captured.seek(0)
            sys.stderr.write(captured.read().decode(errors="replace"))
            raise
        finally:
            os.dup2(saved, 2)
            os.close(saved)
    return pybullet


class BulletClient:
    """`client.stepSimulation()` calls `pybullet.stepSimulation(physicsClientId=client.id)`.

    Bound functions are cached on first use so hot loops pay one attribute lookup.
    Use as a context manager; nothing is kept in module globals.
    """

    def __init__(self, gui: bool = False) -> None:
        pybullet = import_pybullet()
        self._pb = pybullet
        self.id = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        if self.id < 0:
            raise RuntimeError("cannot connect to pybullet")

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._pb, name)
        if callable(attr):
            attr = functools.partial(attr, physicsClientId=self.id)
        self.__dict__[name] = attr
        return attr

    def close(self) -> None:
        if self.id >= 0:
            self._pb.disconnect(physicsClientId=self.id)
            self.id = -1

    def __enter__(self) -> BulletClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
