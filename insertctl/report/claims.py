"""The claims check: a paper's qualitative claims, tested on our table.

A claim compares rows of a table (indexed by controller label) on one column. It is
reproduced when the comparison holds for the point estimates; the check also says whether the
95 % intervals are apart (`apart_95`): the Wilson intervals for success rates, or those a
table gives as `<column>_lo` and `<column>_hi`. "yes": apart the way the claim says (the
simulation establishes it at this number of trials); "against": apart the other way (the
simulation contradicts it); "no": they overlap (neither); "–": a row has no interval. A claim
whose rows are missing from the table is not checked. A strict claim ("beats", "highest") does
not hold on a tie; "at least" claims do.

Each claim also has its size, in the claim's own unit, in the simulation (`sim_effect`) and in
the paper (`paper_effect`, from the table's `paper_<column>` values where it has them): for a
rate, the claimed row's value less its strongest rival's (the highest of the rivals where the
claim is "higher", the lowest where "lower"), in percentage points; for any other quantity
(an error, a time, glances) their ratio; for "at least" the value against the bound. A claim
holds where the sign says so: a positive difference or a ratio above 1 for "higher", a
negative difference or a ratio below 1 for "lower" ("random has the lowest success: −25 pp").
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import pandas as pd

from insertctl.stats import wilson

# the claims file's columns: `reproduced` compares the point estimates ("yes", "no", or "not
# checked" when the table lacks a row), `apart_95` the 95 % intervals, `evidence` the numbers
# `sim_effect` and `paper_effect` the claim's size here and in the paper
COLUMNS = ["claim", "reproduced", "apart_95", "sim_effect", "paper_effect", "evidence"]
# the columns before the claims had their size: the files of tables run before then
UNSIZED_COLUMNS = ["claim", "reproduced", "apart_95", "evidence"]
NOT_CHECKED = ("not checked", "–", "–", "–", "rows missing from the table")
PAPER = "paper_"  # `paper_<column>`: the paper's value of <column> for a row


def _row(claim, reproduced: str, apart: str, sim: str, paper: str, evidence: str) -> dict:
    return dict(zip(COLUMNS, (claim.text, reproduced, apart, sim, paper, evidence), strict=True))


def _number(value) -> float:
    """A cell's number: a float, or a text's leading number ("85", "8.8 (2.1)"); NaN if none."""
    if isinstance(value, int | float):
        return float(value)
    m = re.match(r"\s*(-?\d+(?:\.\d+)?)", str(value))
    return float(m[1]) if m else math.nan


def effect(mine: float, rival: float, rate: bool) -> str:
    """`mine` against `rival`: a difference in percentage points for rates, else a ratio."""
    if math.isnan(mine) or math.isnan(rival):
        return "–"
    if rate:
        return f"{mine - rival:+.1f} pp"
    return f"{mine / rival:.2f}×" if rival else "–"


def _strongest(values: list[float], higher: bool) -> float:
    """The rival that comes closest to breaking the claim (NaN where one is unknown)."""
    if any(math.isnan(v) for v in values):
        return math.nan
    return max(values) if higher else min(values)


CEILING = "oracle"  # rows labelled oracle…: ceilings from the true state, not the paper's methods


def is_ceiling(label) -> bool:
    """An oracle row: not in the paper, left out of the claims' comparisons."""
    return str(label).startswith(CEILING)


WORDS = {
    "success_%": "success",
    "time_s": "completion time",
    "insertion_time_s": "insertion time",
    "pos_err_mm": "localisation error (position)",
    "accuracy_%": "classifier accuracy (%)",
}


@dataclass(frozen=True)
class Best:
    """`label` has the highest (or, higher=False, the lowest) `column` of all rows."""

    column: str
    label: str
    higher: bool = True
    among: tuple[str, ...] = ()  # the rows compared (default: every row)

    @property
    def text(self) -> str:
        adjective = {
            ("success_%", True): "highest",
            ("time_s", False): "shortest",
            ("glances", False): "fewest",
        }.get((self.column, self.higher), "highest" if self.higher else "lowest")
        return f"{self.label} has the {adjective} {WORDS.get(self.column, self.column)}"

    def others(self, table: pd.DataFrame) -> list[str]:
        rows = self.among or [x for x in table.index if not is_ceiling(x)]
        return [x for x in rows if x != self.label]


@dataclass(frozen=True)
class Beats:
    """`a` has a higher (or, higher=False, lower) `column` than `b`."""

    column: str
    a: str
    b: str
    higher: bool = True
    or_equal: bool = False  # "at least as high (low) as"

    @property
    def text(self) -> str:
        if self.or_equal:
            word = "is at least" if self.higher else "is at most"
            return f"{self.a} {word} {self.b} in {WORDS.get(self.column, self.column)}"
        word = "beats" if self.higher else "is lower than"
        return f"{self.a} {word} {self.b} in {WORDS.get(self.column, self.column)}"

    @property
    def label(self) -> str:
        return self.a

    def others(self, table: pd.DataFrame) -> list[str]:
        return [self.b]


@dataclass(frozen=True)
class AtLeast:
    """`label`'s `column` is at least `value` (a figure the paper reports reaching)."""

    column: str
    label: str
    value: float

    @property
    def text(self) -> str:
        return f"{self.label}: {WORDS.get(self.column, self.column)} at least {self.value:g}"

    def others(self, table: pd.DataFrame) -> list[str]:
        return []


def _intervals(table: pd.DataFrame, column: str, names: list) -> dict | None:
    """name → (lo, hi) of `column`'s 95 % interval for each named row; None where the table
    has none, or a row lacks a bound (the verdict is then `–`: e.g. a model trained before
    its figures had one)."""
    if column == "success_%":
        ci = {n: wilson(int(table["successes"][n]), int(table["trials"][n])) for n in names}
    elif f"{column}_lo" in table.columns and f"{column}_hi" in table.columns:
        ci = {n: (float(table[f"{column}_lo"][n]), float(table[f"{column}_hi"][n])) for n in names}
    else:
        return None
    return None if any(math.isnan(v) for b in ci.values() for v in b) else ci


def _is_rate(column: str, rates: bool | None) -> bool:
    return column.endswith("%") if rates is None else rates


def _paper(table: pd.DataFrame, column: str, names: list) -> list[float]:
    """The paper's values of `column` for the named rows (NaN where it has none)."""
    key = PAPER + column
    if key not in table.columns:
        return [math.nan] * len(names)
    return [_number(table[key][n]) for n in names]


def check(claims: list, table: pd.DataFrame, rates: bool | None = None) -> pd.DataFrame:
    """One row per claim: the claim, whether it is reproduced here, its size here and in the
    paper, and the numbers behind it. `table` is indexed by label, with the claim's column,
    `successes` and `trials` for success rates, and `paper_<column>` where the paper has a
    value. `rates`: whether the claims' columns are rates in percent (default: the columns
    whose name ends in %)."""
    rows = []
    for claim in claims:
        if isinstance(claim, AtLeast):
            rows.append(_at_least(claim, table, _is_rate(claim.column, rates)))
            continue
        others = claim.others(table) if claim.label in table.index else []
        names = [claim.label, *others]
        missing = claim.column not in table.columns or any(
            n in table.index and pd.isna(table[claim.column][n]) for n in names
        )
        if (
            missing
            or claim.label not in table.index
            or not others
            or any(n not in table.index for n in names)
        ):
            rows.append(_row(claim, *NOT_CHECKED))
            continue
        col = table[claim.column]
        mine = float(col[claim.label])
        rivals = [float(col[n]) for n in others]
        equal = getattr(claim, "or_equal", False)
        holds = all(
            (mine >= r if equal else mine > r)
            if claim.higher
            else (mine <= r if equal else mine < r)
            for r in rivals
        )
        apart = "–"
        ci = _intervals(table, claim.column, names)
        if ci is not None:
            lo, hi = ci[claim.label]
            rival_ci = [ci[n] for n in others]
            # yes: apart from every rival on the claim's side; against: apart from some rival
            # on the other (a "highest" claim fails at 95 % once one rival is clearly higher)
            if claim.higher:
                right = all(lo > r_hi for _, r_hi in rival_ci)
                wrong = any(hi < r_lo for r_lo, _ in rival_ci)
            else:
                right = all(hi < r_lo for r_lo, _ in rival_ci)
                wrong = any(lo > r_hi for _, r_hi in rival_ci)
            apart = "yes" if right else "against" if wrong else "no"
        evidence = ", ".join(f"{n} {float(col[n]):g}" for n in names)
        words = WORDS.get(claim.column, claim.column)
        rate = _is_rate(claim.column, rates)
        sim = effect(mine, _strongest(rivals, claim.higher), rate)
        p_mine, *p_rivals = _paper(table, claim.column, names)
        paper = effect(p_mine, _strongest(p_rivals, claim.higher), rate)
        rows.append(
            _row(claim, "yes" if holds else "no", apart, sim, paper, f"{words}: {evidence}")
        )
    return pd.DataFrame(rows, columns=COLUMNS)


def _at_least(claim: AtLeast, table: pd.DataFrame, rate: bool) -> dict:
    if (
        claim.label not in table.index
        or claim.column not in table.columns
        or pd.isna(table[claim.column][claim.label])
    ):
        return _row(claim, *NOT_CHECKED)
    value = float(table[claim.column][claim.label])
    apart = "–"
    ci = _intervals(table, claim.column, [claim.label])
    if ci is not None:
        lo, hi = ci[claim.label]
        apart = "yes" if lo >= claim.value else "against" if hi < claim.value else "no"
    words = WORDS.get(claim.column, claim.column)
    reproduced = "yes" if value >= claim.value else "no"
    sim = effect(value, claim.value, rate)
    paper = effect(_paper(table, claim.column, [claim.label])[0], claim.value, rate)
    return _row(claim, reproduced, apart, sim, paper, f"{words}: {claim.label} {value:g}")
