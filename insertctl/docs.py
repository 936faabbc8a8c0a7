"""The documentation's generated pages: made from the code each time the site is built
(`make docs`), so they cannot drift from it.

- `reference/recipe.md`: every recipe setting (`insertctl fields`), grouped by section, with
  its type, default, unit and description;
- `reference/objects.md`: the object catalogue (`insertctl objects`), each object's table row
  and its notes, from the YAML files under `objects/`.

The site's hook (`docs/hooks/build.py`) adds them, and the committed figures of `results/`, to
the site; the result tables enter the pages as snippets read from `results/` at build time.
"""

from __future__ import annotations

from insertctl.objects.library import PACKAGE_OBJECTS, load_library
from insertctl.recipe.fields import all_fields, unit_of

GENERATED = ("reference/recipe.md", "reference/objects.md")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def recipe_reference() -> str:
    rows = all_fields()
    out = [
        "# Recipe reference",
        "",
        "Every setting a recipe may hold, made from the schema when the site is built (the "
        "same list as `insertctl fields`). A dotted path is what `--set` takes; `N` is an item "
        "of a list; `params[NAME]` holds the parameters of the part named NAME (a robot, hand, "
        "sensor, glance, controller, model or episode kind). A unit is read from the setting's "
        "name (`_mm`, `_n`, `_deg`, …); – where it has none.",
        "",
    ]
    sections: dict[str, list[tuple[str, str, str, str]]] = {}
    for row in rows:
        head = row[0].split(".", 1)[0]
        sections.setdefault(head, []).append(row)
    for head, group in sections.items():
        out += [f"## `{head}`", "", "| setting | type | default | unit | description |",
                "|---|---|---|---|---|"]  # fmt: skip
        for path, kind, default, description in group:
            out.append(
                f"| `{_cell(path)}` | {_cell(kind)} | `{_cell(default)}` | "
                f"{unit_of(path) or '–'} | {_cell(description)} |"
            )
        out.append("")
    return "\n".join(out)


def object_catalogue() -> str:
    from insertctl.scene.listing import COLUMNS, object_rows  # pybullet: only when building

    lib = load_library(PACKAGE_OBJECTS)
    out = [
        "# Object catalogue",
        "",
        "Every object that ships in `objects/`, made from its YAML file when the site is built "
        "(the same table as `insertctl objects`): clearance mm is the nominal total clearance "
        "(the first is the default, the others are the papers' alternatives); simulated mm is "
        "what the simulated hole adds on top of it. "
        "`insertctl objects --probe` also measures the clearance felt in simulation.",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in object_rows(lib)]
    out.append("")
    for spec in lib.values():
        if spec.notes:
            out += [f"## `{spec.name}`", "", _cell(spec.notes.strip()), ""]
    return "\n".join(out)


def pages() -> dict[str, str]:
    """Each generated page's path in the site and its Markdown."""
    return {"reference/recipe.md": recipe_reference(), "reference/objects.md": object_catalogue()}
