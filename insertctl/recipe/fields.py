"""Every recipe setting with its type, default and description (`insertctl fields`)."""

from __future__ import annotations

import typing

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from insertctl import parts
from insertctl.recipe.schema import Recipe


def _model_in(annotation) -> type[BaseModel] | None:
    for t in (annotation, *typing.get_args(annotation)):
        if isinstance(t, type) and issubclass(t, BaseModel):
            return t
    return None


def _type_name(annotation) -> str:
    text = getattr(annotation, "__name__", None) if not typing.get_args(annotation) else None
    return text or str(annotation).replace("typing.", "").replace("pathlib.", "")


def _default(field) -> str:
    if field.default_factory is not None:
        value = field.default_factory()
        return "(section)" if isinstance(value, BaseModel) else repr(value)
    return "required" if field.default is PydanticUndefined else repr(field.default)


# a setting's unit, from the end of its name (the longest suffix first)
UNITS = (
    ("_mm_per_n", "mm/N"), ("_n_per_mm", "N/mm"), ("_nm_per_rad", "N·m/rad"),
    ("_per_s", "1/s"), ("_mm_s", "mm/s"), ("_m_s", "m/s"), ("_deg_s", "°/s"), ("_rad_s", "rad/s"),
    ("_mm", "mm"), ("_m", "m"), ("_deg", "°"), ("_rad", "rad"), ("_nm", "N·m"), ("_n", "N"),
    ("_s", "s"), ("_hz", "Hz"), ("_g", "g"), ("_kg", "kg"), ("_px", "px"), ("_pct", "%"),
)  # fmt: skip


def unit_of(path: str) -> str:
    """The unit a setting's name gives (`hole.clearance_mm` → mm), or '' where it gives none."""
    name = path.rsplit(".", 1)[-1].lower()
    for suffix, unit in UNITS:
        if name.endswith(suffix):
            return unit
    return ""


def walk(model: type[BaseModel], prefix: str = "") -> list[tuple[str, str, str, str]]:
    """(dotted path, type, default, description) for every field, sections expanded; items
    of a list are `path.N.field` (as `--set` writes them)."""
    rows = []
    for name, field in model.model_fields.items():
        path = f"{prefix}{name}"
        sub = _model_in(field.annotation)
        if sub is not None and typing.get_origin(field.annotation) is list:
            rows.append((path, f"list[{sub.__name__}]", _default(field), field.description or ""))
            rows += walk(sub, path + ".N.")
        elif sub is not None and name != "params":
            rows.append((path, sub.__name__, _default(field), field.description or ""))
            rows += walk(sub, path + ".")
        else:
            rows.append(
                (path, _type_name(field.annotation), _default(field), field.description or "")
            )
    return rows


def all_fields() -> list[tuple[str, str, str, str]]:
    """The recipe's settings, then each registered part's parameters, under the first slot
    that names its registry (a controller's under `controller`)."""
    rows = walk(Recipe)
    shown: set[int] = set()
    for slot in parts.SLOTS:
        if id(slot.registry) in shown:
            continue
        shown.add(id(slot.registry))
        for name in slot.registry.names():
            rows += walk(slot.registry.get(name).params, f"{slot.item_path}.params[{name}].")
    return rows
