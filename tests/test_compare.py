"""`insertctl compare`: two runs of one recipe, table by table and cell by cell."""

from __future__ import annotations

import csv
import io
import shutil

import pytest
from typer.testing import CliRunner

from insertctl.cli import app
from insertctl.report.compare import interval
from tests.conftest import ROOT

RUN = ROOT / "results" / "collaborative_table_i"
TABLE = "tables/collaborative_table_i.csv"


def _copy(tmp_path, name):
    dest = tmp_path / name
    shutil.copytree(RUN, dest, ignore=shutil.ignore_patterns("data", "models", "figures"))
    return dest


def _edit(run, table: str, row: str, **cells):
    """Set cells of the row whose first column is `row`."""
    path = run / table
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    for r in rows:
        if r[next(iter(r))] == row:
            r.update(cells)
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    path.write_text(out.getvalue())


def _compare(a, b):
    return CliRunner().invoke(app, ["compare", str(a), str(b)])


def test_a_run_against_its_copy_is_identical(tmp_path):
    result = _compare(RUN, _copy(tmp_path, "b"))
    assert result.exit_code == 0, result.output
    assert "tables/collaborative_table_i.csv: identical" in result.output
    assert "2 of 2 tables agree" in result.output


def test_cells_that_moved_within_their_intervals_agree(tmp_path):
    b = _copy(tmp_path, "b")
    # one success more in 50 trials: [0, 7] against [0, 10]; a mean force within its spread
    _edit(b, TABLE, "D", successes="1", **{"success_%": "2.0", "success_95ci_%": "[0, 10]"})
    force = next(r for r in csv.DictReader(io.StringIO((RUN / TABLE).read_text())) if r["scheme"] == "A")["force_n"]  # fmt: skip
    mean, spread = (float(x) for x in force.replace("(", "").replace(")", "").split())
    _edit(b, TABLE, "A", force_n=f"{mean + 0.2 * spread:.2f} ({spread:.2f})")
    result = _compare(RUN, b)
    assert result.exit_code == 0, result.output
    assert "tables/collaborative_table_i.csv: agrees (3 cells differ" in result.output


def test_cells_outside_their_intervals_or_without_one_disagree(tmp_path):
    b = _copy(tmp_path, "b")
    _edit(b, TABLE, "D", successes="25", **{"success_%": "50.0", "success_95ci_%": "[36, 64]"})
    k = next(
        r for r in csv.DictReader(io.StringIO((RUN / TABLE).read_text())) if r["scheme"] == "B"
    )["model_k"]
    _edit(b, TABLE, "B", model_k=str(int(k) + 1))
    d = next(r for r in csv.DictReader(io.StringIO((RUN / TABLE).read_text())) if r["scheme"] == "D")  # fmt: skip
    result = _compare(RUN, b)
    assert result.exit_code == 1, result.output
    out = result.output
    assert f"D: success_%: {d['success_%']} against 50.0 (95 % intervals {d['success_95ci_%']} and [36, 64] apart)" in out  # fmt: skip
    assert f"D: successes: {d['successes']} against 25 (95 % intervals" in out
    assert f"B: model_k: {k} against {int(k) + 1} (no interval: must be the same)" in out
    assert "1 of 2 tables agree; 1 do not" in out


def test_claims_are_compared_by_their_verdicts(tmp_path):
    b = _copy(tmp_path, "b")
    claims = "tables/claims.csv"
    verdict = next(r for r in csv.DictReader(io.StringIO((RUN / claims).read_text())) if r["claim"] == "C beats B in success")["reproduced"]  # fmt: skip
    other = "no" if verdict == "yes" else "yes"
    _edit(b, claims, "C beats B in success", evidence="success: C 3, B 0")
    assert _compare(RUN, b).exit_code == 0
    _edit(b, claims, "C beats B in success", reproduced=other)
    result = _compare(RUN, b)
    assert result.exit_code == 1
    assert f"C beats B in success: reproduced: {verdict} against {other}" in result.output


def test_a_table_missing_from_one_run_disagrees(tmp_path):
    b = _copy(tmp_path, "b")
    (b / "tables" / "claims.csv").unlink()
    result = _compare(RUN, b)
    assert result.exit_code == 1 and f"tables/claims.csv: not in {b}" in result.output


def test_folders_that_are_not_runs_of_one_recipe_are_refused(tmp_path):
    result = _compare(RUN, tmp_path)
    assert result.exit_code == 2
    assert (
        f"{tmp_path}: not a run folder (no manifest.json or recipe.resolved.yaml)" in result.output
    )
    other = ROOT / "results" / "collaborative_table_ii"
    result = _compare(RUN, other)
    assert result.exit_code == 2
    assert f"{other}: a run of another recipe than {RUN} (they differ in" in result.output


@pytest.mark.parametrize(
    "row, column, expected",
    [
        ({"trials": "50", "found_%": "100.0"}, "found_%", (92.9, 100.0)),  # Wilson
        ({"trials": "50", "successes": "0"}, "successes", (0.0, 3.6)),
        ({"trials": "25", "force_n": "2.0 (1.0)"}, "force_n", (1.608, 2.392)),  # mean ± 1.96 s/√n
        ({"trials": "25", "time_s": "10", "time_std_s": "5"}, "time_s", (8.04, 11.96)),
        ({"regression": "0.963", "regression_95ci": "[0.929, 0.998]"}, "regression", (0.929, 0.998)),
        ({"loc_pos_err_mm": "4.9", "loc_pos_err_lo_mm": "4.6", "loc_pos_err_hi_mm": "5.2"}, "loc_pos_err_mm", (4.6, 5.2)),
        ({"success": "50 % [33, 67] (paper 93 %)"}, "success", (33.0, 67.0)),
        ({"glances": "7.3"}, "glances", None),
    ],
)  # fmt: skip
def test_a_cells_interval_is_read_from_its_table(row, column, expected):
    got = interval(row, column)
    if expected is None:
        assert got is None
    else:
        assert got == pytest.approx(expected, abs=0.05)


def test_rows_are_matched_by_name_and_a_row_of_one_run_only_is_listed(tmp_path):
    b = _copy(tmp_path, "b")
    path = b / TABLE
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], *reversed(lines[1:])]) + "\n")  # the same rows, reordered
    assert _compare(RUN, b).exit_code == 0
    path.write_text("\n".join(x for x in lines if not x.startswith("E,")) + "\n")  # E dropped
    result = _compare(RUN, b)
    assert result.exit_code == 1
    assert "tables/collaborative_table_i.csv: E: a row of A only" in result.output


def test_runs_on_other_cpu_kernels_are_named_beside_the_verdict(tmp_path):
    import json

    a, b = _copy(tmp_path, "a"), _copy(tmp_path, "b")
    for run, arch in ((a, "Haswell"), (b, "SkylakeX")):
        manifest = json.loads((run / "manifest.json").read_text())
        manifest["stages"]["collect"]["kernels"] = {"openblas": arch, "openblas_coretype": None}
        (run / "manifest.json").write_text(json.dumps(manifest))
    result = _compare(a, b)
    assert result.exit_code == 0, result.output  # the tables are the same: a note, no verdict
    assert "note: collect ran on other CPU kernels (openblas Haswell / SkylakeX)" in result.output
    # the same kernels, asked for or picked by OpenBLAS itself: nothing to say
    manifest = json.loads((b / "manifest.json").read_text())
    manifest["stages"]["collect"]["kernels"] = {"openblas": "Haswell", "openblas_coretype": "Haswell"}  # fmt: skip
    (b / "manifest.json").write_text(json.dumps(manifest))
    assert "note:" not in _compare(a, b).output
    # a figure one manifest does not record (an older one) is unknown, not a difference
    manifest["stages"]["collect"]["kernels"] |= {"mode": "native", "numpy_simd": "AVX512_ICL"}
    (b / "manifest.json").write_text(json.dumps(manifest))
    assert "note:" not in _compare(a, b).output
    manifest["stages"]["collect"]["kernels"]["openblas"] = "Zen"
    (b / "manifest.json").write_text(json.dumps(manifest))
    assert "(openblas Haswell / Zen)" in _compare(a, b).output


def test_insertctl_asks_openblas_for_one_set_of_kernels_on_every_avx2_machine():
    """Set before numpy loads, kept where the user set it; the manifest's record reads it."""
    import os
    import subprocess
    import sys

    flags = open("/proc/cpuinfo").read().split()
    probe = (
        "import insertctl, numpy, os; from insertctl.rundir import kernels; "
        "k = kernels(); print(os.environ.get('OPENBLAS_CORETYPE'), k['openblas'])"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True)
    if "avx2" in flags and "fma" in flags:
        assert out.stdout.split() == ["Haswell", "Haswell"], out.stderr
    env["OPENBLAS_CORETYPE"] = "Prescott"
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True)
    kept, used = out.stdout.split()
    assert kept == "Prescott" and used != "Haswell", out.stderr  # OpenBLAS names it its way


def test_portable_kernels_hold_every_library_to_avx2_and_keep_a_users_own_switch():
    """INSERTCTL_KERNELS=portable: numpy's SIMD loops, torch's own kernels, oneDNN and MKL are
    asked for what every AVX2 CPU runs (set before they load), as the manifest's record says;
    a switch the user set is kept; native leaves numpy and torch their best."""
    import json
    import os
    import subprocess
    import sys

    flags = open("/proc/cpuinfo").read().split()
    if not ("avx2" in flags and "fma" in flags):
        pytest.skip("the switches act on x86-64 CPUs with AVX2 and FMA")
    from insertctl import PORTABLE

    probe = (
        "import json, insertctl, numpy, torch; from insertctl.rundir import kernels; "
        "print(json.dumps(kernels()))"
    )
    base = {k: v for k, v in os.environ.items() if k not in PORTABLE and k != "INSERTCTL_KERNELS"}

    def record(**env):
        out = subprocess.run([sys.executable, "-c", probe], env={**base, **env},
                             capture_output=True, text=True, check=True)  # fmt: skip
        return json.loads(out.stdout)

    portable = record(INSERTCTL_KERNELS="portable", MKL_CBWR="AVX2")  # the user's MKL switch
    assert portable["mode"] == "portable"
    assert portable["torch_cpu"] == "AVX2"
    assert (portable["onednn_max_cpu_isa"], portable["mkl_cbwr"]) == ("AVX2", "AVX2")
    assert "512" not in portable["numpy_simd"] and portable["numpy_simd"] != "X86_V4"
    assert portable["openblas"] == "Haswell"
    native = record()
    assert native["mode"] == "native" and "onednn_max_cpu_isa" not in native
    if "avx512f" in flags:  # the CPU's best where it has more than AVX2
        assert native["torch_cpu"].startswith("AVX512")
