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
    capture = RESULTS / "bench" / "capture.json"  # the capture regions' section
    if capture.exists():
        (tmp_path / "bench").mkdir()
        shutil.copy(capture, tmp_path / "bench" / "capture.json")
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


def test_the_oracle_ceiling_is_read_from_rows_or_from_columns(tmp_path):
    from insertctl.report.fidelity import _oracle

    rows = tmp_path / "rows.csv"
    rows.write_text("scheme,success_%\nA,10.0\nD,2.0\noracle,32.0\n")
    assert _oracle(rows) == "oracle 32 % (best method A 10 %)"
    pooled = tmp_path / "pooled.csv"
    pooled.write_text(
        "controller,object,success_%\nsl,cube,40.0\nsl,all,20.0\ndfc,all,3.0\n"
        "oracle,cube,100.0\noracle,all,90.0\noracle_tcn,all,30.0\n"
    )
    assert _oracle(pooled) == (
        "oracle 90 % (best method sl 20 %); oracle_tcn 30 % (best method sl 20 %)"
    )
    columns = tmp_path / "columns.csv"
    columns.write_text(
        "peg,clearance_mm,vertical vis,paper vertical vis,vertical vis_tac,vertical oracle,tilted vis,tilted oracle\n"
        "S,0.5,2/10,0/10,1/10,9/10,8/10,1/10\nM,0.5,3/10,0/10,5/10,10/10,8/10,1/10\n"
    )  # each oracle beside its own setting's best method
    assert _oracle(columns) == (
        "vertical oracle 95 % (best method vertical vis_tac 30 %); "
        "tilted oracle 10 % (best method tilted vis 80 %)"
    )
    added = tmp_path / "added.csv"  # a column not in the paper (its paper column empty)
    added.write_text(
        "peg,vertical vis,paper vertical vis,vertical vis_hover,paper vertical vis_hover,vertical oracle\n"
        "S,2/10,0/10,9/10,–,10/10\nM,3/10,0/10,8/10,–,10/10\n"
    )  # beside the paper's best method, not beside one added to the table
    assert _oracle(added) == "vertical oracle 100 % (best method vertical vis 25 %)"
    # a row per setting and metric (compliant-hand Table II): the oracles beside the success
    # of the run's own controller, named from its resolved recipe
    run = tmp_path / "metrics"
    (run / "tables").mkdir(parents=True)
    (run / "recipe.resolved.yaml").write_text("controller: {name: sl, label: tcn_sl}\n")
    metrics = run / "tables" / "t.csv"
    metrics.write_text(
        "primitive,metric,cube,all\npress,success,30 % [20; 40],25 % [20; 30]\n"
        'press,"success, oracle",100 %,99 % [97; 100]\npress,mean error,5 mm,5 mm\n'
    )
    assert _oracle(metrics) == "press oracle 99 % (best method press tcn_sl 25 %)"


def test_capture_regions_stand_beside_the_errors_the_methods_leave(tmp_path):
    """The scoreboard's capture section reads the capture bench and the committed tables:
    the TCN's held-out error per object, the collaborative grid's tilts."""
    import json

    from insertctl.report.fidelity import capture_table

    for name in ("compliant_hand_table_iii", "collaborative_table_i"):
        shutil.copytree(RESULTS / name, tmp_path / name, ignore=shutil.ignore_patterns("data", "models", "figures"))  # fmt: skip
    cells = [{"offset_mm": 0.0, "tilt_deg": 0.0, "rate": 1.0}]
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "capture.json").write_text(json.dumps({"kinds": {
        "glance_loop": {"compliant_hand/table_iii:cuboid": {"variant": None, "capture_radius_mm": 1.0, "cells": cells}},
        "collaborative": {"collaborative/table_i:steel_peg": {"variant": None, "capture_radius_mm": 0.5, "capture_tilt_deg": 0.0, "cells": cells}},
    }}))  # fmt: skip
    table = capture_table(tmp_path).set_index("object")
    summary = (RESULTS / "compliant_hand_table_iii" / "tables" / "summary.csv").read_text()
    row = dict(zip(*[line.split(",") for line in summary.splitlines()[:2]], strict=True))
    assert (
        table["error_at_the_attempt"]["cuboid"]
        == f"{float(row['loc_obj_cuboid_pos_mm']):.2f} mm (TCN, held out)"
    )
    # Table I's 5 x 5 grid over ±20°: one start, the hole's own orientation, within 0° of it
    assert (
        table["error_at_the_attempt"]["steel_peg"]
        == "1 of 25 grid starts within it (tilts 0.0–28.3°)"
    )
    assert table["capture_tilt_deg"]["steel_peg"] == "0"
