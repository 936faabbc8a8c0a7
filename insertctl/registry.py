"""Name → implementation registries.

Everything a recipe picks by name (robots, hands, sensors, glance primitives, controllers,
models, episode kinds, paper tables) resolves here; an unknown name fails recipe validation
and lists the valid names. Registration is declarative metadata only: the implementation and
its parameter model are named by dotted import path ("module:attr") and imported when first
used, so that the table of parts (`insertctl.parts`) sits below every layer it names and
validating a recipe imports neither pybullet nor torch.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from pydantic import BaseModel, ConfigDict


class NoParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def load_target(target: str) -> Any:
    """The object a "module:attr" path names."""
    module, attr = target.split(":")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class Entry:
    name: str
    target: str  # "module:attr", imported only when built
    params_target: str | type[BaseModel] = NoParams  # "module:attr" or the model itself
    summary: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def load(self) -> Any:
        return load_target(self.target)

    @cached_property
    def params(self) -> type[BaseModel]:
        """The parameter model (imported on first use)."""
        p = self.params_target
        return load_target(p) if isinstance(p, str) else p

    @property
    def provides(self) -> frozenset[str]:
        """The capabilities the part declares (meta `provides`): what a kind may need."""
        return frozenset(self.meta.get("provides", ()))


class Registry:
    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry] = {}

    def add(
        self,
        name: str,
        target: str,
        params: str | type[BaseModel] = NoParams,
        summary: str = "",
        **meta: Any,
    ) -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} registered twice")
        self._entries[name] = Entry(name, target, params, summary, meta)

    def names(self) -> list[str]:
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def get(self, name: str) -> Entry:
        if name not in self._entries:
            raise KeyError(self.unknown_message(name))
        return self._entries[name]

    def fitting(self, kind: str | None) -> list[str]:
        """The names that fit an episode kind (meta `kinds`; a part without it fits all)."""
        return [
            n
            for n in self.names()
            if kind is None or kind in self._entries[n].meta.get("kinds", (kind,))
        ]

    def unknown_message(self, name: str, kind: str | None = None) -> str:
        where = f" for episode kind {kind!r}" if kind and self.fitting(kind) != self.names() else ""
        return f"unknown {self.kind} {name!r}; valid{where}: {', '.join(self.fitting(kind))}"
