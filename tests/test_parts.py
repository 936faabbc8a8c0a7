"""The table of parts: every registered part loads, and every slot and paper table resolves."""

from __future__ import annotations

import pytest
import yaml

from insertctl import parts
from insertctl.errors import InvalidInput
from insertctl.recipe.loader import load_recipe
from insertctl.registry import load_target
from insertctl.report.references import _claims
from tests.conftest import ROOT, TINY, write_recipe

SHIPPED = sorted((ROOT / "recipes").rglob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT / "recipes")))
def test_every_shipped_recipe_names_a_paper_table_of_its_kind(path):
    raw = yaml.safe_load(path.read_text())
    reference = raw.get("report", {}).get("reference", "none")
    loaded = load_recipe(path)
    if reference != "none":
        assert loaded.recipe.kind.name in parts.PAPER_TABLES.get(reference).meta["kinds"]


@pytest.mark.parametrize("name", parts.PAPER_TABLES.names())
def test_every_paper_table_loads_its_report_and_values(name):
    entry = parts.PAPER_TABLES.get(name)
    assert callable(entry.load())
    values = load_target(entry.meta["values"])
    assert isinstance(values, dict) and values
    assert set(entry.meta["kinds"]) <= set(parts.EPISODE_KINDS.names())
    if "join" in entry.meta:
        assert callable(load_target(entry.meta["join"]))


def test_the_claims_are_of_registered_paper_tables():
    assert set(_claims()) <= set(parts.PAPER_TABLES.names())


@pytest.mark.parametrize(
    "reference, message",
    [
        (
            "table_9",
            "report.reference: unknown paper table 'table_9'; valid for episode kind 'glance_loop': compliant_hand_hand_study",
        ),
        (
            "tactile_table_i",
            "report.reference: paper table 'tactile_table_i' reports episode kind tactile_pose, not 'glance_loop'",
        ),
    ],
)
def test_a_reference_of_no_table_or_of_another_kind_is_refused(tmp_path, reference, message):
    path = write_recipe(tmp_path / "r.yaml", {**TINY, "report": {"reference": reference}})
    with pytest.raises(InvalidInput) as err:
        load_recipe(path)
    assert any(line.startswith(message) for line in err.value.problems), err.value.problems


def test_every_slot_is_a_recipe_field_and_lists_its_parameters():
    from insertctl.recipe.fields import all_fields

    paths = {row[0] for row in all_fields()}
    for slot in parts.SLOTS:
        assert slot.path in paths
    assert any(p.startswith("scene.tactile.params[gelsight_mini].") for p in paths)


@pytest.mark.parametrize(
    "data, message",
    [
        (
            {**TINY, "glance": {"name": "finger_perturbations"}},
            "scene.hand.name: hand 'rigid_holder' lacks tendon, which glance 'finger_perturbations' needs (it provides grasps; fitting: model_o)",
        ),
        (
            {**TINY, "scene": {**TINY["scene"], "tactile": {"name": "gelsight_mini"}}},
            "scene.tactile: not read by episode kind 'glance_loop'; remove it",
        ),
        (
            {**TINY, "scene": {**TINY["scene"], "hand": {"name": "parallel_gripper"}}},
            "scene.hand.name: hand 'parallel_gripper' lacks grasps, which episode kind 'glance_loop' needs (it provides parallel_jaw, tactile_pads; fitting: model_o, rigid_holder)",
        ),
    ],
)
def test_a_part_without_the_capability_a_slot_needs_is_refused(tmp_path, data, message):
    path = write_recipe(tmp_path / "r.yaml", data)
    with pytest.raises(InvalidInput) as err:
        load_recipe(path)
    assert message in err.value.problems, err.value.problems


def test_the_collaborative_kind_reads_no_hand(tmp_path):
    raw = yaml.safe_load((ROOT / "recipes/collaborative/table_i.yaml").read_text())
    raw["scene"]["hand"] = {"name": "rigid_holder", "params": {"mass_g": 100}}
    path = write_recipe(tmp_path / "r.yaml", raw)
    with pytest.raises(InvalidInput) as err:
        load_recipe(path)
    assert "scene.hand: not read by episode kind 'collaborative'; remove it" in err.value.problems


# ---- conformance: every registered scene part is built and stepped in each kind it fits ----


def _kind_recipe(kind: str) -> dict:
    """A small recipe of an episode kind, from the tests' tiny recipes."""
    from tests.test_collaborative_kind import tiny_of
    from tests.test_tactile_insertion import tiny_table_ii
    from tests.test_tactile_pose import tiny_table_i

    data = {
        "glance_loop": lambda: TINY,
        "collaborative": lambda: tiny_of("table_i"),
        "tactile_pose": tiny_table_i,
        "tactile_insertion": lambda: tiny_table_ii(variants=("vertical_1.0",)),
    }[kind]()
    return yaml.safe_load(yaml.safe_dump(data))  # a copy


def _fits(slot: str, name: str) -> list[str]:
    """The episode kinds that read `slot` and whose needs there the part meets."""
    provides = parts.slot(slot).registry.get(name).provides
    out = []
    for kind in parts.EPISODE_KINDS.names():
        entry = parts.EPISODE_KINDS.get(kind)
        needs = entry.meta.get("needs", {})
        if slot in entry.load().unused or slot not in needs:
            continue
        if set(needs[slot]) <= provides:
            out.append(kind)
    return out


SCENE_PARTS = [
    (slot, name, kind)
    for slot in ("scene.robot", "scene.hand", "scene.tactile")
    for name in parts.slot(slot).registry.names()
    for kind in _fits(slot, name)
]


def test_every_scene_part_fits_some_kind_or_says_it_is_not_driven():
    for slot in ("scene.robot", "scene.hand", "scene.tactile"):
        registry = parts.slot(slot).registry
        for name in registry.names():
            entry = registry.get(name)
            assert _fits(slot, name) or "no episode kind drives it" in entry.summary, name


def _with_part(data: dict, slot: str, name: str) -> dict:
    """The recipe with the part at the slot: with the parameters and physics of a shipped
    recipe that names it (a hand's stable time step is its own), else its defaults."""
    key = slot.split(".")[1]
    for path in SHIPPED:
        raw = yaml.safe_load(path.read_text())
        part = (raw.get("scene") or {}).get(key) or {}
        if part.get("name") == name:
            data["scene"][key] = part
            if "physics" in raw:
                data["physics"] = raw["physics"]
            return data
    data["scene"][key] = {"name": name}
    return data


def _build_and_step(kind: str, loaded) -> dict:
    """Build the kind's scene from the recipe's registries, step it, and return its
    `evaluate()` (the tactile data rig, which inserts nothing, returns its pads' images)."""
    import numpy as np

    from insertctl.scene.client import BulletClient

    recipe, objects = loaded.recipe, loaded.objects
    name = next(iter(objects))
    if kind == "glance_loop":
        from insertctl.scene.scene import InsertionScene

        with InsertionScene(recipe, objects) as scene:
            scene.reset(name, np.zeros(5), np.random.default_rng(0))
            for _ in range(5):
                scene.tick()
            return scene.evaluate()
    client = BulletClient()
    try:
        if kind == "collaborative":
            from insertctl.episodes.collaborative import CollaborativeWorker

            worker = CollaborativeWorker(recipe, objects, [], {})
            try:
                scene, _ = worker.scene_for(name)
                scene.advance(10)
                return scene.evaluate()
            finally:
                worker.close()
        if kind == "tactile_pose":
            from insertctl.scene.grasp_rig import GraspRig
            from insertctl.scene.tactile import Face, pad_images

            rig = GraspRig(recipe, objects, client)
            views = rig.grasp(name, 0.0, 0.0, 0.0, recipe.kind.params)
            sensor = parts.TACTILE_SENSORS.get(recipe.scene.tactile.name).load()(
                recipe.scene.tactile.params
            )
            images = pad_images(sensor, Face.of(objects[name]), views, None)
            return {"images": images}
        from insertctl.planner.pivot import plan_pivot
        from insertctl.scene.insertion_rig import InsertionRig

        rig = InsertionRig(
            recipe, objects[name], client, plan_pivot(objects[name], recipe.kind.params.pivot)
        )
        rig.step(10)
        return rig.evaluate()
    finally:
        client.close()


@pytest.mark.parametrize("slot, name, kind", SCENE_PARTS, ids=lambda v: str(v))
def test_every_scene_part_builds_and_steps_in_each_kind_it_fits(tmp_path, slot, name, kind):
    data = _with_part(_kind_recipe(kind), slot, name)
    loaded = load_recipe(write_recipe(tmp_path / "r.yaml", data))
    state = _build_and_step(kind, loaded)
    if "images" in state:
        assert len(state["images"]) == 2 and all(im.ndim == 3 for im in state["images"])
    else:
        assert state["success"] is False  # nothing has been inserted yet
        assert all(isinstance(v, (bool, float)) for v in state.values())


@pytest.mark.parametrize(
    "registry",
    [s.registry for s in parts.SLOTS if s.path != "collect.policy"] + [parts.PAPER_TABLES],
    ids=lambda r: r.kind,
)
def test_every_registered_part_loads_with_its_default_parameters(registry):
    from pydantic import ValidationError

    for name in registry.names():
        entry = registry.get(name)
        assert entry.load() is not None, name
        try:
            entry.params()
        except ValidationError as err:  # a part whose parameters have no defaults says which
            assert all(e["type"] == "missing" for e in err.errors()), (name, err)


# ---- conformance: every controller, glance, model and kind runs in a tiny recipe ----------


def _run_recipes(tmp_path) -> list[dict]:
    """The tiny recipes the suite runs end to end: the glance loop's (tests.conftest.TINY,
    test_cli, test_runner; the quickstart, test_cli), the compliant-hand Tables II and III (test_compliant_hand_tables),
    the collaborative Tables I and II (test_collaborative_kind), the tactile Tables I and II
    (test_tactile_pose, test_tactile_insertion)."""
    from tests.test_collaborative_kind import tiny_of
    from tests.test_compliant_hand_tables import tiny
    from tests.test_tactile_insertion import tiny_table_ii
    from tests.test_tactile_pose import tiny_table_i

    quickstart = yaml.safe_load((ROOT / "recipes" / "quickstart.yaml").read_text())
    out = [
        TINY,
        quickstart,
        tiny_of("table_i"),
        tiny_of("table_ii"),
        tiny_table_i(),
        tiny_table_ii(),
    ]
    for table in ("table_ii", "table_iii"):
        path = tiny(table, tmp_path / table)
        out.append({**yaml.safe_load(path.read_text()), "kind": {"name": "glance_loop"}})
    expanded = []
    for data in out:  # each variant's own parts (its `--set` style keys)
        expanded.append(data)
        for variant in (data.get("variants") or {}).values():
            v = variant or {}
            expanded.append(
                {
                    **data,
                    "glance": {"name": v["glance.name"]}
                    if "glance.name" in v
                    else data.get("glance"),
                    "eval": {"baselines": v.get("eval.baselines", data["eval"].get("baselines"))},
                }
            )
    return expanded


def test_every_controller_glance_model_and_kind_runs_in_a_tiny_recipe_of_each_kind_it_fits(
    tmp_path,
):
    (tmp_path / "table_ii").mkdir()
    (tmp_path / "table_iii").mkdir()
    ran: set[tuple[str, str, str]] = set()
    for data in _run_recipes(tmp_path):
        kind = (data.get("kind") or {}).get("name", "glance_loop")
        ran.add(("episode kind", kind, kind))
        if data.get("glance"):
            ran.add(("glance primitive", data["glance"]["name"], kind))
        named = [data["controller"], data["collect"].get("policy")] + list(
            data["eval"].get("baselines") or []
        )
        ran |= {("controller", c["name"], kind) for c in named if c}
        ran |= {("model", m["name"], kind) for m in data["train"].get("models") or []}
    for registry in (parts.EPISODE_KINDS, parts.GLANCES, parts.CONTROLLERS, parts.MODELS):
        for name in registry.names():
            kinds = registry.get(name).meta.get(
                "kinds", (name,) if registry is parts.EPISODE_KINDS else None
            )
            for kind in kinds or ():
                assert (registry.kind, name, kind) in ran, (
                    f"no tiny {kind} recipe runs {registry.kind} {name!r}"
                )
