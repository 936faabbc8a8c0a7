"""Load a recipe file, apply `--set` overrides, validate, resolve names.

Every problem becomes one `dotted.path: message` line (YAML syntax errors: `file:line:col:`);
nothing is written before this succeeds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from insertctl.errors import InvalidInput
from insertctl.objects.library import (
    PACKAGE_OBJECTS,
    format_validation_error,
    load_library,
    load_yaml,
)
from insertctl.objects.spec import ObjectSpec
from insertctl.recipe.schema import Component, Recipe


@dataclass
class Loaded:
    recipe: Recipe
    objects: dict[str, ObjectSpec]  # the recipe's objects, in recipe order
    path: Path


def parse_override(text: str) -> tuple[list[str], Any]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise InvalidInput([f"--set {text}: expected dotted.key=value"])
    try:
        parsed = yaml.safe_load(value) if value.strip() else ""
    except yaml.YAMLError:
        parsed = value
    return key.strip().split("."), parsed


def apply_override(data: dict, keys: list[str], value: Any) -> None:
    node: Any = data
    for i, key in enumerate(keys[:-1]):
        nxt = _child(node, key, keys[: i + 1])
        if nxt is None:
            nxt = {}
            _assign(node, key, nxt, keys[: i + 1])
        node = nxt
    _assign(node, keys[-1], value, keys)


def _child(node: Any, key: str, path: list[str]) -> Any:
    if isinstance(node, dict):
        return node.get(key)
    if isinstance(node, list) and key.isdigit() and int(key) < len(node):
        return node[int(key)]
    raise InvalidInput([f"{'.'.join(path)}: cannot set inside a {type(node).__name__}"])


def _assign(node: Any, key: str, value: Any, path: list[str]) -> None:
    if isinstance(node, dict):
        node[key] = value
    elif isinstance(node, list) and key.isdigit() and int(key) < len(node):
        node[int(key)] = value
    else:
        raise InvalidInput([f"{'.'.join(path)}: no such list index or key"])


def type_component(comp: Component, registry) -> None:
    """Replace `comp.params` (a mapping) by the registered parameter model; idempotent."""
    entry = registry.get(comp.name)
    if not isinstance(comp.params, entry.params):
        comp.params = entry.params.model_validate(comp.params if comp.params is not None else {})


def components(recipe: Recipe):
    """Every named component of a recipe with its registry and dotted path."""
    from insertctl import parts

    yield recipe.scene.robot, parts.ROBOTS, "scene.robot"
    yield recipe.scene.hand, parts.HANDS, "scene.hand"
    yield recipe.glance, parts.GLANCES, "glance"
    yield recipe.controller, parts.CONTROLLERS, "controller"
    yield recipe.collect.policy, parts.CONTROLLERS, "collect.policy"
    for i, comp in enumerate(recipe.eval.baselines):
        yield comp, parts.CONTROLLERS, f"eval.baselines.{i}"
    for i, comp in enumerate(recipe.train.models):
        yield comp, parts.MODELS, f"train.models.{i}"


def typed(recipe: Recipe) -> Recipe:
    """Type every component's params (for recipes built in code or read back from JSON)."""
    for comp, registry, _ in components(recipe):
        type_component(comp, registry)
    return recipe


def _component_problems(comp: Component, registry, where: str) -> list[str]:
    if comp.name not in registry:
        return [f"{where}.name: {registry.unknown_message(comp.name)}"]
    entry = registry.get(comp.name)
    if comp.params is not None and not isinstance(comp.params, (dict, entry.params)):
        return [f"{where}.params: expected a mapping of parameters"]
    try:
        type_component(comp, registry)
    except ValidationError as err:
        return format_validation_error(err, prefix=f"{where}.params.")
    if entry.meta.get("drivable") is False:
        return [f"{where}.name: robot {comp.name!r} loads but cannot be driven yet; use 'floating'"]
    return []


def resolve(recipe: Recipe, base_dir: Path) -> dict[str, ObjectSpec]:
    problems: list[str] = []
    for comp, registry, where in components(recipe):
        problems += _component_problems(comp, registry, where)

    library = load_library(PACKAGE_OBJECTS)
    if recipe.scene.objects_dir is not None:
        user_dir = recipe.scene.objects_dir if recipe.scene.objects_dir.is_absolute() else base_dir / recipe.scene.objects_dir
        if not user_dir.is_dir():
            problems.append(f"scene.objects_dir: {recipe.scene.objects_dir} is not a folder")
        else:
            library.update(load_library(user_dir))
    chosen: dict[str, ObjectSpec] = {}
    for i, name in enumerate(recipe.scene.objects):
        if name not in library:
            problems.append(f"scene.objects.{i}: unknown object {name!r}; valid: {', '.join(sorted(library))}")
        elif name in chosen:
            problems.append(f"scene.objects.{i}: {name!r} is listed twice")
        else:
            chosen[name] = library[name]
    if problems:
        raise InvalidInput(problems)
    return chosen


def load_recipe(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Loaded:
    path = Path(path)
    data = load_yaml(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InvalidInput([f"{path}: expected a mapping of recipe sections"])
    for text in overrides:
        keys, value = parse_override(text)
        apply_override(data, keys, value)
    try:
        recipe = Recipe.model_validate(data)
    except ValidationError as err:
        raise InvalidInput(format_validation_error(err)) from None
    objects = resolve(recipe, path.parent)
    return Loaded(recipe, objects, path)


def resolved_yaml(recipe: Recipe) -> str:
    return yaml.safe_dump(recipe.model_dump(mode="json"), sort_keys=False)
