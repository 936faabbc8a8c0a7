"""A run's report: the paper table its recipe names (`report.reference`, one of
`insertctl.parts.PAPER_TABLES`), or its episode kind's own table where it names none.

The registry entry of a paper table says which report writes it, what its main table is
called and how a recipe's variants join; the episode kind gives the report, the main table's
name and the join where no paper table is named. Stages call these three and nothing else."""

from __future__ import annotations

import math

import pandas as pd

from insertctl import parts
from insertctl.atomic import write_text
from insertctl.episodes.kind import kind_of
from insertctl.registry import Entry, load_target
from insertctl.report.tables import to_markdown
from insertctl.stats import wilson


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
    if parent.recipe.train.replicates > 1:
        return pool_replicates(parent, variants)
    if target:
        return load_target(target)(parent, variants)
    return stack_variants(parent, variants)


_BOUNDS = ("_lo", "_hi", "_lo_%", "_hi_%")


def pooled_replicates(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """One table from the same table of several replicates (the same rows in the same order):
    the columns every replicate has alike (labels, the paper's figures) as they are; each
    other number's mean over the replicates; for a success rate (`successes` of `trials`)
    the mean rate over the replicates, their standard deviation, least and greatest, and the
    Wilson interval of all their episodes pooled. Other columns that differ between
    replicates (text, one replicate's interval bounds) are left out."""
    first = frames[0]
    # the rows' labels: the leading columns that are not numbers (controller, object, ...)
    labels = []
    for col in first.columns:
        if pd.api.types.is_numeric_dtype(first[col]):
            break
        labels.append(col)
    for f in frames[1:]:
        if list(f.columns) != list(first.columns) or len(f) != len(first):
            raise ValueError("the replicates' tables differ in their columns or rows")
        if not all(f[c].equals(first[c]) for c in labels):
            raise ValueError(f"the replicates' tables differ in their rows ({', '.join(labels)})")
    out = {}
    for col in first.columns:
        same = all(f[col].equals(first[col]) for f in frames[1:])
        numeric = all(pd.api.types.is_numeric_dtype(f[col]) for f in frames)
        if same and not (numeric and col in ("successes", "trials", "success_%")):
            out[col] = first[col]
        elif numeric and not col.endswith(_BOUNDS):
            out[col] = pd.concat([f[col] for f in frames], axis=1).mean(axis=1)
    table = pd.DataFrame(out)
    if {"successes", "trials"} <= set(first.columns):
        rates = pd.concat(
            [100.0 * f["successes"] / f["trials"].where(f["trials"] > 0) for f in frames], axis=1
        )
        successes = sum(f["successes"] for f in frames).astype(int)
        trials = sum(f["trials"] for f in frames).astype(int)
        bounds = [wilson(int(k), int(n)) if n else (math.nan, math.nan)
                  for k, n in zip(successes, trials, strict=True)]  # fmt: skip
        table["successes"], table["trials"] = successes, trials
        table["success_%"] = rates.mean(axis=1)
        table["success_sd_%"] = rates.std(axis=1, ddof=1)
        table["success_min_%"], table["success_max_%"] = rates.min(axis=1), rates.max(axis=1)
        table["success_lo_%"] = [100.0 * lo for lo, _ in bounds]
        table["success_hi_%"] = [100.0 * hi for _, hi in bounds]
        table["success"] = [
            f"{m:.0f} % ± {sd:.0f} [{lo:.0f}, {hi:.0f}]" if n and sd == sd else "–"
            for m, sd, lo, hi, n in zip(table["success_%"], table["success_sd_%"],
                                        table["success_lo_%"], table["success_hi_%"], trials,
                                        strict=True)
        ]  # fmt: skip
        spread = ["success_sd_%", "success_min_%", "success_max_%"]
        cols = [c for c in table.columns if c not in spread]
        at = cols.index("success_%") + 1
        table = table[cols[:at] + spread + cols[at:]]
    table.insert(0, "replicates", len(frames))
    return table


def pool_replicates(parent, variants: list) -> pd.DataFrame:
    """The report of a recipe with train.replicates: the replicates' tables of the
    reference's layout pooled (`pooled_replicates`), and the paper's claims checked on the
    means where the paper table says how."""
    entry = paper_table(parent.recipe)
    name = entry.name if entry is not None else table_name(parent.recipe)
    tables = parent.run.tables
    r = parent.recipe
    n = len(variants)
    seeds = [c.recipe.train.seed for c in variants]
    head = f"# {r.name}\n\n" + (f"{r.description.strip()}\n\n" if r.description else "")
    main = table_name(parent.recipe)
    if main != name:  # the main table too (its own columns pooled the same way)
        frames = [pd.read_csv(ctx.run.tables / f"{main}.csv") for ctx in variants]
        pooled = pooled_replicates(frames)
        write_text(tables / f"{main}.csv", pooled.to_csv(index=False))
        text = head + to_markdown(pooled.drop(columns=["replicates"]).round(2))
        write_text(tables / f"{main}.md", text + f"\nMeans over {n} replicates; `{name}.md` has their spread and the pooled intervals.\n")  # fmt: skip
    frames = [pd.read_csv(ctx.run.tables / f"{name}.csv") for ctx in variants]
    table = pooled_replicates(frames)
    write_text(tables / f"{name}.csv", table.to_csv(index=False))
    text = head + to_markdown(table.drop(columns=["replicates"]).round(2))
    text += (
        f"\nOver {n} replicates ({', '.join(c.variant for c in variants)}: the models trained "
        f"again with train.seed {', '.join(map(str, seeds))} "
        "on the same data, evaluated from the same starts); each replicate's own "
        "tables are in its folder. success: the mean rate over the replicates ± their standard "
        "deviation, [the Wilson 95 % interval of all their episodes pooled]; success_min, "
        "success_max: the least and greatest replicate; other numbers: means over the "
        "replicates that have them. The pooled interval counts every episode as its own; the "
        "replicates share their starts, so the spread is the measure of the seed's share.\n"
    )
    claims = entry.meta.get("claims") if entry is not None else None
    if claims:
        verdicts = load_target(claims)(entry.name, table)
        write_text(tables / "claims.csv", verdicts.to_csv(index=False))
        text += "\n## Claims, on the means over the replicates\n\n" + to_markdown(verdicts)
    write_text(tables / f"{name}.md", text)
    return table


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
