"""A run's report: the paper table its recipe names (`report.reference`, one of
`insertctl.parts.PAPER_TABLES`), or its episode kind's own table where it names none.

The registry entry of a paper table says which report writes it, what its main table is
called and how a recipe's variants join; the episode kind gives the report, the main table's
name and the join where no paper table is named. Stages call these three and nothing else."""

from __future__ import annotations

import pandas as pd

from insertctl import parts
from insertctl.atomic import write_text
from insertctl.episodes.kind import kind_of
from insertctl.registry import Entry, load_target
from insertctl.report.tables import to_markdown


def paper_table(recipe) -> Entry | None:
    """The registered paper table a recipe names; None for `none`."""
    ref = recipe.report.reference
    return None if ref == "none" else parts.PAPER_TABLES.get(ref)


def table_name(recipe) -> str:
    """The report's main table: tables/<name>.{csv,md}."""
    entry = paper_table(recipe)
    if entry is None:
        return kind_of(recipe).default_table
    return entry.meta.get("main_table", entry.name)


def report(ctx, episodes: pd.DataFrame, models: dict) -> pd.DataFrame:
    """Tables and figures from the eval episodes (and the trained models the eval stage
    used, checked by the stage); the main table."""
    entry = paper_table(ctx.recipe)
    target = entry.target if entry is not None else kind_of(ctx.recipe).report_target
    return load_target(target)(ctx, episodes, models)


def join(parent, variants: list) -> pd.DataFrame:
    """The table of a recipe with variants (`parent`: its context, `variants`: theirs, in the
    recipe's order)."""
    entry = paper_table(parent.recipe)
    target = (entry.meta.get("join") if entry is not None else None) or kind_of(
        parent.recipe
    ).join_target
    if target:
        return load_target(target)(parent, variants)
    return stack_variants(parent, variants)


def stack_variants(parent, variants: list) -> pd.DataFrame:
    """The variants' main tables one under another, with a `variant` column first."""
    frames = []
    for ctx in variants:
        frame = pd.read_csv(ctx.run.tables / f"{table_name(ctx.recipe)}.csv")
        frame.insert(0, "variant", ctx.variant)
        frames.append(frame)
    table = pd.concat(frames, ignore_index=True)
    name = table_name(parent.recipe)
    write_text(parent.run.tables / f"{name}.csv", table.to_csv(index=False))
    r = parent.recipe
    head = f"# {r.name}\n\n{r.description.strip()}\n\n" if r.description else f"# {r.name}\n\n"
    write_text(parent.run.tables / f"{name}.md", head + to_markdown(table))
    return table
