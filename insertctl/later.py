"""Settings added after runs had been fingerprinted.

A stage's fingerprint hashes the recipe sections it reads, every default filled in. A field
added later would change the fingerprint of every earlier run, so that `--resume` redid them
and the committed runs no longer matched their recipes. A field declared with `added_later`
leaves the hash where it holds its default: earlier runs keep their fingerprints, and a recipe
that sets it gets new ones. Recipe sections and the params of registered parts alike.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

_MARK = "added_later"


def added_later(default: Any, **kwargs: Any) -> Any:
    """A pydantic Field (default, constraints, description) left out of fingerprints at its
    default."""
    return Field(default, json_schema_extra={_MARK: True}, **kwargs)


def _is_later(field) -> bool:
    extra = field.json_schema_extra
    return isinstance(extra, dict) and bool(extra.get(_MARK))


def drop_later_defaults(value: Any, dump: Any) -> None:
    """Remove from `dump` (value's `model_dump(mode="json")`) the added-later fields that hold
    their defaults, at any depth: sections, lists of parts, their params."""
    if isinstance(value, BaseModel):
        for name, field in type(value).model_fields.items():
            if name not in dump:
                continue
            if _is_later(field) and getattr(value, name) == field.default:
                del dump[name]
            else:
                drop_later_defaults(getattr(value, name), dump[name])
    elif isinstance(value, (list, tuple)) and isinstance(dump, list):
        for item, sub in zip(value, dump, strict=True):
            drop_later_defaults(item, sub)
    elif isinstance(value, dict) and isinstance(dump, dict):
        for key, item in value.items():
            if key in dump:
                drop_later_defaults(item, dump[key])
