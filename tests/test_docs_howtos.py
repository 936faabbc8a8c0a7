"""The how-to pages' examples run as the pages give them.

Each page's code blocks with a `title="path"` are the files it tells you to write: a file
under `insertctl/` becomes a module of the package (its folder added to the package's path for
the test), `insertctl/parts.py` is the registry line, run against the table of parts, and any
other file is written into the test's folder. The `insertctl` lines of the page's ```bash
blocks then run in that folder, in this process, with tiny episodes. Registrations are undone
after each test, so no other test sees them.
"""

from __future__ import annotations

import importlib
import re
import shlex
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from insertctl import parts
from insertctl.registry import Registry
from tests.conftest import ROOT, run_cli, write_recipe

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


def write_files(page: Path, folder: Path) -> None:
    """The page's files that are not part of the package, written into `folder`."""
    for title, text in titled(page).items():
        if not title.startswith("insertctl/"):
            path = folder / title
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)


def run_commands(page: Path) -> list[str]:
    """Every `insertctl` line of the page's bash blocks, in order, through the CLI in this
    process (one worker: the parts registered here reach the episodes); their outputs."""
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
                args += [a for s in TINY_SETS for a in ("--set", s)]
            outputs.append(run_cli(*args).output)
    assert outputs, f"{page.name}: no insertctl command"
    return outputs


@pytest.fixture
def register(monkeypatch, tmp_path):
    """`register(page)`: the page's modules and its `insertctl/parts.py` lines, added in this
    process as the page adds them to the package."""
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
        exec(compile(files[PARTS_BLOCK], PARTS_BLOCK, "exec"), dict(vars(parts)))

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


def test_add_episode_kind(tmp_path, register):
    from insertctl.episodes.kind import EpisodeKind
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe

    page = HOWTO / "add-episode-kind.md"
    register(page)
    kind = parts.EPISODE_KINDS.get("my_kind").load()
    assert isinstance(kind, EpisodeKind) and kind.name == "my_kind"
    assert set(kind.row_order) <= set(kind.columns)
    assert callable(kind.worker_class.run) and callable(kind.worker_class.close)
    # registered: a recipe may name it, and the glance loop's controllers do not fit it
    recipe = {
        "name": "k",
        "kind": {"name": "my_kind"},
        "scene": {"objects": ["cuboid"]},
        "controller": {"name": "random"},
    }
    with pytest.raises(InvalidInput) as err:
        load_recipe(write_recipe(tmp_path / "k.yaml", recipe))
    assert any("does not fit episode kind 'my_kind'" in p for p in err.value.problems), (
        err.value.problems
    )
