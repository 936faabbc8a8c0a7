"""Episode kinds: what one episode of a recipe is.

A kind is a registered part (`insertctl.parts.EPISODE_KINDS`), picked by the recipe's `kind`
section like a controller. It owns its loop and its data: the recipe sections its episodes
read, the columns of the rows each episode writes (glances, time samples), how a worker builds
its scene once and runs one seeded episode, and its report where no paper table is named
(`insertctl.report.paper`). Stages, runner, resume,
fingerprints and tables are one mechanism for every kind.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

from insertctl import parts
from insertctl.recipe.loader import type_component

if TYPE_CHECKING:
    from insertctl.episodes.task import EpisodeTask


class KindWorker(Protocol):
    """Built once per worker; runs episodes one at a time."""

    def run(self, task: EpisodeTask) -> tuple[dict, list[dict]]:
        """(episode record, its rows). The record has at least `episode_id`, `controller`,
        `object_name`, `invalid` and `sim_time_s`."""

    def close(self) -> None: ...


class EpisodeKind:
    name = ""
    # recipe sections, beside seed, scene, physics and kind, that the episodes read
    sections: tuple[str, ...] = ()
    # sections (top-level, or a slot such as "scene.hand") that this kind does not read:
    # setting one in a recipe of this kind is an error rather than silently ignored
    unused: tuple[str, ...] = ()
    rows = "rows"  # the name of the per-episode rows table: data/<stage>/<rows>.parquet
    columns: list[str] = []
    row_order: tuple[str, ...] = ("episode_id",)
    shapes: tuple[str, ...] | None = None  # object shapes it can hold (None: any)
    worker_class: type | None = None  # built as worker_class(recipe, objects, controllers, models)
    # where the recipe names no paper table (`report.reference: none`): the report, as
    # "module:function(ctx, episodes, models)", and its main table's name; and how a recipe's
    # variants join where its paper table does not say ("module:function(parent, variants)";
    # empty: one table under another). Named by path: reports sit above the episode kinds.
    report_target = ""
    default_table = "insertion"
    join_target = ""
    blind_holes = False  # whether its scene reads scene.hole.depth_mm
    replayable = False  # whether `insertctl show` replays its episodes

    def stage_sections(self, stage: str) -> tuple[str, ...] | None:
        """The recipe sections (dotted paths, beside the stage's own) that a stage's episodes
        read, where they are fewer than the world and the kind's sections (None): a kind
        whose data collection ignores its insertion settings says so here, so that variants
        differing only in those share the collected data."""
        return None

    def columns_for(self, stage: str) -> list[str]:
        """The columns of a stage's rows (a kind whose eval rows differ from its collected
        ones overrides this)."""
        return self.columns

    def worker(self, recipe, objects: dict, controllers: list, models: dict) -> KindWorker:
        return self.worker_class(recipe, objects, controllers, models)

    def problems(self, recipe, objects: dict) -> list[str]:
        """What in a recipe does not fit this kind, as `dotted.path: message` lines."""
        out = []
        if recipe.scene.hole.depth_mm is not None and not self.blind_holes:
            out.append(f"scene.hole.depth_mm: not read by episode kind {self.name!r}; remove it")
        for section in self.unused:
            *above, key = section.split(".")
            node = recipe
            for k in above:
                node = getattr(node, k)
            if key in node.model_fields_set and (not above or _differs(node, key, section)):
                out.append(f"{section}: not read by episode kind {self.name!r}; remove it")
        if self.shapes is not None:
            for i, (name, spec) in enumerate(objects.items()):
                if spec.shape.type not in self.shapes:
                    out.append(
                        f"scene.objects.{i}: {name!r} is a {spec.shape.type}; episode kind {self.name!r} holds {', '.join(self.shapes)} pegs"
                    )
        return out


def _differs(node, key: str, section: str) -> bool:
    """Whether a recipe's slot holds other than its default (a resolved recipe writes every
    default out, the slots its kind does not read among them)."""
    value = getattr(node, key)
    default = type(node).model_fields[key].get_default(call_default_factory=True)
    if value is None or default is None:
        return value is not default
    registry = parts.slot(section).registry
    type_component(default, registry)
    type_component(value, registry)
    return value != default


def build_controllers(controllers: list, models: dict) -> list[tuple[str, object]]:
    """(table name, built controller) per recipe component, in the stage's order."""
    return [(c.key, parts.CONTROLLERS.get(c.name).load()(c.params, models)) for c in controllers]


def kind_of(recipe) -> EpisodeKind:
    return parts.EPISODE_KINDS.get(recipe.kind.name).load()
