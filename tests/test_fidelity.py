"""The fidelity scoreboard is made from the committed tables alone, and re-made the same."""

from __future__ import annotations

import shutil

from typer.testing import CliRunner

from insertctl.cli import app
from insertctl.report.fidelity import paper_cells, scoreboard
from tests.conftest import ROOT

RESULTS = ROOT / "results"


def test_the_committed_scoreboard_is_remade_byte_for_byte(tmp_path):
    for run in RESULTS.iterdir():
        if (run / "manifest.json").exists():
            shutil.copytree(
                run, tmp_path / run.name, ignore=shutil.ignore_patterns("data", "models", "figures")
            )
    result = CliRunner().invoke(app, ["fidelity", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    for name in ("fidelity.csv", "fidelity.md"):
        assert (tmp_path / name).read_bytes() == (RESULTS / name).read_bytes(), name


def test_the_readme_shows_the_scoreboards_totals():
    board = scoreboard(RESULTS)
    total = board[board["paper"] == "all papers"].iloc[0]
    readme = (ROOT / "README.md").read_text()
    assert (
        f"{total['held']} of {total['claims']} claims hold on the point estimates, "
        f"{total['settled']} settled, {total['contradicted']} contradicted"
    ) in readme
    assert f"{total['rate_distance_pp']:g} percentage points" in readme


def test_paper_values_are_read_beside_and_inside_cells(tmp_path):
    table = tmp_path / "t.csv"
    table.write_text(
        "scheme,trials,success_%,success_95ci_%,paper_success_%,time_s,paper_time_s,note\n"
        'D,50,10.0,"[4, 21]",85,12.5,8.8,x\n'
        'A,10,20 % [6 57] ,,8,–,17.3,"3.0 mm (paper 4.0 ± 0.6)"\n'
    )
    cells = {(c.column, c.sim, c.paper): c for c in paper_cells(table)}
    d = cells[("success_%", 10.0, 85.0)]
    assert d.unit == "%" and d.ci == (4.0, 21.0)  # the interval does not hold the paper's 85
    assert cells[("time_s", 12.5, 8.8)].unit == "s"
    assert cells[("note", 3.0, 4.0)].unit == "mm"
    assert ("time_s", 17.3) not in {(c.column, c.paper) for c in cells.values()}  # no sim value
