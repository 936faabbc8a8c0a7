"""The glance loop's report: the insertion table (success and glances per object and
controller) beside the paper's, and its figure."""

from __future__ import annotations

from insertctl.atomic import write_text
from insertctl.report.claims import is_ceiling
from insertctl.report.figures import success_figure
from insertctl.report.references import REFERENCES
from insertctl.report.tables import insertion_table, to_markdown


def report(ctx, episodes, models=None):
    table = insertion_table(episodes, ctx.recipe.report.reference)
    tables = ctx.run.tables
    write_text(tables / "insertion.csv", table.to_csv(index=False))
    write_text(
        tables / "insertion.md", header(ctx, "insertion") + to_markdown(table) + _legend(ctx)
    )
    figure = ctx.run.figures / "success.png"
    if ctx.recipe.report.figures:
        success_figure(table, figure)
    else:
        figure.unlink(missing_ok=True)  # a figure of an older table would mislead
    return table


def header(ctx, title: str) -> str:
    r = ctx.recipe
    return f"# {r.name}: {title}\n\n{r.description.strip()}\n\n" if r.description else ""


def _legend(ctx) -> str:
    lines = [
        "",
        "success_%: over valid episodes; glances_success: mean glances of successful episodes; "
        "glances_all: over all valid episodes; invalid: NaN or exploding state.",
    ]
    if ctx.recipe.report.reference != "none":
        lines.append(
            f"paper_*: {REFERENCES[ctx.recipe.report.reference][0]} (real robot, compliant hand), for comparison only."
        )
    if any(is_ceiling(c.key) for c in ctx.recipe.controllers()):
        lines.append(
            "oracle: not in the paper, a ceiling: each move by the object's true error (off by the noise its label or recipe gives), what the hand and the contact allow from a perfect localisation; the claims compare the paper's methods only."
        )
    return "\n".join(lines) + "\n"
