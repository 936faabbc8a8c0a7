"""The documentation: a short README, a site that builds strictly, reference pages made from the
code, every committed table shown from results/, and nothing that tells how a number used to be."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
import yaml

from insertctl import parts
from tests.conftest import ROOT

PAGES = sorted((ROOT / "docs").rglob("*.md"))
SNIPPET = re.compile(r'^--8<-- "([^":]+)(?::[^"]*)?"\s*$', re.M)


def _tracked(spec: str) -> list[str]:
    listed = subprocess.run(["git", "ls-files", spec], cwd=ROOT, capture_output=True, text=True)
    return listed.stdout.split()


def test_the_readme_fits_on_a_few_screens():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 300


def test_the_recipe_reference_has_every_setting_with_its_unit():
    from insertctl.docs import recipe_reference
    from insertctl.recipe.fields import all_fields, unit_of

    page = recipe_reference()
    rows = {line.split(" | ")[0].strip("| `").replace("\\|", "|"): line for line in page.splitlines() if line.startswith("| `")}  # fmt: skip
    fields = all_fields()
    assert len(fields) > 300 and len(rows) == len(fields)
    for path, _kind, default, _ in fields:
        row = rows[path]
        assert f"| {unit_of(path) or '–'} |" in row, path
        assert f"`{default.replace('|', chr(92) + '|')}`" in row, path
    assert unit_of("scene.hole.clearance_mm") == "mm"
    assert unit_of("kind.params[collaborative].spiral.speed_mm_s") == "mm/s"
    assert unit_of("seed") == ""


def test_the_object_catalogue_lists_every_shipped_object():
    from insertctl.docs import object_catalogue
    from insertctl.objects.library import PACKAGE_OBJECTS, load_library

    page = object_catalogue()
    library = load_library(PACKAGE_OBJECTS)
    assert len(library) >= 15
    for name, spec in library.items():
        assert f"| {name} | {spec.paper} |" in page, name


def test_every_committed_result_table_is_shown_in_the_docs():
    """The site shows each committed table as a snippet read from results/ at build time (the
    joined table of a recipe with variants; the scoreboard), never a copy made by hand."""
    included = {m for page in PAGES for m in SNIPPET.findall(page.read_text())}
    for rel in included:
        assert (ROOT / rel).is_file(), rel
    runs = [m.split("/")[1] for m in _tracked("results/*/manifest.json") if m.count("/") == 2]
    assert len(runs) >= 10  # the three papers' tables and the quickstart
    tables = []
    for run in runs:  # a run's own table, named after it (its kind's generic one else)
        own = f"results/{run}/tables/{run}.md"
        if not (ROOT / own).is_file():
            kind = yaml.safe_load((ROOT / "results" / run / "recipe.resolved.yaml").read_text())["kind"]["name"]  # fmt: skip
            own = f"results/{run}/tables/{parts.EPISODE_KINDS.get(kind).load().default_table}.md"
        tables.append(own)
    missing = [t for t in tables if t not in included]
    assert not missing, missing
    assert "results/fidelity.md" in included


def test_nothing_in_the_readme_or_the_docs_names_a_commit():
    """The provenance of a table is its manifest's; the pages describe the present."""
    commit = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
    for path in [ROOT / "README.md", *PAGES]:
        text = path.read_text()
        found = commit.findall(text)
        assert not found, (path.name, found)


@pytest.mark.skipif(
    subprocess.run([sys.executable, "-c", "import mkdocs, material"]).returncode != 0,
    reason="the docs extra is not installed",
)
def test_the_site_builds_strictly(tmp_path):
    """`make docs`: a broken link, a missing page, anchor or snippet fails the build."""
    built = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
    )
    assert built.returncode == 0, built.stderr[-3000:]
    assert (tmp_path / "reference" / "recipe" / "index.html").stat().st_size > 50_000
    assert (tmp_path / "results" / "bench" / "capture.png").is_file()
