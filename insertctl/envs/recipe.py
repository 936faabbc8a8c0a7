"""What every recipe-built environment does first: its recipe loaded and checked."""

from __future__ import annotations

from pathlib import Path

from insertctl.recipe.loader import Loaded, load_recipe, load_variant, typed

CHECKOUT = Path(__file__).resolve().parents[2]  # the repository, where the recipes are


def env_recipe(
    env_id: str, kind: str, recipe, default: str, variant: str | None, overrides,
    object_name: str | None, render_mode: str | None, missing_variant: str = "ignore",
) -> tuple[Loaded, object, list[str]]:  # fmt: skip
    """(the recipe loaded, typed, the episodes' objects) for an environment of `kind` from
    `recipe` (a path, a `Loaded`, or None: the checkout's `default`), its `variant` (a recipe
    without it: the recipe itself, or an error with `missing_variant="error"`) and
    `overrides`, each bad argument a ValueError naming it."""
    if render_mode not in (None, "rgb_array"):
        raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array'")
    if isinstance(recipe, Loaded):  # a recipe already loaded (`insertctl show`)
        loaded = recipe
    else:
        if recipe is None:
            recipe = CHECKOUT / default
            if not recipe.is_file():
                raise FileNotFoundError(
                    f"{env_id}'s default recipe is the repository's {default}, not found at "
                    f"{recipe} (an installed copy of the package carries no recipes): pass recipe=<path>"
                )
        if variant is not None and variant not in load_recipe(recipe).recipe.variants:
            if missing_variant == "error":
                raise ValueError(f"variant: {variant!r} is not among the recipe's variants")
            variant = None
        loaded = load_variant(recipe, variant, list(overrides))
    r = typed(loaded.recipe)
    if r.kind.name != kind:
        raise ValueError(f"recipe: kind.name is {r.kind.name!r}; this environment needs {kind!r}")
    if object_name is not None and object_name not in loaded.objects:
        raise ValueError(f"object_name: {object_name!r} is not among the recipe's scene.objects")
    objects = [object_name] if object_name else list(r.eval.objects or r.scene.objects)
    return loaded, r, objects


TRIALS = 1_000_000  # the eval trials `reset` draws among where its options name none


def trial_of(env, options: dict | None, known: set[str]) -> tuple[dict, str, int, int]:
    """`reset`'s options checked against `known`, and the episode's eval trial: (options, the
    object, its index in the recipe, the trial), each drawn from the env's generator where
    the options do not name it (the object first, then the trial)."""
    options = dict(options or {})
    unknown = set(options) - known
    if unknown:
        raise ValueError(f"options: unknown {', '.join(sorted(unknown))} (valid: {', '.join(sorted(known))})")  # fmt: skip
    rng = env.np_random
    name = options.get("object_name") or env.objects[int(rng.integers(len(env.objects)))]
    if name not in env.loaded.objects:
        raise ValueError(f"options.object_name: {name!r} is not among the recipe's scene.objects")  # fmt: skip
    trial = options.get("trial")
    trial = int(rng.integers(TRIALS)) if trial is None else int(trial)
    return options, name, list(env.recipe.scene.objects).index(name), trial
