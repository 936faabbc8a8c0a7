"""The recipe: the one source of settings for a run."""

from insertctl.recipe.loader import load_recipe
from insertctl.recipe.schema import Recipe

__all__ = ["Recipe", "load_recipe"]
