"""`insertctl compare RUN_A RUN_B`: whether two runs of one recipe give the same tables.

Table by table (every `tables/*.csv` of the run folder and of its variants' folders): the same
bytes, or cell by cell. A cell agrees when its text is the same, or, where the table gives the
cell an interval, when the two runs' 95 % intervals overlap. The interval of a cell is read
from the table itself:

- a companion column: `X_95ci_%` or `X_95ci` beside `X_%` or `X` (text `[lo, hi]`), or
  `X_lo_%`/`X_hi_%`, `X_lo`/`X_hi`, `X_lo_<unit>`/`X_hi_<unit>` beside `X_<unit>`;
- an interval written in the cell, `50 % [33, 67]`;
- a rate `X_%` in a row with a count of trials (`trials`, `episodes`): the Wilson interval;
  a count of those trials (`successes`, `invalid`, ...): the same interval times the trials;
- a mean with a spread, `mean (std)` in the cell or `X_std_<unit>` beside `X_<unit>`, in a row
  with a count: mean ± 1.96 std/√n.

Other cells, the paper's values (`paper*` columns) among them, must be the same text; the
companion columns themselves are read only through the cell they bound. The claims table is
compared by its verdicts (`claim`, `reproduced`, `apart_95`), not by its evidence, which
repeats the table's numbers.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydantic import ValidationError

from insertctl.errors import InvalidInput
from insertctl.recipe.loader import RELATIVE_PATHS, typed
from insertctl.recipe.schema import Recipe
from insertctl.stats import Z95, wilson

UNITS = ("%", "mm", "deg", "s", "n", "nm")
COUNTS = ("trials", "episodes", "n")
CLAIMS_COLUMNS = ("claim", "reproduced", "apart_95")
_MEAN_STD = re.compile(r"^\s*(-?[\d.]+(?:e-?\d+)?)\s*\(\s*([\d.]+(?:e-?\d+)?)\s*\)\s*$")
_BRACKETS = re.compile(r"\[\s*(-?[\d.]+)\s*,\s*(-?[\d.]+)\s*\]")
# counts of a row's trials: their interval is the trials times the rate's
OF_TRIALS = ("successes", "invalid", "false_positives", "false_negatives")


@dataclass
class TableResult:
    table: str  # path relative to the run folder
    status: str  # identical | agrees | disagrees | missing
    cells: int = 0  # cells whose text differs
    within: int = 0  # of those, the ones whose intervals overlap
    disagreements: list[str] = field(default_factory=list)


def run_folder(path: Path) -> Path:
    """A run folder: what `insertctl run --out DIR` writes under DIR/<recipe>/."""
    if not path.is_dir():
        raise InvalidInput([f"{path}: no such folder"])
    missing = [n for n in ("manifest.json", "recipe.resolved.yaml") if not (path / n).is_file()]
    if missing:
        raise InvalidInput([f"{path}: not a run folder (no {' or '.join(missing)})"])
    return path


def _recipe(root: Path) -> dict:
    """The run's recipe with every default filled in, the paths that depend on where the run
    folder lies left out."""
    path = root / "recipe.resolved.yaml"
    try:
        recipe = typed(Recipe.model_validate(yaml.safe_load(path.read_text())))
    except (yaml.YAMLError, ValidationError) as err:
        raise InvalidInput(
            [f"{path}: not a resolved recipe ({str(err).splitlines()[0]})"]
        ) from None
    dump = recipe.model_dump(mode="json")
    for part, key in RELATIVE_PATHS:
        dump.get(part, {}).pop(key, None)
    return dump


def same_recipe(a: Path, b: Path) -> None:
    ra, rb = _recipe(a), _recipe(b)
    if ra != rb:
        sections = [k for k in sorted(set(ra) | set(rb)) if ra.get(k) != rb.get(k)]
        raise InvalidInput(
            [f"{b}: a run of another recipe than {a} (they differ in {', '.join(sections)})"]
        )


def _tables(root: Path) -> dict[str, Path]:
    return {str(p.relative_to(root)): p for p in sorted(root.rglob("tables/*.csv"))}


def _rows(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(path.read_text())))


def _number(text: str) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def split_unit(column: str) -> tuple[str, str]:
    """(base, unit) of a column named `<base>_<unit>`; (column, "") where it ends in none."""
    base, _, unit = column.rpartition("_")
    return (base, unit) if base and unit in UNITS else (column, "")


def _companions(column: str) -> list[tuple[str, ...]]:
    """The columns that may bound `column`: (ci,) or (lo, hi) names."""
    base, unit = split_unit(column)
    u = f"_{unit}" if unit else ""
    return [
        (f"{base}_95ci{u}",),
        (f"{column}_95ci_%",),
        (f"{column}_95ci",),
        (f"{base}_lo{u}", f"{base}_hi{u}"),
        (f"{column}_lo", f"{column}_hi"),
    ]


def _bounding_columns(columns: list[str]) -> set[str]:
    """The companion columns (intervals, spreads) of the table's other columns."""
    out = set()
    for c in columns:
        for names in _companions(c):
            if all(n in columns for n in names):
                out.update(names)
        base, unit = split_unit(c)
        std = f"{base}_std_{unit}" if unit else f"{c}_std"
        if std in columns:
            out.add(std)
    return out


def _count(row: dict[str, str]) -> int | None:
    for c in COUNTS:
        n = _number(row.get(c, ""))
        if n is not None and n > 0:
            return int(n)
    return None


def interval(row: dict[str, str], column: str) -> tuple[float, float] | None:
    """The 95 % interval the table gives the cell, or None."""
    columns = list(row)
    for names in _companions(column):
        if not all(n in columns for n in names):
            continue
        if len(names) == 1:
            m = _BRACKETS.search(row[names[0]] or "")
            if m:
                return float(m[1]), float(m[2])
        else:
            lo, hi = _number(row[names[0]]), _number(row[names[1]])
            if lo is not None and hi is not None:
                return lo, hi
    n, text = _count(row), row[column] or ""
    m = _BRACKETS.search(text)  # a cell such as "50 % [33, 67] (paper 93 %)"
    if m:
        return float(m[1]), float(m[2])
    if n is None:
        return None
    m = _MEAN_STD.match(text)
    if m:
        mean, std = float(m[1]), float(m[2])
        return mean - Z95 * std / math.sqrt(n), mean + Z95 * std / math.sqrt(n)
    value = _number(text)
    if value is None:
        return None
    base, unit = split_unit(column)
    if column in OF_TRIALS:
        lo, hi = wilson(round(value), n)
        return n * lo, n * hi
    if unit == "%":
        lo, hi = wilson(round(value * n / 100), n)
        return 100 * lo, 100 * hi
    std = _number(row.get(f"{base}_std_{unit}" if unit else f"{column}_std", ""))
    if std is not None:
        return value - Z95 * std / math.sqrt(n), value + Z95 * std / math.sqrt(n)
    return None


def _key(row: dict[str, str], columns: list[str]) -> str:
    """A row's name: its leading text cells (controller, object, peg, ...)."""
    parts = []
    for c in columns:
        if _number(row[c]) is not None:
            break
        parts.append(row[c])
    return " ".join(parts) or "?"


def compare_table(name: str, a: Path, b: Path) -> TableResult:
    if a.read_bytes() == b.read_bytes():
        return TableResult(name, "identical")
    ra, rb = _rows(a), _rows(b)
    res = TableResult(name, "agrees")
    columns = list(ra[0]) if ra else []
    if columns != (list(rb[0]) if rb else []):
        res.status = "disagrees"
        res.disagreements.append(f"{name}: the tables' columns differ")
        return res
    claims = set(CLAIMS_COLUMNS) <= set(columns)
    compared = [c for c in columns if c in CLAIMS_COLUMNS] if claims else columns
    skip = set() if claims else _bounding_columns(columns)
    keyed_a = {(r["claim"] if claims else _key(r, columns)): r for r in ra}
    keyed_b = {(r["claim"] if claims else _key(r, columns)): r for r in rb}
    if len(keyed_a) < len(ra) or len(keyed_b) < len(rb):  # rows without names: by position
        if len(ra) != len(rb):
            res.status = "disagrees"
            res.disagreements.append(f"{name}: the tables' rows differ")
            return res
        pairs = list(zip(ra, rb, strict=True))
    else:
        pairs = [(keyed_a[k], keyed_b[k]) for k in keyed_a if k in keyed_b]
        for k in keyed_a.keys() ^ keyed_b.keys():
            res.disagreements.append(f"{name}: {k}: a row of {'A' if k in keyed_a else 'B'} only")
    for row_a, row_b in pairs:
        for c in compared:
            if c in skip or row_a[c] == row_b[c]:
                continue
            res.cells += 1
            ia = None if c.startswith("paper") else interval(row_a, c)
            ib = None if c.startswith("paper") else interval(row_b, c)
            key = row_a["claim"] if claims else _key(row_a, columns)
            where = f"{name}: {key}: {c}: {row_a[c]} against {row_b[c]}"
            if ia is not None and ib is not None and ia[0] <= ib[1] and ib[0] <= ia[1]:
                res.within += 1
            elif ia is not None and ib is not None:
                res.disagreements.append(
                    f"{where} (95 % intervals [{ia[0]:.3g}, {ia[1]:.3g}] and [{ib[0]:.3g}, {ib[1]:.3g}] apart)"
                )
            else:
                res.disagreements.append(f"{where} (no interval: must be the same)")
    if res.disagreements:
        res.status = "disagrees"
    return res


def compare_runs(a: Path, b: Path) -> list[TableResult]:
    """Every table of two runs of one recipe; InvalidInput where they are not such runs."""
    a, b = run_folder(a), run_folder(b)
    same_recipe(a, b)
    ta, tb = _tables(a), _tables(b)
    out = []
    for name in sorted(set(ta) | set(tb)):
        if name not in ta or name not in tb:
            where = a if name not in ta else b
            out.append(TableResult(name, "missing", disagreements=[f"{name}: not in {where}"]))
        else:
            out.append(compare_table(name, ta[name], tb[name]))
    if not out:
        raise InvalidInput([f"{a}: no tables (run the report stage first)"])
    return out


def kernel_differences(a: Path, b: Path) -> list[str]:
    """The stages whose CPU kernels differ between two runs (as their manifests record them):
    where they do, last-bit differences are expected, and through contact and training more."""

    def stages(root: Path) -> dict:
        try:
            return json.loads((Path(root) / "manifest.json").read_text()).get("stages", {})
        except (OSError, ValueError):
            return {}

    sa, sb = stages(a), stages(b)
    out = []
    for stage in sa:
        ka, kb = sa[stage].get("kernels"), (sb.get(stage) or {}).get("kernels")
        if not (ka and kb):
            continue
        # the kernels used, not how they were asked for (OPENBLAS_CORETYPE set or not); a
        # figure only one side recorded (an older manifest) is unknown, not different
        keys = sorted((set(ka) & set(kb)) - {"openblas_coretype"})
        diff = ", ".join(f"{k} {ka.get(k)} / {kb.get(k)}" for k in keys if ka.get(k) != kb.get(k))
        if diff:
            out.append(f"note: {stage} ran on other CPU kernels ({diff})")
    return out


def summary_lines(results: list[TableResult]) -> list[str]:
    lines = []
    for r in results:
        if r.status == "identical":
            lines.append(f"{r.table}: identical")
        elif r.status == "agrees":
            lines.append(f"{r.table}: agrees ({r.cells} cells differ, each within its interval)")
        else:
            lines.append(
                f"{r.table}: {r.status} ({len(r.disagreements)} of {max(r.cells, 1)} differing cells outside their intervals)"
                if r.status == "disagrees" and r.cells
                else f"{r.table}: {r.status}"
            )
            lines += [f"  {d}" for d in r.disagreements]
    return lines
