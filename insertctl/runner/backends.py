"""The backends by name, as `--backend` picks them."""

from __future__ import annotations

from insertctl.runner.backend import Backend, LocalBackend
from insertctl.runner.ray_backend import RayBackend

BACKENDS = ("local", "ray")


def make_backend(
    name: str = "local", workers: int = 1, retries: int = 0, address: str | None = None
) -> Backend:
    if name == "ray":
        return RayBackend(workers, retries, address)
    return LocalBackend(workers, retries)
