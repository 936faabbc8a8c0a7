"""Name → implementation registries.

Everything a recipe picks by name (robots, hands, glance primitives, controllers, models)
resolves here; an unknown name fails recipe validation and lists the valid names.
Registration is declarative metadata only (a parameter model and a dotted import path), so
validating a recipe never imports pybullet or torch.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any

from pydantic import BaseModel, ConfigDict


class NoParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


@dataclass(frozen=True)
class Entry:
    name: str
    target: str  # "module:attr", imported only when built
    params: type[BaseModel] = NoParams
    summary: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def load(self) -> Any:
        module, attr = self.target.split(":")
        return getattr(importlib.import_module(module), attr)


class Registry:
    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, Entry] = {}

    def add(
        self,
        name: str,
        target: str,
        params: type[BaseModel] = NoParams,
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
