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

    def unknown_message(self, name: str) -> str:
        return f"unknown {self.kind} {name!r}; valid: {', '.join(self.names())}"
