"""The insertion table: success rate and mean glances per object and controller."""

from __future__ import annotations

import pandas as pd

from insertctl.report.references import REFERENCES


def insertion_table(episodes: pd.DataFrame, reference: str = "none") -> pd.DataFrame:
    rows = []
    ref = REFERENCES.get(reference, (None, {}))[1]
    order = {name: i for i, name in enumerate(dict.fromkeys(episodes["controller"]))}
    for (controller, obj), g in episodes.groupby(["controller", "object_name"], sort=False):
        valid = g[~g["invalid"]]
        ok = valid[valid["success"]]
        row = {
            "controller": controller,
            "object": obj,
            "episodes": len(g),
            "invalid": int(g["invalid"].sum()),
            "success_%": round(100.0 * len(ok) / len(valid), 1) if len(valid) else float("nan"),
            "glances_success": round(float(ok["n_glances"].mean()), 2) if len(ok) else float("nan"),
            "glances_all": round(float(valid["n_glances"].mean()), 2)
            if len(valid)
            else float("nan"),
        }
        if reference != "none":
            paper = ref.get(obj, {}).get(controller)
            row["paper_success_%"] = paper[0] if paper else float("nan")
            row["paper_glances"] = paper[1] if paper else float("nan")
        rows.append(row)
    table = pd.DataFrame(rows)
    table["_o"] = table["controller"].map(order)
    return (
        table.sort_values(["_o", "object"], kind="stable").drop(columns="_o").reset_index(drop=True)
    )


def to_markdown(table: pd.DataFrame) -> str:
    cols = list(table.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in table.iterrows():
        lines.append("| " + " | ".join(fmt(r[c]) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def fmt(v) -> str:
    """Table cell text: NaN as a dash, floats without trailing zeros."""
    if isinstance(v, float):
        return "–" if v != v else f"{v:g}"
    return str(v)
