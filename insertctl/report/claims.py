"""The claims check: a paper's qualitative claims, tested on our table.

A claim compares rows of a table (indexed by controller label) on one column. It is
reproduced when the comparison holds for the point estimates; the check also says whether the
95 % intervals are apart (`apart_95`): the Wilson intervals for success rates, or those a
table gives as `<column>_lo` and `<column>_hi`. "yes": apart the way the claim says (the
simulation establishes it at this number of trials); "against": apart the other way (the
simulation contradicts it); "no": they overlap (neither); "–": a row has no interval. A claim
whose rows are missing from the table is not checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd

from insertctl.stats import wilson

# the claims file's columns: `reproduced` compares the point estimates ("yes", "no", or "not
# checked" when the table lacks a row), `apart_95` the 95 % intervals, `evidence` the numbers
COLUMNS = ["claim", "reproduced", "apart_95", "evidence"]
NOT_CHECKED = ("not checked", "–", "rows missing from the table")


def _row(claim, reproduced: str, apart: str, evidence: str) -> dict:
    return dict(zip(COLUMNS, (claim.text, reproduced, apart, evidence), strict=True))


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


def check(claims: list, table: pd.DataFrame) -> pd.DataFrame:
    """One row per claim: the claim, whether it is reproduced here, and the numbers behind it.
    `table` is indexed by label, with the claim's column, and `successes` and `trials` for
    success rates."""
    rows = []
    for claim in claims:
        if isinstance(claim, AtLeast):
            rows.append(_at_least(claim, table))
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
        rows.append(_row(claim, "yes" if holds else "no", apart, f"{words}: {evidence}"))
    return pd.DataFrame(rows, columns=COLUMNS)


def _at_least(claim: AtLeast, table: pd.DataFrame) -> dict:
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
    return _row(claim, reproduced, apart, f"{words}: {claim.label} {value:g}")
