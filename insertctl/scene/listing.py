"""The object listing of `insertctl objects` (and of the README)."""

from __future__ import annotations

from insertctl.objects.spec import ObjectSpec
from insertctl.recipe.schema import Recipe
from insertctl.scene import probe
from insertctl.scene.scene import InsertionScene

COLUMNS = [
    "name",
    "paper",
    "role",
    "shape",
    "height mm",
    "mass g",
    "friction",
    "clearance mm",
    "simulated mm",
]


def describe_shape(spec: ObjectSpec) -> str:
    dims = ", ".join(
        f"{k.removesuffix('_mm')} {v:g}" if isinstance(v, float) else f"{k} {v}"
        for k, v in spec.shape.model_dump().items()
        if k not in ("type", "vertices_mm")
    )
    if spec.head:
        dims += f"; head +{spec.head.wider_by_mm:g} × {spec.head.height_mm:g}"
    return f"{spec.shape.type} ({dims})"


def felt_clearance_mm(spec: ObjectSpec) -> float:
    """Free sideways travel of the centred, inserted object at its simulated clearance."""
    recipe = Recipe.model_validate(
        {"name": "probe", "scene": {"objects": [spec.name]}, "controller": {"name": "random"}}
    )
    with InsertionScene(recipe, {spec.name: spec}) as scene:
        return probe.sideways_travel(scene, spec.name) * 1e3


def object_rows(library: dict[str, ObjectSpec], probe: bool = False) -> list[list[str]]:
    rows = []
    for spec in library.values():
        clear = ", ".join(f"{c:g}" for c in [spec.clearance_mm, *spec.other_clearances_mm])
        row = [
            spec.name,
            spec.paper,
            spec.role,
            describe_shape(spec),
            f"{spec.height_mm:g}",
            f"{spec.mass_g:g}",
            f"{spec.friction:g}",
            clear,
            f"{spec.sim_clearance_mm:g}",
        ]
        rows.append(row + ([f"{felt_clearance_mm(spec):.3f}"] if probe else []))
    return rows


def to_markdown(columns: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"
