"""`insertctl fidelity`: how far each committed paper table is from its paper.

Made only from the committed run folders (`results/<paper table>/`, the folder named for its
`report.reference`): their main table and their claims file. Per table:

- the claims: checked, held on the point estimates (`reproduced: yes`), settled (held, and the
  95 % intervals apart the way the paper says: `apart_95: yes`), contradicted (intervals apart
  the other way: `apart_95: against`);
- the distance to the paper over the cells that carry a paper value (a `paper_X` or `paper X`
  column beside `X`, or `(paper V)` in the cell): the mean absolute difference of the rates in
  percentage points, the same for each other quantity in its unit, and the share of the cells
  whose 95 % interval (`insertctl.report.compare.interval`) holds the paper's value;
- the oracle ceiling beside the best method, where the table has an oracle row;
- whether its claims have their sizes (a table run before they had says the code it ran at).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import yaml

from insertctl import parts
from insertctl.atomic import write_text
from insertctl.report.compare import interval, split_unit
from insertctl.report.tables import to_markdown

_NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e-?\d+)?")
_FRACTION = re.compile(r"^\s*(\d+)\s*/\s*(\d+)\s*$")
_PAPER_IN = re.compile(r"\(paper\s+(-?\d+(?:\.\d+)?)")
UNIT_WORDS = (("%", "%"), ("mm", "mm"), ("°", "deg"))
COLUMNS = [
    "paper",
    "table",
    "claims",
    "held",
    "settled",
    "contradicted",
    "rate_cells",
    "rate_distance_pp",
    "cells",
    "within_95ci_%",
    "other_distances",
    "oracle_ceiling",
    "claim_sizes",
]


UNIT_NAMES = {"n": "N", "nm": "N m", "deg": "°"}


@dataclass
class Cell:
    column: str  # the quantity: the column, or a pivoted table's `metric`
    unit: str
    sim: float
    paper: float
    ci: tuple[float, float] | None


def _parse(text: str, anywhere: bool) -> tuple[float | None, bool]:
    """(number, whether it is a `k/n` rate, in percent): the cell's first number
    (`anywhere`), or the one it starts with."""
    text = (text or "").strip()
    m = _FRACTION.match(text)
    if m and int(m[2]) > 0:
        return 100 * int(m[1]) / int(m[2]), True
    m = (_NUMBER.search if anywhere else _NUMBER.match)(text)
    return (float(m[0]) if m else None), False


def _value(text: str, column: str) -> tuple[float | None, str]:
    """A cell's simulated value and its unit: `k/n` is a rate in percent; otherwise the first
    number, its unit from the column's name or the cell's text."""
    text = (text or "").split("(paper")[0]
    value, rate = _parse(text, anywhere=True)
    if rate or value is None:
        return value, "%" if rate else ""
    unit = split_unit(column)[1]
    if not unit:
        unit = next((u for word, u in UNIT_WORDS if word in text), "")
    return value, unit


def _paper_value(text: str) -> float | None:
    return _parse(text, anywhere=False)[0]


def paper_cells(path: Path) -> list[Cell]:
    """Every cell of a table that carries a paper value."""
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    if not rows:
        return []
    columns = list(rows[0])
    pairs = [
        (c[len("paper") + 1 :], c)
        for c in columns
        if c[:6] in ("paper_", "paper ") and c[len("paper") + 1 :] in columns
    ]
    out = []
    for row in rows:
        for column, paper_column in pairs:
            sim, unit = _value(row[column], column)
            unit = unit or row.get("unit", "")
            paper = _paper_value(row[paper_column])
            if sim is not None and paper is not None:
                out.append(Cell(column, unit, sim, paper, interval(row, column)))
        for column in columns:
            m = _PAPER_IN.search(row[column] or "")
            if m:
                sim, unit = _value(row[column], column)
                if sim is not None:
                    what = row.get("metric", column)
                    out.append(Cell(what, unit, sim, float(m[1]), interval(row, column)))
    return out


@dataclass
class TableScore:
    paper: str
    table: str
    claims: int = 0
    held: int = 0
    settled: int = 0
    contradicted: int = 0
    cells: list[Cell] = field(default_factory=list)
    oracle_ceiling: str = "–"
    claim_sizes: str = "–"  # "yes", or "unsized (code <commit>)": claims run before their sizes

    def row(self) -> dict:
        rates = [c for c in self.cells if c.unit == "%"]
        bounded = [c for c in self.cells if c.ci is not None]
        others = {}
        for c in self.cells:
            if c.unit != "%":
                others.setdefault((c.column, c.unit), []).append(abs(c.sim - c.paper))
        return {
            "paper": self.paper,
            "table": self.table,
            "claims": self.claims,
            "held": self.held,
            "settled": self.settled,
            "contradicted": self.contradicted,
            "rate_cells": len(rates),
            "rate_distance_pp": _mean([abs(c.sim - c.paper) for c in rates]),
            "cells": len(self.cells),
            "within_95ci_%": _mean(
                [100.0 * (c.ci[0] <= c.paper <= c.ci[1]) for c in bounded]  # type: ignore[index]
            ),
            "other_distances": "; ".join(
                f"{col} {sum(v) / len(v):.3g}{(' ' + UNIT_NAMES.get(unit, unit)) if unit else ''}"
                for (col, unit), v in others.items()
            )
            or "–",
            "oracle_ceiling": self.oracle_ceiling,
            "claim_sizes": self.claim_sizes,
        }


def _mean(values: list[float]) -> float:
    return round(sum(values) / len(values), 1) if values else math.nan


def _claims(path: Path, score: TableScore) -> None:
    if not path.exists():
        return
    claims = pd.read_csv(path, dtype=str, keep_default_na=False)
    if "sim_effect" in claims.columns:
        score.claim_sizes = "yes"
    else:  # the code before the claims had their size made this file
        commit = json.loads((path.parents[1] / "manifest.json").read_text())["code"]["commit"]
        score.claim_sizes = f"unsized (code {commit[:7]})"
    checked = claims[claims["reproduced"] != "not checked"]
    score.claims = len(checked)
    score.held = int((checked["reproduced"] == "yes").sum())
    score.settled = int(((checked["reproduced"] == "yes") & (checked["apart_95"] == "yes")).sum())
    score.contradicted = int((checked["apart_95"] == "against").sum())


def score_run(root: Path) -> TableScore | None:
    """The score of a committed paper table: the run folder named for its reference."""
    recipe = yaml.safe_load((root / "recipe.resolved.yaml").read_text())
    reference = (recipe.get("report") or {}).get("reference", "none")
    if reference != root.name or reference not in parts.PAPER_TABLES:
        return None
    entry = parts.PAPER_TABLES.get(reference)
    paper, _, title = entry.summary.partition(", ")
    score = TableScore(paper, title)
    own = root / "tables" / f"{reference}.csv"
    main = (
        own if own.exists() else root / "tables" / f"{entry.meta.get('main_table', reference)}.csv"
    )
    if main.exists():
        score.cells = paper_cells(main)
        score.oracle_ceiling = _oracle(main)
    _claims(root / "tables" / "claims.csv", score)
    return score


def _oracle(path: Path) -> str:
    """The oracle rows' success beside the best method's, where the table has oracle rows."""
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    if not rows:
        return "–"
    key = next(iter(rows[0]))
    if "metric" in rows[0] and "all" in rows[0]:
        return _oracle_metrics(rows, key, _controller(path.parents[1]))
    rate = "success_%" if "success_%" in rows[0] else None
    if rate is None:
        return _oracle_columns(rows)
    if "object" in rows[0]:  # a row per object and one pooled over them: the pooled ones
        rows = [r for r in rows if r["object"] == "all"]
    oracles = [r for r in rows if r[key].startswith("oracle")]
    if not oracles:
        return "–"
    best = max((r for r in rows if not r[key].startswith("oracle")), key=lambda r: float(r[rate]))
    return "; ".join(
        f"{r[key]} {float(r[rate]):.0f} % (best method {best[key]} {float(best[rate]):.0f} %)"
        for r in oracles
    )


def _controller(root: Path) -> str:
    """The run's own controller (its label, else its name) from its resolved recipe."""
    try:
        c = yaml.safe_load((root / "recipe.resolved.yaml").read_text())["controller"]
        return str(c.get("label") or c["name"])
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        return "the recipe's controller"


def _oracle_metrics(rows: list[dict], key: str, controller: str) -> str:
    """The same for a table with a row per (setting, metric) (compliant-hand Table II): per
    setting, each `success, <oracle>` row's pooled rate beside its `success` row's (the
    recipe's `controller`)."""
    rate = {}
    for r in rows:
        m = re.match(r"\s*([0-9.]+) %", r["all"] or "")
        if m and r["metric"].startswith("success"):
            rate[(r[key], r["metric"])] = float(m[1])
    out = []
    for (setting, metric), v in rate.items():
        if metric.startswith("success, "):
            sl = rate.get((setting, "success"))
            best = f" (best method {setting} {controller} {sl:.0f} %)" if sl is not None else ""
            out.append(f"{setting} {metric.split(', ', 1)[1]} {v:.0f} %{best}")
    return "; ".join(out) or "–"


def _oracle_columns(rows: list[dict]) -> str:
    """The same for a table with a `k/n` column per method (`<setting> oracle` among them):
    each column pooled over its rows."""
    pooled = {}
    for column in rows[0]:
        if column.startswith("paper"):
            continue
        counts = [_FRACTION.match(r[column] or "") for r in rows]
        if any(counts) and all(counts):
            k, n = (sum(int(m[i]) for m in counts) for i in (1, 2))
            pooled[column] = 100.0 * k / n if n else math.nan
    oracles = {c: v for c, v in pooled.items() if c.split(" ")[-1].startswith("oracle")}
    methods = {c: v for c, v in pooled.items() if c not in oracles}
    # not a method of the paper: a column whose paper column holds no value (added beside them)
    added = {c for c in methods if f"paper {c}" in rows[0] and all(r[f"paper {c}"] in ("–", "") for r in rows)}  # fmt: skip
    methods = {c: v for c, v in methods.items() if c not in added} or methods
    out = []
    for c, v in oracles.items():  # beside the best method of its own setting (`<setting> …`)
        setting = c.rsplit(" ", 1)[0] if " " in c else ""
        mine = {m: r for m, r in methods.items() if m.rsplit(" ", 1)[0] == setting} or methods
        if mine:
            best = max(mine, key=mine.get)
            out.append(f"{c} {v:.0f} % (best method {best} {mine[best]:.0f} %)")
    return "; ".join(out) or "–"


def scoreboard(results: Path) -> pd.DataFrame:
    scores = [
        s
        for p in sorted(results.iterdir())
        if (p / "manifest.json").exists() and (p / "recipe.resolved.yaml").exists()
        for s in [score_run(p)]
        if s is not None
    ]
    rows = [s.row() for s in scores]
    for paper in dict.fromkeys(s.paper for s in scores):
        rows.append(_total(f"{paper}, all tables", [s for s in scores if s.paper == paper]))
    rows.append(_total("all papers", scores))
    return pd.DataFrame(rows, columns=COLUMNS)


def _total(name: str, scores: list[TableScore]) -> dict:
    total = TableScore(name, "total")
    for s in scores:
        total.claims += s.claims
        total.held += s.held
        total.settled += s.settled
        total.contradicted += s.contradicted
        total.cells += s.cells
    row = total.row()
    row["other_distances"] = "–"
    return row


def markdown(board: pd.DataFrame) -> str:
    note = (
        "Made by `insertctl fidelity` from the committed run folders' tables and claims: "
        "claims held on the point estimates, settled (95 % intervals apart as the paper says), "
        "contradicted (apart the other way); rate_distance_pp: mean |simulation − paper| over the "
        "rate cells with a paper value, in percentage points; within_95ci_%: the share of the "
        "cells with an interval whose interval holds the paper's value; claim_sizes: whether "
        "the claims file gives each claim's size here and in the paper (`sim_effect`, "
        "`paper_effect`), or was made by the code named, before the claims had their size."
    )
    return "\n".join(["# Fidelity to the papers", "", note, "", to_markdown(board)])


# ---- capture regions against the errors the methods leave ----------------------------------
def _summary_error(results: Path, table: str, variant: str | None, obj: str) -> str:
    """A glance setting's localisation TCN on the object's held-out glances (mean planar
    error), from the committed run's summary."""
    root = results / table / (variant or "")
    path = root / "tables" / "summary.csv"
    if not path.exists():
        return "–"
    row = next(csv.DictReader(io.StringIO(path.read_text())), {})
    value = row.get(f"loc_obj_{obj}_pos_mm") or ""
    return f"{float(value):.2f} mm (TCN, held out)" if value else "–"


def _grid_share(results: Path, table: str, tilt_deg: float | None) -> str:
    """How many of the table's eval starts (its grid of reference tilts) lie within the
    capture tilt."""
    path = results / table / "recipe.resolved.yaml"
    if tilt_deg is None or not path.exists():
        return "–"
    p = yaml.safe_load(path.read_text())["kind"]["params"]
    nx, ny = p["eval_grid"]
    r = p["eval_range_deg"]

    def at(i: int, n: int) -> float:
        return 0.0 if n == 1 else -r + 2 * r * i / (n - 1)

    tilts = [math.hypot(at(i, nx), at(j, ny)) for i in range(nx) for j in range(ny)]
    inside = sum(t <= tilt_deg + 1e-9 for t in tilts)
    return (
        f"{inside} of {len(tilts)} grid starts within it (tilts {min(tilts):.1f}–{max(tilts):.1f}°)"
    )


def _tactile_error(results: Path, variant: str, peg: str) -> str:
    """Vis + Tac's mean estimate error on the peg in that variant of Table II."""
    path = results / "tactile_table_ii" / variant / "tables" / "tactile_table_ii.csv"
    if not path.exists():
        return "–"
    name = {"tactile_peg_s": "S", "tactile_peg_m": "M", "tactile_peg_l": "L"}.get(peg, peg)
    rows = [r for r in csv.DictReader(io.StringIO(path.read_text())) if r["peg"] == name]
    tac = next((r for r in rows if r["method"] == "vis_tac" and r.get("est_err_dx_mm")), None)
    if tac is None:
        return "–"
    return (
        f"{float(tac['est_err_dx_mm']):.2f} mm, {float(tac['est_err_dtheta_deg']):.2f}° "
        "(Vis + Tac's estimate, mean absolute error)"
    )


# the capture bench's glance settings -> the committed run folder of their tables
GLANCE_RUNS = {
    "compliant_hand/table_iii": "compliant_hand_table_iii",
    "compliant_hand/hand_study": "compliant_hand_hand_study",
    "quickstart": "quickstart",
}
CAPTURE_COLUMNS = [
    "kind",
    "setting",
    "object",
    "capture_radius_mm",
    "capture_tilt_deg",
    "error_at_the_attempt",
]


def capture_table(results: Path) -> pd.DataFrame:
    """Per setting and object of the committed capture bench (results/bench/capture.json):
    its capture radius and tilt beside the error the table's method leaves at the attempt."""
    path = results / "bench" / "capture.json"
    rows = []
    if path.exists():
        kinds = json.loads(path.read_text())["kinds"]
        for kind, entries in kinds.items():
            for key, e in entries.items():
                setting, obj = key.rsplit(":", 1)
                if kind == "glance_loop":
                    base = setting.split("/" + e["variant"])[0] if e.get("variant") else setting
                    error = _summary_error(
                        results, GLANCE_RUNS.get(base, base), e.get("variant"), obj
                    )
                elif kind == "collaborative":
                    error = _grid_share(
                        results, setting.replace("/", "_"), e.get("capture_tilt_deg")
                    )
                else:
                    error = _tactile_error(results, e.get("variant") or "", obj)
                rows.append(
                    {
                        "kind": kind,
                        "setting": setting,
                        "object": obj,
                        "capture_radius_mm": "–"
                        if e["capture_radius_mm"] is None
                        else f"{e['capture_radius_mm']:g}",
                        "capture_tilt_deg": "–"
                        if e.get("capture_tilt_deg", "n/a") in (None, "n/a")
                        else f"{e['capture_tilt_deg']:g}",
                        "error_at_the_attempt": error,
                    }
                )
    return pd.DataFrame(rows, columns=CAPTURE_COLUMNS)


def write(results: Path, out: Path) -> pd.DataFrame:
    board = scoreboard(results)
    write_text(out / "fidelity.csv", board.to_csv(index=False))
    text = markdown(board)
    capture = capture_table(results)
    if len(capture):
        text += "\n".join(
            [
                "",
                "## Capture regions against the errors left at the attempt",
                "",
                "From the committed capture bench (results/bench/capture.json, `python -m "
                "insertctl.bench.capture`): capture_radius_mm, the largest offset from which at "
                "least half the seeded attempts went in (every smaller one too), at tilt 0; "
                "capture_tilt_deg likewise at offset 0 (– where even the perfect start fails "
                "half the time: execution caps the table there); beside it, the error the "
                "table's method leaves where it attempts: the localisation TCN's held-out planar "
                "error, the grid of reference tilts the collaborative trials start from, the "
                "tactile estimate's error.",
                "",
                to_markdown(capture),
            ]
        )
    write_text(out / "fidelity.md", text)
    return board
