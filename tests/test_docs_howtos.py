"""The how-to pages' examples run as the pages give them.

Each page's code blocks with a `title="path"` are the files it tells you to write: a file
under `insertctl/` becomes a module of the package (its folder added to the package's path for
the test), the `insertctl/parts.py` blocks are the registry lines, run in order against the
table of parts, and any other file is written into the test's folder. The `insertctl` lines of
the page's ```bash blocks then run in that folder, in this process, with tiny episodes (the
glance loop's pages) or as the page gives them. Registrations and the page's modules are
undone after each test, so no other test sees them.
"""

from __future__ import annotations

import importlib
import re
import shlex
import sys
from itertools import product
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from insertctl import parts
from insertctl.registry import Registry
from tests.conftest import ROOT, run_cli

HOWTO = ROOT / "docs" / "howto"
PAGES = sorted(HOWTO.glob("*.md"))
FENCE = re.compile(r'^```(\w+)(?: title="([^"]+)")?\n(.*?)^```$', re.M | re.S)
PARTS_BLOCK = "insertctl/parts.py"
STAGE_COMMANDS = {"run", "collect", "train", "eval", "report"}
# tiny episodes: what every stage command of a page gets beside its own options
TINY_SETS = (
    "episode.max_glances=2",
    "collect.episodes_per_object=1",
    "eval.episodes_per_object=1",
    "glance.params.pushdown_hold_s=0.1",
    "glance.params.press_duration_s=0.3",
    "glance.params.n_bins=4",
)


def blocks(page: Path) -> list[tuple[str, str | None, str]]:
    """(language, title, text) of every fenced code block of a page."""
    return [(m[1], m[2], m[3]) for m in FENCE.finditer(page.read_text())]


def titled(page: Path) -> dict[str, str]:
    return {title: text for _, title, text in blocks(page) if title}


def registry_lines(page: Path) -> str:
    """Every `insertctl/parts.py` block of a page, in order."""
    return "\n".join(text for _, title, text in blocks(page) if title == PARTS_BLOCK)


def write_files(page: Path, folder: Path) -> None:
    """The page's files that are not part of the package, written into `folder`."""
    for title, text in titled(page).items():
        if not title.startswith("insertctl/"):
            path = folder / title
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)


def run_commands(page: Path, sets: tuple[str, ...] = TINY_SETS) -> list[str]:
    """Every `insertctl` line of the page's bash blocks, in order, through the CLI in this
    process (one worker: the parts registered here reach the episodes), each stage command
    with `sets`; their outputs."""
    outputs = []
    for lang, _, text in blocks(page):
        if lang != "bash":
            continue
        for line in text.splitlines():
            if not line.startswith("insertctl "):
                continue
            args = shlex.split(line)[1:]
            if args[0] in STAGE_COMMANDS:
                args += ["--quiet", "--workers", "1"]
                args += [a for s in sets for a in ("--set", s)]
            outputs.append(run_cli(*args).output)
    assert outputs, f"{page.name}: no insertctl command"
    return outputs


@pytest.fixture
def register(monkeypatch, tmp_path):
    """`register(page)`: the page's modules and its `insertctl/parts.py` lines, added in this
    process as the page adds them to the package; the registries, the packages' paths and
    `sys.modules` are put back afterwards."""
    for value in vars(parts).values():
        if isinstance(value, Registry):  # a copy, put back after the test
            monkeypatch.setattr(value, "_entries", dict(value._entries))
    added: list[str] = []

    def _register(page: Path) -> None:
        files = titled(page)
        for title, text in files.items():
            if not (title.startswith("insertctl/") and title.endswith(".py")):
                continue
            if title == PARTS_BLOCK:
                continue
            path = tmp_path / "package" / title
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
            package = importlib.import_module(str(Path(title).parent).replace("/", "."))
            monkeypatch.setattr(package, "__path__", [*package.__path__, str(path.parent)])
            added.append(title.removesuffix(".py").replace("/", "."))
        importlib.invalidate_caches()
        exec(compile(registry_lines(page), PARTS_BLOCK, "exec"), dict(vars(parts)))

    yield _register
    for module in added:
        sys.modules.pop(module, None)
        package, _, leaf = module.rpartition(".")
        if hasattr(sys.modules[package], leaf):
            delattr(sys.modules[package], leaf)


def table(folder: Path, run: str) -> pd.DataFrame:
    return pd.read_csv(folder / "results" / run / "tables" / "insertion.csv")


def test_every_howto_has_an_example():
    assert {p.name for p in PAGES} >= {
        "add-object.md",
        "add-hand.md",
        "add-controller.md",
        "add-episode-kind.md",
    }
    for page in PAGES:
        assert titled(page), page.name


@pytest.mark.parametrize("page", [*PAGES, ROOT / "docs" / "environments.md"], ids=lambda p: p.name)
def test_the_files_and_tests_a_page_names_exist(page):
    text = page.read_text()
    for path in re.findall(
        r"`((?:insertctl|tests|examples|recipes|objects)/[\w/.-]*(?:\.\w+|/))`", text
    ):
        assert (ROOT / path).exists(), f"{page.name}: {path}"
    sources = "\n".join(p.read_text() for p in (ROOT / "tests").glob("test_*.py"))
    for name in re.findall(r"`(test_\w+|_\w+)`", text):
        assert re.search(rf"^def {name}\(", sources, re.M), f"{page.name}: {name}"


def test_add_object(tmp_path, monkeypatch):
    page = HOWTO / "add-object.md"
    write_files(page, tmp_path)
    monkeypatch.chdir(tmp_path)
    listing, validated, _ = run_commands(page)
    assert "bolt_head" in listing and "cuboid" in listing
    assert validated.strip() == "my_recipe.yaml: ok"
    rows = table(tmp_path, "bolt_head_trial")
    assert set(rows["object"]) == {"bolt_head"}
    assert set(rows["controller"]) == {"oracle", "random"} and (rows["invalid"] == 0).all()
    used = yaml.safe_load(
        (tmp_path / "results" / "bolt_head_trial" / "objects.resolved.yaml").read_text()
    )
    assert "bolt_head" in used


def test_add_hand(tmp_path, monkeypatch, register):
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe

    page = HOWTO / "add-hand.md"
    register(page)
    assert parts.HANDS.get("round_holder").provides == {"grasps"}
    write_files(page, tmp_path)
    monkeypatch.chdir(tmp_path)
    run_commands(page)
    rows = table(tmp_path, "round_holder")
    assert set(rows["controller"]) == {"oracle", "random"} and (rows["invalid"] == 0).all()
    resolved = (tmp_path / "results" / "round_holder" / "recipe.resolved.yaml").read_text()
    assert yaml.safe_load(resolved)["scene"]["hand"]["name"] == "round_holder"
    # the scene builds the page's palm
    from insertctl.scene.scene import InsertionScene

    loaded = load_recipe(tmp_path / "round_holder.yaml")
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        scene.reset("cuboid", np.zeros(5), np.random.default_rng(0))
        c = scene.client
        assert c.getCollisionShapeData(scene.hand.palm, -1)[0][2] == c.GEOM_CYLINDER
    # the refusal the page quotes
    quoted = [text.strip() for lang, _, text in blocks(page) if lang == "text"]
    with pytest.raises(InvalidInput) as err:
        load_recipe(tmp_path / "round_holder.yaml", ["glance.name=finger_perturbations"])
    assert quoted and quoted[0] in err.value.problems, err.value.problems


def test_add_controller(tmp_path, monkeypatch, register):
    from insertctl.controller.params import DFCParams
    from insertctl.glance.base import Glance

    page = HOWTO / "add-controller.md"
    register(page)
    # built as the stage builds it: DFC's step, scaled
    entry = parts.CONTROLLERS.get("scaled_dfc")
    glance = Glance(np.zeros((0, 6)), np.zeros(0), np.zeros((4, 6)), np.array([2.0, -1.0]), 0.3, True, 0.0)  # fmt: skip
    rng = np.random.default_rng(0)
    scaled = entry.load()(entry.params(kp_source="recipe", scale=0.5), {}).act(glance, rng)
    plain = parts.CONTROLLERS.get("dfc").load()(DFCParams(kp_source="recipe"), {})
    assert np.any(scaled) and np.allclose(scaled, 0.5 * plain.act(glance, rng))
    write_files(page, tmp_path)
    monkeypatch.chdir(tmp_path)
    run_commands(page)
    rows = table(tmp_path, "scaled_dfc")
    assert set(rows["controller"]) == {"dfc", "scaled_dfc"}
    assert "controller.params[scaled_dfc].scale" in run_cli("fields").output


def test_add_episode_kind(tmp_path, monkeypatch, register):
    import pandas.testing as pdt

    from insertctl.episodes.kind import EpisodeKind
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe

    page = HOWTO / "add-episode-kind.md"
    register(page)
    entry = parts.EPISODE_KINDS.get("drop_test")
    kind = entry.load()
    assert isinstance(kind, EpisodeKind) and kind.name == "drop_test"
    assert set(kind.row_order) <= set(kind.columns)
    assert parts.CONTROLLERS.fitting("drop_test") == ["drop_from", "release"]
    write_files(page, tmp_path)
    monkeypatch.chdir(tmp_path)
    # the glance loop's controllers do not fit the kind; its own rule refuses a small floor
    recipe = tmp_path / "my_drop.yaml"
    with pytest.raises(InvalidInput) as err:
        load_recipe(recipe, ["controller={name: random}"])
    assert any("does not fit episode kind 'drop_test'" in p for p in err.value.problems), (
        err.value.problems
    )
    with pytest.raises(InvalidInput) as err:
        load_recipe(recipe, ["kind.params.floor_size_mm=50"])
    assert any(
        p.startswith("scene.objects.0: 'cuboid'") and "floor_size_mm" in p
        for p in err.value.problems
    ), err.value.problems

    # the page's commands: validate, then every stage on one worker
    validated, _ = run_commands(page, sets=())
    assert validated.strip() == "my_drop.yaml: ok"
    run = tmp_path / "runs" / "my_drop"
    table = pd.read_csv(run / "tables" / "drop_test.csv")
    assert sorted(zip(table["controller"], table["object"], strict=True)) == sorted(
        product(["drop_from", "release"], ["cuboid", "cylinder"])
    )
    assert (table["episodes"] == 3).all() and (table["invalid"] == 0).all()
    assert (run / "tables" / "drop_test.md").read_text().startswith("# my_drop: drop_test")
    assert len(pd.read_parquet(run / "data" / "collect" / "episodes.parquet")) == 2
    episodes = pd.read_parquet(run / "data" / "eval" / "episodes.parquet")
    assert len(episodes) == 12 and not episodes["invalid"].any()
    # the same starts for both controllers: drop_from 30 mm above release
    heights = episodes.pivot(
        index=["object_name", "trial"], columns="controller", values="drop_height_mm"
    )
    assert np.allclose(heights["drop_from"] - heights["release"], 30.0)
    assert heights["release"].between(40, 120).all()
    rested = episodes[episodes["at_rest"]]
    assert rested["final_z_mm"].between(0, 60).all() and not rested["fell_off"].any()
    assert (episodes["bounces"] >= 0).all()
    rows = pd.read_parquet(run / "data" / "eval" / "drops.parquet")
    every = entry.params().row_every_steps
    assert set(rows["episode_id"]) == set(episodes["episode_id"])
    assert (rows["step"] % every == 0).all() and list(rows.columns) == kind.columns

    # the same seed, the same numbers: a second run writes the same table, byte for byte
    first = {p: (run / "tables" / p).read_bytes() for p in ("drop_test.csv", "drop_test.md")}
    (tmp_path / "runs").rename(tmp_path / "first")
    run_commands(page, sets=())
    assert {p: (run / "tables" / p).read_bytes() for p in first} == first
    for name in ("episodes", "drops"):
        again = pd.read_parquet(run / "data" / "eval" / f"{name}.parquet")
        before = pd.read_parquet(tmp_path / "first" / "my_drop" / "data" / "eval" / f"{name}.parquet")  # fmt: skip
        pdt.assert_frame_equal(again, before)
