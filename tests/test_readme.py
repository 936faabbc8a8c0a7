"""The README and the documentation show what the code and the committed results say now:
the tables as snippets read from results/ when the site is built, the benches' figures as
quoted on their pages."""

from __future__ import annotations

import json
import re
import subprocess

import pytest
import yaml

from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()
PAGES = sorted((ROOT / "docs").rglob("*.md"))
# the README, then every page of the site: where a figure is quoted, it is quoted somewhere here
DOCS = "\n".join([README, *(page.read_text() for page in PAGES)])
INCLUDED = set(re.findall(r'^--8<-- "([^":]+)(?::[^"]*)?"\s*$', DOCS, re.M))


def shown(rel: str) -> bool:
    """The committed table `rel` is in the docs: included as a snippet (read from results/ at
    build time), or each of its rows quoted."""
    rows = [line for line in committed(rel).splitlines() if line.startswith("|")]
    return rel in INCLUDED or bool(rows) and all(row in DOCS for row in rows)


def committed(rel: str) -> str:
    """The file as committed: runs on the default --out rewrite results/ locally, and the
    README quotes what is in git."""
    shown = subprocess.run(["git", "show", f"HEAD:{rel}"], cwd=ROOT, capture_output=True, text=True)
    return shown.stdout if shown.returncode == 0 else (ROOT / rel).read_text()


def tracked(spec: str) -> list[str]:
    """The files git tracks under `spec` (a path or a pathspec pattern)."""
    listed = subprocess.run(["git", "ls-files", spec], cwd=ROOT, capture_output=True, text=True)
    return listed.stdout.split()


@pytest.mark.parametrize("name", ["quickstart"])
def test_readme_tables_are_the_committed_results(name):
    table = committed(f"results/{name}/tables/insertion.md")
    rows = [line for line in table.splitlines() if line.startswith("|")]
    assert rows and "\n".join(rows) in README
    manifest = json.loads(committed(f"results/{name}/manifest.json"))
    assert set(manifest["stages"]) == {"collect", "train", "eval", "report"}
    assert manifest["code"]["commit"] and manifest["code"]["dirty"] is False
    assert all(
        stage["command"].startswith(f"insertctl run recipes/{name}.yaml")
        for stage in manifest["stages"].values()
    )
    assert (ROOT / "recipes" / f"{name}.yaml").exists()


def _quoted_table_and_clean_manifest(name: str, recipe: str) -> dict:
    """The README quotes the committed table and its claims check (the .md holds both;
    claims.csv is the same check); the manifest says clean code and the recipe's command
    (`insertctl run`, or the stage's own). The manifest."""
    text = committed(f"results/{name}/tables/{name}.md")
    rows = [line for line in text.splitlines() if line.startswith("|")]
    header, *claims = committed(f"results/{name}/tables/claims.csv").splitlines()
    assert f"| {' | '.join(header.split(','))} |" in rows  # the claims file's own columns
    assert rows and shown(f"results/{name}/tables/{name}.md")  # the claims are in the .md
    assert claims and all(f"| {c.split(',')[0]} | {c.split(',')[1]} |" in text for c in claims)
    manifest = json.loads(committed(f"results/{name}/manifest.json"))
    assert manifest["code"]["commit"] and manifest["code"]["dirty"] is False
    assert all(  # `insertctl run`, or the stage's own command (a report re-run on the data)
        stage["command"].startswith((f"insertctl run {recipe}", f"insertctl {stage_name} {recipe}"))
        and stage["code"]["dirty"] is False
        for stage_name, stage in manifest["stages"].items()
    )
    return manifest


@pytest.mark.parametrize("table", ["table_i", "table_ii"])
def test_readme_shows_the_committed_collaborative_tables_and_claims(table):
    name = f"collaborative_{table}"
    manifest = _quoted_table_and_clean_manifest(name, f"recipes/collaborative/{table}.yaml")
    assert set(manifest["stages"]) == {"collect", "train", "eval", "report"}
    figures = tracked(f"results/{name}/figures")
    for figure in ("forces.png", "wrench_states.png", "bic.png"):
        assert f"results/{name}/figures/{figure}" in figures


def test_readme_quotes_the_collaborative_bench():
    bench = json.loads(committed("results/bench/collaborative.json"))
    lines = DOCS.splitlines()
    for key in ("ratio_vs_raw", "realtime_factor", "gmr_step_us", "sample_step_us"):
        assert any(
            line.startswith(f"| `{key}` ") and f" | {bench[key]:g} | " in line for line in lines
        ), key


def test_readme_quotes_the_bench_figures():
    bench = json.loads(committed("results/bench/glance_loop.json"))
    assert f"| {bench['ratio_vs_raw']:.2f} | ≥ 0.8 |" in DOCS
    assert f"| {bench['realtime_factor']:.1f} | ≥ 30 |" in DOCS
    assert bench["ratio_vs_raw"] >= 0.8 and bench["realtime_factor"] >= 30
    scale = json.loads(committed("results/bench/scale.json"))
    rates = scale["episodes_per_s"]
    row = (
        f"| {rates['local_1_workers']:.2f} | {rates['local_2_workers']:.2f} | "
        f"{rates['ray_1_nodes']:.2f} | {rates['ray_2_nodes']:.2f} |"
    )
    assert row in DOCS
    for backend in ("local", "ray"):
        b = scale[backend]
        assert (
            f"{backend}: {b['speedup_2_over_1']:.2f}× (efficiency {b['efficiency_vs_calibration']:.2f})"
            in DOCS
        )
    assert f"calibration {scale['calibration_speedup_2_processes']:.2f}×" in DOCS
    assert f"{scale['ray_overhead_ms_per_episode']:.1f} ms per episode" in DOCS
    assert scale["same_records"] is True


def test_readme_reliability_counts_match_the_slow_tests():
    from tests import test_fuzz, test_kill_anywhere

    assert f"SIGKILL at {test_kill_anywhere.KILLS} points" in DOCS
    many = test_fuzz.MANY.max_examples + test_fuzz.MANY_OBJECTS.max_examples
    assert f"{many:,} generated cases" in DOCS


@pytest.mark.parametrize("table", ["table_i", "table_ii"])
def test_readme_shows_the_committed_tactile_tables_and_claims(table):
    name = f"tactile_{table}"
    manifest = _quoted_table_and_clean_manifest(name, f"recipes/tactile/{table}.yaml")
    if table == "table_i":
        assert set(manifest["stages"]) == {"collect", "train", "eval", "report"}
        figures = ("sensor_images.png", "training.png", "estimates.png")
    else:  # the joined report; each variant has its own run folder and manifest
        assert set(manifest["stages"]["report"]["variants"]) == {
            f"{s}_{c}" for s in ("vertical", "tilted") for c in ("0.5", "1.0", "2.0")
        }
        figures = ("pivot.png",)
        for variant in manifest["stages"]["report"]["variants"]:
            sub = json.loads(committed(f"results/{name}/{variant}/manifest.json"))
            assert set(sub["stages"]) == {"collect", "train", "eval", "report"}
            assert sub["code"]["dirty"] is False
    files = tracked(f"results/{name}/figures")
    for figure in figures:
        assert f"results/{name}/figures/{figure}" in files


def test_readme_quotes_the_tactile_bench():
    bench = json.loads(committed("results/bench/tactile.json"))
    lines = DOCS.splitlines()
    for key in ("images_per_s", "ratio_vs_raw", "pivot_solve_s", "infer_ms"):
        assert any(
            line.startswith(f"| `{key}` ") and f" | {bench[key]:g} | " in line for line in lines
        ), key
    assert bench["max_abs_diff"] == 0


def _variant_manifests(name: str, manifest: dict, variants: set[str]) -> None:
    assert set(manifest["stages"]["report"]["variants"]) == variants
    for variant in variants:
        sub = json.loads(committed(f"results/{name}/{variant}/manifest.json"))
        assert set(sub["stages"]) == {"collect", "train", "eval", "report"}
        assert sub["code"]["dirty"] is False


def test_readme_shows_the_committed_compliant_hand_tables_and_claims():
    primitives = {"vertical_press", "arm_tilts", "finger_perturbations"}
    name = "compliant_hand_table_ii"
    manifest = _quoted_table_and_clean_manifest(name, "recipes/compliant_hand/table_ii.yaml")
    _variant_manifests(name, manifest, primitives)
    classifier = committed(f"results/{name}/tables/compliant_hand_classifier.md")
    text = committed(f"results/{name}/tables/{name}.md")  # the classifier's table is in it
    assert all(r in text for r in classifier.splitlines() if r.startswith("|"))
    files = tracked(f"results/{name}")
    for figure in ("traces.png", "success_95ci.png", "localisation_95ci.png"):
        assert f"results/{name}/figures/{figure}" in files
    for v in primitives:
        for figure in ("training_curves.png", "success_95ci.png"):
            assert f"results/{name}/{v}/figures/{figure}" in files


def test_readme_quotes_the_glances_bench():
    bench = json.loads(committed("results/bench/glances.json"))
    lines = DOCS.splitlines()
    for key in ("ratio_vs_raw", "realtime_factor"):
        assert any(
            line.startswith(f"| `{key}` ") and f" | {bench[key]:g} | " in line for line in lines
        ), key
    for prim, rate in bench["glances_per_s"].items():
        assert any(
            line.startswith(f"| `{prim}` ") and f" | {rate:g} |" in line for line in lines
        ), prim
    # every training object's own rate, the figure a table's collection runs at
    assert len(bench["realtime_factor_per_object"]) == 5
    for obj, rate in bench["realtime_factor_per_object"].items():
        assert any(
            line.startswith(f"| `realtime_factor`, {obj} ") and f" | {rate:g} |" in line
            for line in lines
        ), obj
    assert bench["machine"]["reference_bullet_steps_per_s"] > 0
    assert f"{bench['machine']['reference_bullet_steps_per_s']:,}" in DOCS
    assert bench["replay_max_abs_diff_m"] == 0


def _table_row(prefix: str) -> tuple[dict, list[str]]:
    """The first docs table row starting with `prefix`, as {column: cell}, and its table's
    header (the nearest header row above it)."""
    lines = DOCS.splitlines()
    i = next(i for i, line in enumerate(lines) if line.startswith(prefix))
    h = max(k for k in range(i) if lines[k + 1].startswith("|---"))

    def cells(line: str) -> list[str]:
        return [c.strip() for c in line.strip("|").split("|")]

    header = cells(lines[h])
    return dict(zip(header, cells(lines[i]), strict=True)), header


def test_readme_quotes_the_hold_bench():
    """The hold table's first row is results/bench/hold.json: the recipe's own settings."""
    bench = json.loads(committed("results/bench/hold.json"))
    assert bench["overrides"] == [] and bench["episodes"] >= 100
    row, header = _table_row("| the recipe's ")
    held = f"{bench['held_%']:.0f} % [{bench['held_lo_%']:.0f}, {bench['held_hi_%']:.0f}]"
    assert row["held"] == held
    assert row["dropped"] == str(bench["lost"]["dropped"])
    assert row["exploded"] == str(bench["lost"]["exploded"])
    assert set(bench["per_object"]) <= set(header)  # each object's column, by its name
    for name, rate in bench["per_object"].items():
        assert row[name] == f"{rate['held_%']:.0f} %", name
    # the grasp's table: its row of the recipe's hand is the same run, with the in-grasp tilt
    row, _ = _table_row("| recipe's hand ")
    assert row["held"] == held and row["tipped"] == str(bench["tipped"])
    assert row["tilt median"] == f"{bench['tilt_median_deg']:.1f}°"
    assert row["tilt p90"] == f"{bench['tilt_p90_deg']:.1f}°"
    glances = json.loads(committed("results/bench/glances.json"))
    for key in ("bullet_step_share_of_raw", "bullet_us_per_step"):
        assert f"`{key}`" in DOCS
        assert f"{glances[key]:g}" in DOCS


def test_readme_quotes_the_tilt_bench():
    """The tilt table's first row is results/bench/tilt.json: Table III's hand, seated."""
    bench = json.loads(committed("results/bench/tilt.json"))
    assert bench["overrides"] == [] and bench["seated_first"] and bench["n"] >= 10
    row = next(line for line in DOCS.splitlines() if line.startswith("| Table III's (140 g"))
    cells = [c.strip() for c in row.strip("|").split("|")]

    def count(key: str) -> str:
        return "none" if bench[key] == 0 else f"{bench[key]} of {bench['n']}"

    assert cells[1:] == [count("tilted"), f"{bench['median_tilt_deg']:.2f}°", count("came_back")]
    # where the tilt goes: the same run's pads, joints, further drift and no-load hang
    row, _ = _table_row("| Table III's, seated first (`results/bench/tilt.json`)")
    presses = bench["presses"]
    slid = [p["slide_mm"] for p in presses]
    assert row["pads slid (median, range)"] == (
        f"{bench['median_slide_mm']:.2f} mm ({min(slid):.1f}–{max(slid):.1f})"
    )
    assert row["joints turned (median)"] == f"{bench['median_yield_deg']:.2f}°"
    further = sum(p["settled_back_deg"] > p["back_deg"] for p in presses)
    assert row["further off after 3 s more hanging"] == f"{further} of {bench['n']} presses"
    assert bench["settle_s"] == 3 and bench["hang_s"] == 5
    cuboid = bench["hang"]["cuboid"]["sink_mm"]
    assert row["no load, 5 s: turned / sank (median)"] == (
        f"{bench['hang_median_tilt_deg']:.2f}° / {bench['hang_median_sink_mm']:.2f} mm"
        f" (cuboid {cuboid:.2f} mm)"
    )


def test_readme_shows_the_committed_hand_study():
    name = "compliant_hand_hand_study"
    assert shown(f"results/{name}/tables/{name}.md")
    manifest = json.loads(committed(f"results/{name}/manifest.json"))
    assert manifest["code"]["dirty"] is False
    assert manifest["stages"]["report"]["command"].startswith(  # or a report re-run on the data
        tuple(f"insertctl {c} recipes/compliant_hand/hand_study.yaml" for c in ("run", "report"))
    )
    _variant_manifests(
        name,
        manifest,
        {
            "rigid_vertical_press",
            "seated_vertical_press",
            "seated_finger_perturbations",
            "fingertip_vertical_press",
            "fingertip_finger_perturbations",
            "soft_pads_vertical_press",
            "soft_pads_finger_perturbations",
        },
    )


def test_readme_shows_the_committed_compliant_hand_table_iii_and_claims():
    """Table III at paper scale (all six rows) with its claims, from the committed recipe."""
    name = "compliant_hand_table_iii"
    manifest = _quoted_table_and_clean_manifest(name, "recipes/compliant_hand/table_iii.yaml")
    assert set(manifest["stages"]) == {"collect", "train", "eval", "report"}
    # its glances are Table II's finger-perturbation collection (collect.from_recipe)
    source = manifest["stages"]["collect"]["from_recipe"]
    assert source.endswith("compliant_hand_table_ii/finger_perturbations")
    lent = json.loads(
        committed("results/compliant_hand_table_ii/finger_perturbations/manifest.json")
    )
    assert manifest["stages"]["collect"]["fingerprint"] == lent["stages"]["collect"]["fingerprint"]
    text = committed(f"results/{name}/tables/{name}.md")
    for controller in ("sl", "dfc", "random", "rl", "resrl", "resrl_cl"):
        assert f"| {controller} | all |" in text


@pytest.mark.parametrize("table", ["table_iv", "table_v"])
def test_readme_shows_the_committed_compliant_hand_tables_iv_and_v(table):
    """Tables IV and V evaluate Table III's models (train.from_recipe): their collect and
    train stages say where the models came from."""
    name = f"compliant_hand_{table}"
    manifest = _quoted_table_and_clean_manifest(name, f"recipes/compliant_hand/{table}.yaml")
    assert set(manifest["stages"]) == {"collect", "train", "eval", "report"}
    for stage in ("collect", "train"):
        assert manifest["stages"][stage]["from_recipe"].endswith("compliant_hand_table_iii")
    text = committed(f"results/{name}/tables/{name}.md")
    for controller in ("sl", "resrl_cl"):
        assert f"| {controller} | all |" in text


def test_every_committed_claims_file_has_the_claims_columns():
    """The claims check writes `claim, reproduced, apart_95, sim_effect, paper_effect,
    evidence`; every committed table's claims file was written so, or by the code before the
    claims had their size, and then the fidelity scoreboard says so for its table."""
    from insertctl.report.claims import COLUMNS, UNSIZED_COLUMNS

    files = tracked("results/*/tables/claims.csv")
    assert len(files) >= 9  # the three papers' tables and the quickstart
    from insertctl.report.fidelity import score_run

    for rel in files:
        header = committed(rel).splitlines()[0].split(",")
        assert header in (COLUMNS, UNSIZED_COLUMNS), rel
        score = score_run(ROOT / "results" / rel.split("/")[1])
        if score is not None:
            sized = score.row()["claim_sizes"]
            assert sized.startswith("unsized" if header == UNSIZED_COLUMNS else "yes"), rel


def test_the_docs_quote_the_carry_and_envs_benches():
    carry = json.loads(committed("results/bench/carry.json"))
    for key, e in carry["iterations"].items():
        iterations, read_at = key.split()
        row = (
            f"| {iterations} | {read_at} | {e['inserted']}/{e['trials']} | "
            f"{e['worst_cell_inserted']}/{carry['trials_per_cell']} | {e['carry_turn_max_deg']:g}° |"
        )
        assert row in DOCS, row
    envs = json.loads(committed("results/bench/envs.json"))
    tactile = envs["tactile"]
    for e, loop in ((envs, envs["bare_steps_per_s"]), (tactile, tactile["observed_steps_per_s"])):
        assert e["ratio"] >= 0.8 and e["max_abs_diff_m"] == 0
        assert (
            f"| `{e['env_id']}` | {e['env_steps_per_s']:g} | {loop:g} | "
            f"{e['ratio']:g} | {e['max_abs_diff_m']:g} m |"
        ) in DOCS
    assert f"{100 * tactile['sensor_share']:.0f} % of its time" in DOCS


def test_the_collaborative_page_quotes_the_preparation_bench():
    bench = json.loads(committed("results/bench/preparation.json"))
    for held, e in bench["held"].items():
        name = (
            "the flange"
            if held == "flange"
            else f"{held} mm" + (" (the tip)" if held == "0" else "")
        )
        cells = [
            f"{e[what][pair]['inserted']}/{e[what][pair]['trials']}"
            for what in ("oracle", "teacher")
            for pair in ("steel_peg", "wooden_peg")
        ]
        assert f"| {name} | {' | '.join(cells)} |" in DOCS, name
    best = max(bench["held"], key=lambda h: bench["held"][h]["oracle_inserted"])
    # the recipes hold the point the bench found best
    for table in ("table_i", "table_ii", "teacher_study"):
        recipe = yaml.safe_load(committed(f"recipes/collaborative/{table}.yaml"))
        assert str(recipe["kind"]["params"]["held_mm"]) == best


def test_the_docs_quote_the_kernels_bench_and_list_every_bench():
    bench = json.loads(committed("results/bench/kernels.json"))
    for w in ("tcn", "vit", "critic", "numpy", "impedance"):
        e = bench[w]
        cells = f"| {e['native_s']:g} s | {e['portable_s']:g} s | {e['cost']:g} | {'yes' if e['same_bits'] else 'no'} |"  # fmt: skip
        assert cells in DOCS, w
    assert bench["kernels"]["portable"]["torch_cpu"] == "AVX2"
    assert bench["kernels"]["portable"]["mkl_cbwr"] == "COMPATIBLE"
    assert bench["kernels"]["native"]["mode"] == "native"
    # the speed page lists every bench of `make bench` with its committed file's wall time
    from insertctl.bench.__main__ import BENCHES

    speed = (ROOT / "docs" / "speed.md").read_text()
    for name in BENCHES:
        wall = json.loads(committed(f"results/bench/{name}.json"))["bench_wall_s"]
        row = next((x for x in speed.splitlines() if x.startswith(f"| `{name}` |")), "")
        cell = row.rstrip(" |").rsplit("|", 1)[-1].strip()
        assert f"`{name}.json`" in row and cell.endswith(" s") and float(cell[:-2]) == wall, name


def test_the_committed_commands_name_no_path_of_the_machine_that_ran_them():
    """Every stage's and bench's recorded command is one a user can run from the repository:
    relative paths only (a run made elsewhere and copied in records where it was made)."""
    import re

    files = tracked("results/**/manifest.json") + tracked("results/manifest.json") + tracked("results/bench/*.json")  # fmt: skip
    assert len(files) > 20
    for rel in files:
        commands = re.findall(r'"command": "([^"]*)"', committed(rel))
        for command in commands:
            assert not re.search(r"(^|\s)(/|~)", command), f"{rel}: {command}"
