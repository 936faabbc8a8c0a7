"""Load a recipe file, apply `--set` overrides, validate, resolve names.

Every problem becomes one `dotted.path: message` line (YAML syntax errors: `file:line:col:`);
nothing is written before this succeeds.
"""

from __future__ import annotations

import contextlib
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from insertctl import parts
from insertctl.errors import InvalidInput
from insertctl.objects import geometry
from insertctl.objects.library import (
    PACKAGE_OBJECTS,
    format_validation_error,
    load_library,
    load_yaml,
)
from insertctl.objects.spec import ObjectSpec
from insertctl.recipe.schema import LABEL, CollectConfig, Component, Recipe
from insertctl.registry import load_target


@dataclass
class Loaded:
    recipe: Recipe
    objects: dict[str, ObjectSpec]  # the recipe's objects, in recipe order
    path: Path
    upstream: Loaded | None = None  # the recipe named by train.from_recipe, loaded
    source: Loaded | None = None  # the recipe (variant) named by collect.from_recipe, loaded
    # the collect section as written where it names collect.from_recipe (the recipe's own is
    # then the source's, so that every reader, and the workers' copy, sees those settings)
    collect_from: CollectConfig | None = None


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


def _named(root, child):
    """(component, registry, dotted path) at every slot; `child(node, key)` reads one level
    of a typed recipe or of its raw mapping, returning None where it is missing."""
    for slot in parts.SLOTS:
        node = root
        for key in slot.keys:
            node = child(node, key)
        if slot.many:
            for i, comp in enumerate(node if isinstance(node, list) else []):
                yield comp, slot.registry, f"{slot.path}.{i}"
        elif node is not None:
            yield node, slot.registry, slot.path


def components(recipe: Recipe):
    """Every named component of a recipe with its registry and dotted path."""
    yield from _named(recipe, getattr)


def typed(recipe: Recipe) -> Recipe:
    """Type every component's params (for recipes built in code or read back from JSON)."""
    for comp, registry, _ in components(recipe):
        type_component(comp, registry)
    return recipe


def _component_problems(comp: Component, registry, where: str, kind: str) -> list[str]:
    if comp.name not in registry:
        return [f"{where}.name: {registry.unknown_message(comp.name, kind)}"]
    entry = registry.get(comp.name)
    if comp.params is not None and not isinstance(comp.params, (dict, entry.params)):
        return [f"{where}.params: expected a mapping of parameters"]
    try:
        type_component(comp, registry)
    except ValidationError as err:
        return format_validation_error(err, prefix=f"{where}.params.")
    return _fit_problems(comp, entry, registry, where, kind)


def _fit_problems(comp: Component, entry, registry, where: str, kind: str) -> list[str]:
    """A part that the recipe's episode kind cannot drive, or that drives another stage."""
    kinds = entry.meta.get("kinds")
    if kinds is not None and kind not in kinds:
        if not kinds:
            return [
                f"{where}.name: {registry.kind} {comp.name!r} loads, but no episode kind drives it yet"
            ]
        fitting = registry.fitting(kind)
        return [
            f"{where}.name: {registry.kind} {comp.name!r} does not fit episode kind {kind!r}; it fits {', '.join(kinds)} (for {kind}: {', '.join(fitting) or 'none'})"
        ]
    stages = entry.meta.get("stages")
    stage = "collect" if where == "collect.policy" else "eval"
    if stages is not None and registry.kind == "controller" and stage not in stages:
        return [
            f"{where}.name: controller {comp.name!r} drives the {' and '.join(stages)} stage only"
        ]
    return []


def _capability_problems(recipe: Recipe, named: dict) -> list[str]:
    """A slot whose part lacks a capability that the episode kind, or another part the
    recipe names, needs of it (meta `needs` and `provides`)."""
    kind = recipe.kind.name
    needers = [(f"episode kind {kind!r}", parts.EPISODE_KINDS.get(kind).meta.get("needs", {}))]
    for where, (comp, registry) in named.items():
        needs = registry.get(comp.name).meta.get("needs")
        if needs and where != "kind":
            needers.append((f"{where} {comp.name!r}", needs))
    out = []
    for who, needs in needers:
        for slot, caps in needs.items():
            registry = parts.slot(slot).registry
            fitting = [n for n in registry.names() if set(caps) <= registry.get(n).provides]
            if slot not in named:
                out.append(
                    f"{slot}: {who} needs a {registry.kind} that provides {', '.join(caps)} (e.g. {{name: {fitting[0] if fitting else '...'}}})"
                )
                continue
            comp = named[slot][0]
            has = registry.get(comp.name).provides
            missing = [c for c in caps if c not in has]
            if missing:
                out.append(
                    f"{slot}.name: {registry.kind} {comp.name!r} lacks {', '.join(missing)}, which {who} needs (it provides {', '.join(sorted(has)) or 'nothing'}; fitting: {', '.join(fitting) or 'none'})"
                )
    return out


def _part_checks(recipe: Recipe, named: dict) -> list[str]:
    """A part's own rules on the recipe it sits in (meta `checks`), such as a hand's stable
    time step."""
    out = []
    for comp, registry in named.values():
        check = registry.get(comp.name).meta.get("checks")
        if check:
            out += load_target(check)(comp.params, recipe)
    return out


def _reference_problems(recipe: Recipe) -> list[str]:
    """A `report.reference` that names no paper table, or one of another episode kind."""
    name, kind, tables = recipe.report.reference, recipe.kind.name, parts.PAPER_TABLES
    if name == "none":
        return []
    if name not in tables:
        return [f"report.reference: {tables.unknown_message(name, kind)}, none"]
    kinds = tables.get(name).meta["kinds"]
    if kind not in kinds:
        return [
            f"report.reference: paper table {name!r} reports episode kind {', '.join(kinds)}, not {kind!r} (for {kind}: {', '.join(tables.fitting(kind)) or 'none'})"
        ]
    return []


def resolve(
    recipe: Recipe,
    base_dir: Path,
    upstream: Loaded | None = None,
    source: Loaded | None = None,
    collect_from=None,
) -> dict[str, ObjectSpec]:
    problems: list[str] = []
    kind_known = recipe.kind.name in parts.EPISODE_KINDS
    kind = parts.EPISODE_KINDS.get(recipe.kind.name).load() if kind_known else None
    unused = kind.unused if kind is not None else ()
    named = {}
    for comp, registry, where in components(recipe):
        if where.split(".")[0] in unused or where in unused:
            # flagged by the kind where the recipe sets it; typed all the same where it can
            # be, since the settings' fingerprints hash the whole scene section
            if comp.name in registry:
                with contextlib.suppress(ValidationError):
                    type_component(comp, registry)
            continue
        named[where] = comp, registry
        problems += _component_problems(comp, registry, where, recipe.kind.name)
    if kind_known and not problems:
        problems += _capability_problems(recipe, named)

    problems += _reference_problems(recipe)
    problems += _model_problems(recipe, upstream) + _duplicate_controllers(recipe)
    if upstream is not None:  # compared once the parts' params are typed
        problems += _world_problems(recipe, upstream)
    library, lib_problems = _library(recipe.scene.objects_dir, base_dir)
    problems += lib_problems
    chosen: dict[str, ObjectSpec] = {}
    for i, name in enumerate(recipe.scene.objects):
        if name not in library:
            problems.append(_unknown_object(i, name, library))
        elif name in chosen:
            problems.append(f"scene.objects.{i}: {name!r} is listed twice")
        else:
            chosen[name] = library[name]
    problems += _board_problems(recipe, chosen) + _stage_object_problems(recipe)
    if source is not None and not problems:
        problems += _source_problems(recipe, chosen, source, kind, collect_from)
    if kind is not None and not problems:
        problems += kind.problems(recipe, chosen) + _part_checks(recipe, named)
    if problems:
        raise InvalidInput(problems)
    return chosen


def _library(
    objects_dir: Path | str | None, base_dir: Path
) -> tuple[dict[str, ObjectSpec], list[str]]:
    """The shipped objects plus those of `objects_dir` (relative to the recipe's folder)."""
    library = load_library(PACKAGE_OBJECTS)
    if objects_dir is None:
        return library, []
    user_dir = Path(objects_dir) if Path(objects_dir).is_absolute() else base_dir / objects_dir
    try:
        if not user_dir.is_dir():
            return library, [f"scene.objects_dir: {objects_dir} is not a folder"]
        library.update(load_library(user_dir))
    except OSError as exc:  # a name too long for the file system, a folder we may not list
        return library, [f"scene.objects_dir: cannot read {objects_dir} ({exc.strerror or exc})"]
    except ValueError as exc:  # a NUL byte in the path
        return library, [f"scene.objects_dir: not a usable path ({exc})"]
    return library, []


def _unknown_object(i: int, name: str, library: dict) -> str:
    return f"scene.objects.{i}: unknown object {name!r}; valid: {', '.join(sorted(library))}"


def _stage_object_problems(recipe: Recipe) -> list[str]:
    """eval.objects and collect.objects: subsets of scene.objects."""
    problems = []
    for stage in ("collect", "eval"):
        seen = set()
        for i, name in enumerate(getattr(recipe, stage).objects or []):
            if name not in recipe.scene.objects:
                problems.append(f"{stage}.objects.{i}: {name!r} is not among scene.objects")
            elif name in seen:
                problems.append(f"{stage}.objects.{i}: {name!r} is listed twice")
            seen.add(name)
    collected = recipe.collect_objects()
    for i, name in enumerate(recipe.collect.test_objects):
        if name not in collected:
            problems.append(
                f"collect.test_objects.{i}: {name!r} is not among the collected objects"
            )
    if recipe.collect.test_objects and not (
        recipe.collect.test_object_episodes or recipe.collect.test_episodes_per_object
    ):
        problems.append(
            "collect.test_objects: set collect.test_object_episodes (or test_episodes_per_object), the held-out episodes they get"
        )
    return problems


def _duplicate_controllers(recipe: Recipe) -> list[str]:
    """Tables and `show` tell controllers apart by name (their label where given)."""
    problems = []
    for field, comps in (
        ("eval.baselines", recipe.eval.baselines),
        ("train.models", recipe.train.models),
    ):
        seen = {recipe.controller.key} if field == "eval.baselines" else set()
        for i, comp in enumerate(comps):
            if comp.key in seen:
                what = (
                    "is already evaluated; each controller once"
                    if field == "eval.baselines"
                    else "is trained twice"
                )
                problems.append(
                    f"{field}.{i}.name: {comp.key!r} {what} (tables and model files tell them apart by name; give one a label)"
                )
            seen.add(comp.key)
    return problems


def _model_problems(recipe: Recipe, upstream: Loaded | None = None) -> list[str]:
    """Controllers that need a trained model need it among train.models, or the models of
    train.from_recipe (and not while collecting)."""
    models = upstream.recipe.train.models if upstream else recipe.train.models
    trained = {m.key for m in models}
    problems = []
    for comp, _, where in components(recipe):
        needs = getattr(comp.params, "required_models", lambda: [])()
        if not needs:
            continue
        if where == "collect.policy":
            problems.append(
                f"{where}.params: needs model(s) {', '.join(needs)}, which are trained after collect"
            )
        if where.startswith("train.models."):  # a model built on others: listed after them
            before = [m.key for m in recipe.train.models[: int(where.split(".")[2])]]
            for name in needs:
                if name not in before:
                    problems.append(
                        f"{where}.params: needs model {name!r} listed before it in train.models"
                    )
            continue
        for name in needs:
            if name not in trained and upstream:
                problems.append(
                    f"{where}.params: needs model {name!r}, which {upstream.path} (train.from_recipe) does not train"
                )
            elif name not in trained:
                problems.append(
                    f"{where}.params: needs model {name!r}; add {{name: {name}}} to train.models"
                )
    return problems


# what the models of train.from_recipe were trained in: a recipe that evaluates them keeps these
MODEL_WORLD = (
    "kind",
    "scene.robot",
    "scene.hand",
    "scene.ft_sensor",
    "scene.curve_segments",
    "physics",
    "glance",
)


def _upstream(recipe: Recipe, path: Path, chain: tuple[Path, ...]) -> Loaded | None:
    """The recipe named by train.from_recipe, loaded (its problems prefixed with the key)."""
    if recipe.train.from_recipe is None:
        return None
    return _linked(
        recipe, path, chain, "train.from_recipe", recipe.train.from_recipe, None, "models"
    )


def _source(recipe: Recipe, path: Path, chain: tuple[Path, ...]) -> Loaded | None:
    """The recipe (or its variant) named by collect.from_recipe, loaded; this recipe's collect
    section becomes its."""
    c = recipe.collect
    if c.from_recipe is None:
        return None
    src = _linked(recipe, path, chain, "collect.from_recipe", c.from_recipe, c.from_variant, "data")
    if src.recipe.train.from_recipe is not None:
        raise InvalidInput(
            [f"collect.from_recipe: {c.from_recipe} collects nothing (its train.from_recipe does)"]
        )
    recipe.collect = src.recipe.collect.model_copy()
    return src


def _linked(
    recipe: Recipe,
    path: Path,
    chain: tuple[Path, ...],
    key: str,
    given: Path,
    variant: str | None,
    what: str,
) -> Loaded:
    """Another recipe a stage of this one takes its output from, loaded (one variant of it
    where `variant` names one); its problems are prefixed with `key`."""
    up_path = given if given.is_absolute() else path.parent / given
    where = f"{key}: {given}"
    if not up_path.is_file():
        raise InvalidInput([f"{where}: no such recipe file"])
    if up_path.resolve() in chain:
        raise InvalidInput([f"{where}: takes its {what} from this recipe again (a loop)"])
    chained = (*chain, up_path.resolve())
    try:
        up = load_recipe(up_path, _chain=chained)
        names = list(up.recipe.variants)
        if variant is not None and variant not in names:
            raise InvalidInput(
                [f"has no variant {variant!r} ({', '.join(names) or 'it has none'})"]
            )
        if variant is not None:
            up = dict(_variants(up_path, (), up, only=variant, chain=chained))[variant]
    except InvalidInput as exc:
        raise InvalidInput([f"{where}: {p}" for p in exc.problems]) from None
    problems = []
    if variant is None and up.recipe.variants:
        hint = (
            "; name one with collect.from_variant"
            if key.startswith("collect")
            else "; name a recipe of one setting"
        )
        problems.append(f"{where}: has variants ({', '.join(up.recipe.variants)}){hint}")
    if up.recipe.name == recipe.name:
        problems.append(f"{where}: has this recipe's name; its run folder would be this one")
    if problems:
        raise InvalidInput(problems)
    return up


def _world_problems(recipe: Recipe, up: Loaded) -> list[str]:
    """A recipe evaluating train.from_recipe's models keeps the world they were trained in."""
    mine, theirs = recipe.model_dump(mode="json"), up.recipe.model_dump(mode="json")
    problems = []
    if "collect" in recipe.model_fields_set:
        problems.append(
            "collect: the data and models come from train.from_recipe; remove this section"
        )
    for dotted in MODEL_WORLD:
        if section(mine, dotted) != section(theirs, dotted):
            problems.append(
                f"{dotted}: differs from that of {recipe.train.from_recipe} (train.from_recipe), whose models would see other inputs"
            )
    return problems


def standalone(path: str | Path) -> list[str]:
    """Overrides that make a recipe whose data comes from collect.from_recipe a world of its
    own, for a bench or probe that changes its hand or physics (the loader refuses that world
    beside the shared data): its own collect section (the defaults, to be set), and its
    evaluated objects alone. [] for a recipe that collects its own data."""
    loaded = load_recipe(path)
    if loaded.collect_from is None:
        return []
    objects = loaded.recipe.eval.objects or loaded.recipe.scene.objects
    return ["collect={}", f"scene.objects=[{', '.join(objects)}]", "eval.objects=null"]


def _source_problems(recipe: Recipe, objects: dict, source: Loaded, kind, own) -> list[str]:
    """A recipe training on collect.from_recipe's data lives in the world it was collected in:
    the sections its episodes read, all but the seed, and the objects' specs (`own`: its
    collect section as written)."""
    mine, theirs = recipe.model_dump(mode="json"), source.recipe.model_dump(mode="json")
    where = f"{own.from_recipe}" + (f"'s variant {own.from_variant}" if own.from_variant else "")
    for dump in (mine, theirs):  # a folder's path, relative to its recipe: the specs count
        dump["scene"].pop("objects_dir", None)
    problems = [
        f"{dotted}: differs from that of {where} (collect.from_recipe), whose data it would train on"
        for dotted in ("kind", "scene", "physics", *(kind.sections if kind is not None else ()))
        if section(mine, dotted) != section(theirs, dotted)
    ]
    for i, name in enumerate(objects):
        if objects[name] != source.objects.get(name):
            problems.append(
                f"scene.objects.{i}: {name!r} is another object than in {where} (collect.from_recipe)"
            )
    return problems


RIM_MM = 5.0


def _board_problems(recipe: Recipe, objects: dict[str, ObjectSpec]) -> list[str]:
    hole = recipe.scene.hole
    problems = []
    for name, spec in objects.items():
        if hole.construction == "box_ring" and spec.shape.type != "cylinder":
            problems.append(
                f"scene.hole.construction: box_ring holds round holes only; {name!r} is a {spec.shape.type}"
            )
        clearance = hole.clearance_for(spec)
        b = geometry.grow(geometry.outline(spec.shape), clearance * 5e-4).bounds
        need = 2 * (max(abs(v) for v in b) * 1e3 + RIM_MM)
        if hole.board_size_mm < need:
            problems.append(
                f"scene.hole.board_size_mm: {hole.board_size_mm:g} is too small for the hole of {name!r} (needs >= {need:.0f} with a {RIM_MM:g} mm rim)"
            )
    return problems


RESERVED_VARIANTS = {"data", "models", "tables", "figures"}  # folders of the run itself


def load_variants(
    path: str | Path, overrides: list[str] | tuple[str, ...] = (), base: Loaded | None = None
) -> list[tuple[str | None, Loaded]]:
    """The recipe's variants, each loaded with its overrides applied after the file's and
    before the command line's, in the recipe's order; [(None, the recipe)] without variants.
    A variant's problems are named `variants.<name>: dotted.key: message`. `base`: the recipe
    already loaded with `overrides`, where the caller has it."""
    return _variants(path, overrides, base)


def load_variant(
    path: str | Path, name: str | None, overrides: list[str] | tuple[str, ...] = ()
) -> Loaded:
    """One variant of a recipe (None: the recipe itself, which must then have none, or its
    first variant where it has some)."""
    base = load_recipe(path, overrides)
    names = list(base.recipe.variants)
    if not names:
        return base
    if name is None:
        name = names[0]
    if name not in names:
        raise InvalidInput([f"variants: {path} has no variant {name!r} ({', '.join(names)})"])
    return dict(_variants(path, overrides, base, only=name))[name]


def _variants(path, overrides, base, only: str | None = None, chain: tuple[Path, ...] = ()):
    base = base or load_recipe(path, overrides)
    names = list(base.recipe.variants)
    problems = []
    for name in names:
        if not re.fullmatch(LABEL, name) or name in RESERVED_VARIANTS:
            problems.append(f"variants.{name}: not a usable folder name (letters, digits, _ . -; not {', '.join(sorted(RESERVED_VARIANTS))})")  # fmt: skip
    if problems:
        raise InvalidInput(problems)
    out: list[tuple[str | None, Loaded]] = []
    for name in names:
        if only is not None and name != only:
            continue
        sets = [f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"
                for k, v in base.recipe.variants[name].items()]  # fmt: skip
        # a variant's settings come before the command line's; a replicate's after them (its
        # seed is the replicate's whatever --set gave the recipe's, which it is counted from)
        order = [*overrides, *sets] if base.recipe.train.replicates > 1 else [*sets, *overrides]
        try:
            out.append((name, load_recipe(path, order, _variant=True, _chain=chain)))
        except InvalidInput as exc:
            problems += [f"variants.{name}: {p}" for p in exc.problems]
    if problems:
        raise InvalidInput(problems)
    return out or [(None, base)]


def load_recipe(
    path: str | Path,
    overrides: list[str] | tuple[str, ...] = (),
    _variant: bool = False,
    _chain: tuple[Path, ...] = (),
) -> Loaded:
    path = Path(path)
    data = load_yaml(path)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InvalidInput([f"{path}: expected a mapping of recipe sections"])
    parsed = [(text, *parse_override(text)) for text in overrides]
    for _, keys, value in parsed:
        apply_override(data, keys, value)
    try:
        recipe = Recipe.model_validate(data)
    except ValidationError as err:
        # `--set name=2024-01-01` or `description=yes`: YAML reads a date or a bool, the field
        # wants text, so give string fields the text as typed and validate again
        wants_text = {
            tuple(str(p) for p in e["loc"]) for e in err.errors() if e["type"] == "string_type"
        }
        retried = False
        for text, keys, value in parsed:
            if tuple(keys) in wants_text and not isinstance(value, str):
                apply_override(data, keys, text.partition("=")[2])
                retried = True
        try:
            if not retried:
                raise err
            recipe = Recipe.model_validate(data)
        except ValidationError as err2:
            lines = format_validation_error(err2)
            raise InvalidInput(lines + _raw_name_problems(data, path.parent, lines)) from None
    if _variant:
        recipe.variants = {}  # a variant is one setting
    elif recipe.train.replicates > 1:
        recipe.variants = recipe.replicate_variants()
    chain = _chain or (path.resolve(),)
    upstream = _upstream(recipe, path, chain)
    collect_from = recipe.collect if recipe.collect.from_recipe is not None else None
    source = _source(recipe, path, chain)
    objects = resolve(recipe, path.parent, upstream, source, collect_from)
    return Loaded(recipe, objects, path, upstream, source, collect_from)


def _raw_name_problems(data: dict, base_dir: Path, already: list[str]) -> list[str]:
    """Unknown names in a recipe that failed its structural checks, so that one pass shows
    every problem: the names that can be read are checked against their registries."""

    def child(node, key):
        return node.get(key) if isinstance(node, dict) else None

    problems = []
    kind = child(child(data, "kind"), "name")
    kind = kind if isinstance(kind, str) else "glance_loop"
    for comp, reg, where in _named(data, child):
        name = comp.get("name") if isinstance(comp, dict) else None
        if not isinstance(name, str):
            continue
        if name not in reg:
            problems.append(f"{where}.name: {reg.unknown_message(name, kind)}")
        elif isinstance(comp.get("params", {}), dict):
            try:
                reg.get(name).params.model_validate(comp.get("params", {}))
            except ValidationError as err:
                problems += format_validation_error(err, prefix=f"{where}.params.")
    objects = child(child(data, "scene"), "objects")
    if isinstance(objects, list):
        extra = child(child(data, "scene"), "objects_dir")
        try:
            library, _ = _library(extra if isinstance(extra, str) else None, base_dir)
        except InvalidInput as exc:  # a broken object file in objects_dir
            library, _ = _library(None, base_dir)
            problems += exc.problems
        problems += [
            _unknown_object(i, n, library)
            for i, n in enumerate(objects)
            if isinstance(n, str) and n not in library
        ]
    reported = {line.split(":")[0] for line in already}
    return [p for p in problems if p.split(":")[0] not in reported]


def section(dump: dict, dotted: str):
    """The part of a dumped recipe at a dotted path (`scene.hand`)."""
    node = dump
    for key in dotted.split("."):
        node = node[key]
    return node


# settings that name a path relative to the recipe's folder
RELATIVE_PATHS = (("train", "from_recipe"), ("collect", "from_recipe"), ("scene", "objects_dir"))


def resolved_yaml(
    recipe: Recipe, source: Path | None = None, dest: Path | None = None, collect_from=None
) -> str:
    """The recipe with every default filled in, written so that it loads again from the folder
    `dest` as the recipe in the folder `source` did: the sections its episode kind does not
    read are left out, and `collect` where train.from_recipe collects (the loader refuses
    them), `collect` is its reference alone where collect.from_recipe collects
    (`collect_from`, the section as written), and paths relative to `source` are rewritten
    relative to `dest`."""
    unread: dict = {"collect": True} if recipe.train.from_recipe else {}
    for section in parts.EPISODE_KINDS.get(recipe.kind.name).load().unused:
        *above, key = section.split(".")
        node = unread
        for k in above:
            node = node.setdefault(k, {})
        node[key] = True
    dump = recipe.model_dump(mode="json", exclude=unread)
    if collect_from is not None and "collect" in dump:  # the reference alone
        dump["collect"] = collect_from.model_dump(
            mode="json", include={"from_recipe", "from_variant"}
        )
    if source is not None and dest is not None:
        for part, key in RELATIVE_PATHS:
            value = dump.get(part, {}).get(key)
            if value is not None and not Path(value).is_absolute():
                dump[part][key] = os.path.relpath(Path(source, value).resolve(), dest.resolve())
    return yaml.safe_dump(dump, sort_keys=False)
