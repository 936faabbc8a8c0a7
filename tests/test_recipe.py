"""Validation: every kind of error gives its dotted-path line, exit 2 and no output folder."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from insertctl.cli import app
from insertctl.errors import InvalidInput
from insertctl.recipe.loader import load_recipe
from tests.conftest import TINY, write_recipe

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]


def _mutated(**changes) -> dict:
    data = copy.deepcopy(TINY)
    for dotted, value in changes.items():
        node = data
        keys = dotted.split("__")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return data


CASES = [
    ("unknown key", _mutated(scene__board_mm=3), "scene.board_mm: Extra inputs are not permitted"),
    ("wrong type", _mutated(seed="abc"), "seed: Input should be a valid integer"),
    (
        "out of range",
        _mutated(physics={"timestep_s": -1}),
        "physics.timestep_s: Input should be greater than 0",
    ),
    (
        "unknown object",
        _mutated(scene__objects=["cuboid", "teapot"]),
        "scene.objects.1: unknown object 'teapot'; valid: ",
    ),
    (
        "unknown controller",
        _mutated(controller={"name": "pid"}),
        "controller.name: unknown controller 'pid'; valid for episode kind 'glance_loop': dfc, oracle, random, resample, rl, sl",
    ),
    (
        "bad component param",
        _mutated(glance={"name": "vertical_press", "params": {"n_bins": 0}}),
        "glance.params.n_bins: Input should be greater than or equal to 1",
    ),
    (
        "robot of another episode kind",
        _mutated(scene__robot={"name": "kuka_iiwa"}),
        "scene.robot.name: robot 'kuka_iiwa' lacks cartesian_wrist, which episode kind 'glance_loop' needs (it provides torque_controlled; fitting: floating)",
    ),
    (
        "robot no kind drives",
        _mutated(scene__robot={"name": "franka_panda"}),
        "scene.robot.name: robot 'franka_panda' lacks cartesian_wrist, which episode kind 'glance_loop' needs (it provides nothing; fitting: floating)",
    ),
    (
        "model not trained",
        _mutated(train={"models": []}),
        "controller.params: needs model 'dfc_gain'; add {name: dfc_gain} to train.models",
    ),
    (
        "board too small",
        _mutated(scene__hole={"board_size_mm": 40}),
        "scene.hole.board_size_mm: 40 is too small for the hole of 'cuboid'",
    ),
    ("name leaves the results folder", _mutated(name=".."), "name: String should match pattern"),
    (
        "unknown episode kind",
        _mutated(kind={"name": "fluid"}),
        "kind.name: unknown episode kind 'fluid'; valid: collaborative, glance_loop",
    ),
    (
        "eval object not collected",
        _mutated(eval={"objects": ["hex_prism"]}),
        "eval.objects.0: 'hex_prism' is not among scene.objects",
    ),
    (
        "one controller twice under one name",
        _mutated(eval={"baselines": [{"name": "random"}, {"name": "random"}]}),
        "eval.baselines.1.name: 'random' is already evaluated",
    ),
    (
        "a label that leaves the folder",
        _mutated(train={"models": [{"name": "dfc_gain", "label": "../x"}]}),
        "train.models.0.label: String should match pattern",
    ),
    (
        "sensor faster than physics",
        _mutated(scene__ft_sensor={"rate_hz": 1000}),
        "scene.ft_sensor.rate_hz: exceeds the physics rate",
    ),
]


@pytest.mark.parametrize("label,data,expected", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("command", ["validate", "run"])
def test_invalid_recipe_reports_path_and_exits_2(tmp_path, label, data, expected, command):
    path = write_recipe(tmp_path / "bad.yaml", data)
    out = tmp_path / "results"
    args = [command, str(path)] + (["--out", str(out), "--quiet"] if command == "run" else [])
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert expected in result.stderr
    assert "Traceback" not in result.output
    assert not out.exists()


def test_yaml_syntax_error_names_file_line_and_column(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\nscene:\n  objects: [cuboid\n  hole: {}\n")
    result = runner.invoke(app, ["collect", str(path), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2
    line = result.stderr.strip().splitlines()[0]
    assert line.startswith(f"{path}:4:")
    assert not (tmp_path / "r").exists()


def test_every_problem_is_listed(tmp_path):
    data = _mutated(seed="abc", scene__board_mm=3)
    result = runner.invoke(app, ["validate", str(write_recipe(tmp_path / "bad.yaml", data))])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 2


def test_structural_and_name_problems_are_listed_together(tmp_path):
    data = _mutated(seed="abc", scene__objects=["cuboid", "teapot"], controller={"name": "pid"})
    result = runner.invoke(app, ["validate", str(write_recipe(tmp_path / "bad.yaml", data))])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert lines[0] == "seed: Input should be a valid integer, unable to parse string as an integer"
    assert any(line.startswith("scene.objects.1: unknown object 'teapot'") for line in lines)
    assert any(line.startswith("controller.name: unknown controller 'pid'") for line in lines)
    assert len(lines) == 3


def test_valid_recipe_passes(tiny_recipe):
    result = runner.invoke(app, ["validate", str(tiny_recipe)])
    assert result.exit_code == 0, result.output
    assert "ok" in result.stdout


def test_shipped_recipes_validate():
    from tests.conftest import ROOT

    paths = sorted((ROOT / "recipes").glob("*.yaml"))
    assert paths
    result = runner.invoke(app, ["validate", *map(str, paths)])
    assert result.exit_code == 0, result.output


def test_set_overrides_are_applied_and_validated(tiny_recipe):
    loaded = load_recipe(
        tiny_recipe, ["seed=11", "scene.objects.0=square_prism", "glance.params.n_bins=6"]
    )
    assert loaded.recipe.seed == 11
    assert list(loaded.objects) == ["square_prism", "cylinder"]
    assert loaded.recipe.glance.params.n_bins == 6
    with pytest.raises(InvalidInput) as err:
        load_recipe(tiny_recipe, ["physics.solver_iterations=many"])
    assert err.value.problems == [
        "physics.solver_iterations: Input should be a valid integer, unable to parse string as an integer"
    ]
    result = runner.invoke(app, ["validate", str(tiny_recipe), "--set", "scene.nope=1"])
    assert result.exit_code == 2 and "scene.nope: Extra inputs are not permitted" in result.stderr


def test_set_gives_string_fields_the_text_as_typed(tiny_recipe):
    loaded = load_recipe(tiny_recipe, ["description=yes", "name=2024-01-01"])
    assert (loaded.recipe.description, loaded.recipe.name) == ("yes", "2024-01-01")


def test_non_text_file_is_invalid_input(tmp_path):
    path = tmp_path / "bin.yaml"
    path.write_bytes(b"\xff\xfe\x00name")
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2 and "not a UTF-8 text file" in result.stderr


def test_component_params_are_typed(tiny_recipe):
    from insertctl.controller.params import DFCParams
    from insertctl.glance.params import VerticalPressParams

    r = load_recipe(tiny_recipe).recipe
    assert isinstance(r.glance.params, VerticalPressParams)
    assert isinstance(r.controller.params, DFCParams) and r.controller.params.kp_source == "trained"


def test_user_objects_dir_relative_to_recipe(tmp_path):
    objects = tmp_path / "my_objects"
    objects.mkdir()
    (objects / "bolt.yaml").write_text(
        "name: bolt\npaper: user\nshape: {type: prism, n_sides: 6, across_flats_mm: 13}\n"
        "height_mm: 40\nmass_g: 30\nfriction: 0.4\nclearance_mm: 0.8\n"
    )
    data = _mutated(scene__objects=["bolt"])
    data["scene"]["objects_dir"] = "my_objects"
    loaded = load_recipe(write_recipe(tmp_path / "r.yaml", data))
    assert loaded.objects["bolt"].clearance_mm == 0.8


def test_bad_object_file_names_file_and_field(tmp_path):
    objects = tmp_path / "objs"
    objects.mkdir()
    (objects / "blob.yaml").write_text(
        "name: blob\npaper: user\nshape: {type: cylinder}\nheight_mm: 1\nmass_g: 1\nfriction: 0.5\nclearance_mm: 1\n"
    )
    data = _mutated(scene__objects=["blob"])
    data["scene"]["objects_dir"] = "objs"
    with pytest.raises(InvalidInput) as err:
        load_recipe(write_recipe(tmp_path / "r.yaml", data))
    assert err.value.problems == [f"{objects / 'blob.yaml'}: shape.diameter_mm: Field required"]


def _models_under(model, seen):
    import typing

    from pydantic import BaseModel

    if model in seen:
        return
    seen.add(model)
    for field in model.model_fields.values():
        for t in (field.annotation, *typing.get_args(field.annotation)):
            for u in (t, *typing.get_args(t)):
                if isinstance(u, type) and issubclass(u, BaseModel):
                    _models_under(u, seen)


def test_every_setting_is_described_and_strict():
    from insertctl import parts
    from insertctl.objects.spec import ObjectSpec
    from insertctl.recipe.schema import Recipe

    seen: set = set()
    for root in (Recipe, ObjectSpec):
        _models_under(root, seen)
    for slot in parts.SLOTS:
        for name in slot.registry.names():
            _models_under(slot.registry.get(name).params, seen)
    assert len(seen) > 20
    for model in seen:
        assert model.model_config.get("extra") == "forbid", model.__name__
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name} has no description"


def test_the_box_ring_board_takes_round_objects_only(tmp_path):
    from typer.testing import CliRunner

    from insertctl.cli import app
    from tests.conftest import TINY, write_recipe

    recipe = write_recipe(
        tmp_path / "r.yaml",
        {
            **TINY,
            "scene": {"objects": ["cuboid", "steel_peg"], "hole": {"construction": "box_ring"}},
        },
    )
    result = CliRunner().invoke(app, ["validate", str(recipe)])
    assert result.exit_code == 2
    assert (
        "scene.hole.construction: box_ring holds round holes only; 'cuboid' is a box"
        in result.stderr
    )
    assert "steel_peg" not in result.stderr


def test_a_recipe_taking_its_models_from_another_is_checked_against_it():
    """train.from_recipe: the named recipe is loaded (and its problems named under the key);
    the models the controllers need must be among its models; the world its models saw (hand,
    glance, physics, ...) must be this one's; no collect section, no loop, no variants."""
    iv = ROOT / "recipes" / "compliant_hand" / "table_iv.yaml"
    loaded = load_recipe(iv)
    assert loaded.upstream.recipe.name == "compliant_hand_table_iii"
    cases = {
        "glance.params.n_bins=10": "glance: differs from that of table_iii.yaml (train.from_recipe)",
        "physics.timestep_s=0.004": "physics: differs from that of table_iii.yaml",
        "scene.curve_segments=64": "scene.curve_segments: differs from that of table_iii.yaml",
        "controller.params.model=tcn2": "controller.params: needs model 'tcn2', which",
        "collect.episodes_per_object=3": "collect: the data and models come from train.from_recipe",
        "train.from_recipe=table_iv.yaml": "train.from_recipe: table_iv.yaml: takes its models from this recipe again (a loop)",
        "train.from_recipe=table_ii.yaml": "train.from_recipe: table_ii.yaml: has variants",
        "train.from_recipe=none.yaml": "train.from_recipe: none.yaml: no such recipe file",
        "train.models=[{name: dfc_gain}]": "train: give train.models or train.from_recipe, not both",
    }
    _refused(iv, cases)


def _refused(path: Path, cases: dict[str, str]) -> None:
    """Each override makes the recipe fail to load with a problem starting as given."""
    for override, expected in cases.items():
        with pytest.raises(InvalidInput) as err:
            load_recipe(path, [override])
        assert any(p.startswith(expected) for p in err.value.problems), (override, err.value)


def sourced_table_iii(folder: Path) -> Path:
    """Table III's recipe training on Table II's finger-perturbation collection
    (collect.from_recipe), with Table II's objects, in `folder` beside copies of Tables II and IV."""
    hand = ROOT / "recipes" / "compliant_hand"
    for name in ("table_ii", "table_iv"):
        (folder / f"{name}.yaml").write_text((hand / f"{name}.yaml").read_text())
    ii, r = (yaml.safe_load((hand / f"{n}.yaml").read_text()) for n in ("table_ii", "table_iii"))
    r["collect"] = {"from_recipe": "table_ii.yaml", "from_variant": "finger_perturbations"}
    r["scene"]["objects"], r["eval"]["objects"] = ii["scene"]["objects"], ii["eval"]["objects"]
    path = folder / "table_iii.yaml"
    path.write_text(yaml.safe_dump(r, sort_keys=False))
    return path


def test_a_recipe_training_on_another_ones_data_is_checked_against_it(tmp_path):
    """collect.from_recipe: the named recipe (its variant) is loaded and its collect settings
    become this recipe's; the world its data was collected in (scene, physics, the sections
    the episodes read; not the seed) must be this one's; no own collect settings beside it, a
    variant where it has variants, one that it has, no loop."""
    iii = sourced_table_iii(tmp_path)
    loaded = load_recipe(iii)
    source = loaded.source
    assert (source.recipe.name, loaded.collect_from.from_variant) == (
        "compliant_hand_table_ii",
        "finger_perturbations",
    )
    assert loaded.recipe.collect.episodes_per_object == source.recipe.collect.episodes_per_object
    assert loaded.recipe.collect.test_objects == source.recipe.collect.test_objects
    load_recipe(iii, ["seed=9", "eval.episodes_per_object=3"])  # not the data's world
    # the workers' copy (as JSON) validates: the recipe holds the source's settings alone
    from insertctl.recipe.schema import Recipe

    again = Recipe.model_validate_json(loaded.recipe.model_dump_json())
    dumps = [r.collect.model_dump(mode="json") for r in (again, loaded.recipe, source.recipe)]
    assert dumps[0] == dumps[1] == dumps[2]
    cases = {
        "physics.timestep_s=0.002": "physics: differs from that of table_ii.yaml's variant finger_perturbations (collect.from_recipe)",
        "glance.params.n_bins=10": "glance: differs from that of table_ii.yaml's variant",
        "episode.max_glances=5": "episode: differs from",
        "scene.hole.depth_mm=20": "scene: differs from",
        "collect.from_variant=nope": "collect.from_recipe: table_ii.yaml: has no variant 'nope' (vertical_press, arm_tilts, finger_perturbations)",
        "collect.from_variant=null": "collect.from_recipe: table_ii.yaml: has variants (vertical_press, arm_tilts, finger_perturbations); name one with collect.from_variant",
        "collect.episodes_per_object=3": "collect: give collect.from_recipe or collect settings, not both (episodes_per_object)",
        "collect.from_recipe=table_iii.yaml": "collect.from_recipe: table_iii.yaml: takes its data from this recipe again (a loop)",
        "collect.from_recipe=table_iv.yaml": "collect.from_recipe: table_iv.yaml: train.from_recipe: table_iii.yaml: takes its models from this recipe again (a loop)",
        "collect.from_recipe=none.yaml": "collect.from_recipe: none.yaml: no such recipe file",
        "collect={from_variant: arm_tilts}": "collect: collect.from_variant names a variant of collect.from_recipe",
    }
    _refused(iii, cases)
    # resolved, it names the data's recipe alone and loads again from its run folder
    from insertctl.recipe.loader import resolved_yaml

    dest = tmp_path / "out" / "compliant_hand_table_iii"
    dest.mkdir(parents=True)
    text = resolved_yaml(loaded.recipe, iii.parent, dest, loaded.collect_from)
    assert yaml.safe_load(text)["collect"] == {
        "from_recipe": "../../table_ii.yaml",
        "from_variant": "finger_perturbations",
    }
    (dest / "recipe.resolved.yaml").write_text(text)
    again = load_recipe(dest / "recipe.resolved.yaml")
    assert again.source.path.resolve() == loaded.source.path.resolve()
    assert _fingerprints(again) == _fingerprints(loaded)


def _fingerprints(loaded) -> dict:
    """The collect and train stages' fingerprints of a loaded recipe (its maker's where it
    takes its models from train.from_recipe), as the manifest records them."""
    from insertctl.stages import Context, _hash

    maker = Context(loaded, Path("unused"), 1, False, True).maker()
    return {"collect": maker.fingerprint("collect"), "train": _hash(maker.train_settings())}


def test_a_resolved_recipe_loads_again_from_its_run_folder_with_the_same_settings(tmp_path):
    """recipe.resolved.yaml is a recipe: every shipped recipe and variant, resolved into a
    folder elsewhere, loads from there to the same settings and fingerprints; the sections its
    episode kind does not read are left out (the loader refuses them), and so is `collect`
    where train.from_recipe collects, and `collect` is its reference alone where
    collect.from_recipe collects; train.from_recipe, collect.from_recipe and
    scene.objects_dir, relative to the recipe's folder, are rewritten relative to the run
    folder."""
    from insertctl.recipe.loader import load_variants, resolved_yaml

    kinds, upstreams, sources = set(), 0, 0
    for path in sorted((ROOT / "recipes").rglob("*.yaml")):
        for name, loaded in load_variants(path):
            dest = tmp_path / "out" / path.stem / (name or "")
            dest.mkdir(parents=True, exist_ok=True)
            resolved = dest / "recipe.resolved.yaml"
            resolved.write_text(
                resolved_yaml(loaded.recipe, path.parent, dest, loaded.collect_from)
            )
            again = load_recipe(resolved)
            mine, theirs = loaded.recipe.model_dump(), again.recipe.model_dump()
            mine["train"].pop("from_recipe"), theirs["train"].pop("from_recipe")
            assert mine == theirs, (path, name)
            assert _fingerprints(again) == _fingerprints(loaded), (path, name)
            kinds.add(loaded.recipe.kind.name)
            if loaded.upstream is not None:
                upstreams += 1
                assert again.upstream.path.resolve() == loaded.upstream.path.resolve()
            if loaded.source is not None:
                sources += 1
                assert again.source.path.resolve() == loaded.source.path.resolve()
    assert {"glance_loop", "collaborative", "tactile_pose", "tactile_insertion"} <= kinds
    assert upstreams >= 2  # Tables IV and V
    assert sources >= 1  # Table III
    # a user's objects folder beside the recipe
    (tmp_path / "mine" / "objs").mkdir(parents=True)
    (tmp_path / "mine" / "objs" / "bolt.yaml").write_text(
        "name: bolt\npaper: user\nshape: {type: prism, n_sides: 6, across_flats_mm: 13}\n"
        "height_mm: 40\nmass_g: 30\nfriction: 0.4\nclearance_mm: 0.8\n"
    )
    data = _mutated(scene__objects=["bolt"])
    data["scene"]["objects_dir"] = "objs"
    loaded = load_recipe(write_recipe(tmp_path / "mine" / "r.yaml", data))
    dest = tmp_path / "runs" / "r"
    dest.mkdir(parents=True)
    text = resolved_yaml(loaded.recipe, loaded.path.parent, dest)
    assert "objects_dir: ../../mine/objs" in text
    (dest / "recipe.resolved.yaml").write_text(text)
    again = load_recipe(dest / "recipe.resolved.yaml")
    assert again.objects == loaded.objects


def test_every_committed_resolved_recipe_loads_and_gives_its_runs_fingerprints():
    """Each committed run's recipe.resolved.yaml loads from where it lies, and gives the
    collect and train fingerprints its manifest recorded: it says what made the tables, and
    `insertctl run results/<run>/recipe.resolved.yaml --resume` would keep the run's stages."""
    checked = 0
    for path in sorted((ROOT / "results").rglob("recipe.resolved.yaml")):
        loaded = load_recipe(path)
        stages = json.loads((path.parent / "manifest.json").read_text())["stages"]
        recorded = {s: stages[s]["fingerprint"] for s in ("collect", "train") if s in stages}
        if loaded.recipe.variants:
            assert not recorded, path  # a recipe with variants: its variants' runs hold them
            continue
        assert recorded, path
        assert {s: _fingerprints(loaded)[s] for s in recorded} == recorded, path
        checked += 1
    assert checked >= 20


def test_a_field_added_later_leaves_fingerprints_at_its_default_only():
    """`added_later` fields are left out of the hashed dump where they hold their default, at
    any depth (a section, a list of parts, their params), and kept where set."""
    from pydantic import BaseModel

    from insertctl.later import added_later, drop_later_defaults

    class Params(BaseModel):
        old: int = 1
        new: float = added_later(0.5)

    class Part(BaseModel):
        name: str
        params: Params

    class Section(BaseModel):
        parts: list[Part]
        flag: str | None = added_later(None)

    value = Section(parts=[Part(name="a", params=Params()), Part(name="b", params=Params(new=2.0))])
    dump = value.model_dump(mode="json")
    drop_later_defaults(value, dump)
    assert dump == {"parts": [{"name": "a", "params": {"old": 1}},
                              {"name": "b", "params": {"old": 1, "new": 2.0}}]}  # fmt: skip
    value = Section(parts=[], flag="x")
    dump = value.model_dump(mode="json")
    drop_later_defaults(value, dump)
    assert dump == {"parts": [], "flag": "x"}
