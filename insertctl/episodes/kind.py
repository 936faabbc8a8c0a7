"""Episode kinds: what one episode of a recipe is.

A kind is a registered part (`insertctl.parts.EPISODE_KINDS`), picked by the recipe's `kind`
section like a controller. It owns its loop and its data: the recipe sections its episodes
read, the columns of the rows each episode writes (glances, time samples), how a worker builds
its scene once and runs one seeded episode, and its report. Stages, runner, resume,
fingerprints and tables are one mechanism for every kind.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    import pandas as pd

    from insertctl.episodes.episode import EpisodeTask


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
    # top-level sections with glance-loop meaning that this kind does not read: setting one
    # in a recipe of this kind is an error rather than silently ignored
    unused: tuple[str, ...] = ()
    rows = "rows"  # the name of the per-episode rows table: data/<stage>/<rows>.parquet
    columns: list[str] = []
    row_order: tuple[str, ...] = ("episode_id",)
    shapes: tuple[str, ...] | None = None  # object shapes it can hold (None: any)
    worker_class: type | None = None  # built as worker_class(recipe, objects, controllers, models)
    report_target = ""  # "module:function(ctx, episodes, models)", imported when reporting
    default_table = "insertion"  # the main table's name when the recipe names no reference
    named_by_reference = True  # else the main table is always `default_table`
    blind_holes = False  # whether its scene reads scene.hole.depth_mm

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

    def report(self, ctx, episodes: pd.DataFrame, models: dict) -> pd.DataFrame:
        """Tables and figures from the eval episodes (and the trained models the eval stage
        used, checked by the stage); the main table."""
        import importlib

        module, function = self.report_target.split(":")
        return getattr(importlib.import_module(module), function)(ctx, episodes, models)

    def join(self, parent, variants: list) -> pd.DataFrame:
        """The table of a recipe with variants (`parent`: its context, `variants`: theirs, in
        the recipe's order): by default the variants' main tables one under another, with a
        `variant` column first. A kind whose paper lays the settings out otherwise overrides
        this."""
        import pandas as pd

        from insertctl.atomic import write_text
        from insertctl.report.tables import to_markdown

        frames = []
        for ctx in variants:
            name = self.table_name(ctx.recipe)
            frame = pd.read_csv(ctx.run.tables / f"{name}.csv")
            frame.insert(0, "variant", ctx.variant)
            frames.append(frame)
        table = pd.concat(frames, ignore_index=True)
        name = self.table_name(parent.recipe)
        write_text(parent.run.tables / f"{name}.csv", table.to_csv(index=False))
        r = parent.recipe
        head = f"# {r.name}\n\n{r.description.strip()}\n\n" if r.description else f"# {r.name}\n\n"
        write_text(parent.run.tables / f"{name}.md", head + to_markdown(table))
        return table

    def table_name(self, recipe) -> str:
        """The report's main table: tables/<name>.{csv,md}: the paper table it mirrors."""
        ref = recipe.report.reference
        return ref if ref != "none" and self.named_by_reference else self.default_table

    def problems(self, recipe, objects: dict) -> list[str]:
        """What in a recipe does not fit this kind, as `dotted.path: message` lines."""
        out = []
        if recipe.scene.hole.depth_mm is not None and not self.blind_holes:
            out.append(f"scene.hole.depth_mm: not read by episode kind {self.name!r}; remove it")
        for section in self.unused:
            if section in recipe.model_fields_set:
                out.append(f"{section}: not read by episode kind {self.name!r}; remove it")
        if self.shapes is not None:
            for i, (name, spec) in enumerate(objects.items()):
                if spec.shape.type not in self.shapes:
                    out.append(
                        f"scene.objects.{i}: {name!r} is a {spec.shape.type}; episode kind {self.name!r} holds {', '.join(self.shapes)} pegs"
                    )
        return out


def build_controllers(controllers: list, models: dict) -> list[tuple[str, object]]:
    """(table name, built controller) per recipe component, in the stage's order."""
    from insertctl import parts

    return [(c.key, parts.CONTROLLERS.get(c.name).load()(c.params, models)) for c in controllers]


def kind_of(recipe) -> EpisodeKind:
    from insertctl import parts

    return parts.EPISODE_KINDS.get(recipe.kind.name).load()
