"""Figures (matplotlib, Agg backend): success rate per object and controller."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from insertctl.atomic import write_atomic


def success_figure(table: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    objects = list(dict.fromkeys(table["object"]))
    controllers = list(dict.fromkeys(table["controller"]))
    width = 0.8 / max(len(controllers), 1)
    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(objects), 3.2), dpi=120)
    for i, c in enumerate(controllers):
        rows = table[table["controller"] == c].set_index("object")
        vals = [rows["success_%"].get(o, float("nan")) for o in objects]
        ax.bar([k + i * width for k in range(len(objects))], vals, width, label=f"{c} (sim)")
        if "paper_success_%" in rows:
            ref = [rows["paper_success_%"].get(o, float("nan")) for o in objects]
            ax.scatter(
                [k + i * width for k in range(len(objects))],
                ref,
                marker="_",
                s=300,
                color="black",
                zorder=3,
            )
    ax.set_xticks([k + width * (len(controllers) - 1) / 2 for k in range(len(objects))], objects)
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8)
    if "paper_success_%" in table:
        ax.set_title("bars: simulation; black ticks: paper", fontsize=9)
    fig.tight_layout()
    write_atomic(path, lambda p: fig.savefig(p, format="png"))
    plt.close(fig)
