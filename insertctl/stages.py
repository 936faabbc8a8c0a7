"""Stage entry points: collect → train → eval → report. The only place that seeds and writes.

Each episode is written as soon as it finishes (`data/<stage>/shards/`, atomically); a stage's
merged parquet files are written last. `resume=True` keeps finished shards and runs the rest.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import pandas as pd

from insertctl.atomic import write_json, write_parquet, write_text
from insertctl.episodes.episode import EpisodeTask
from insertctl.errors import InvalidInput, RunFailure
from insertctl.recipe.loader import Loaded, resolved_yaml
from insertctl.rundir import RunDir
from insertctl.runner.backend import make_backend
from insertctl.runner.worker import WorkerSpec

STAGES = ("collect", "train", "eval", "report")


class Context:
    def __init__(self, loaded: Loaded, out: Path, workers: int, resume: bool, quiet: bool, command: str = "") -> None:
        self.loaded = loaded
        self.recipe = loaded.recipe
        self.run = RunDir(out, self.recipe.name, command)
        self.workers = workers
        self.resume = resume
        self.quiet = quiet
        resolved = resolved_yaml(self.recipe)
        previous = self.run.root / "recipe.resolved.yaml"
        if resume and previous.exists() and previous.read_text() != resolved:
            raise InvalidInput([f"--resume: {previous} was made by different settings; run without --resume to start over"])
        self.run.begin(resolved, self.recipe.seed)


# ---- episodes ------------------------------------------------------------------------------
def stage_tasks(ctx: Context, stage: str) -> tuple[list[EpisodeTask], list]:
    r = ctx.recipe
    if stage == "collect":
        controllers, per_object = [r.collect.policy], r.collect.episodes_per_object
    else:
        controllers, per_object = r.controllers(), r.eval.episodes_per_object
    tasks, eid = [], 0
    for ci in range(len(controllers)):
        for oi, name in enumerate(ctx.loaded.objects):
            for trial in range(per_object):
                tasks.append(EpisodeTask(stage, eid, name, oi, trial, ci))
                eid += 1
    return tasks, controllers


def run_episodes(ctx: Context, stage: str, models: dict) -> None:
    started = time.time()
    tasks, controllers = stage_tasks(ctx, stage)
    data = ctx.run.stage_dir(stage)
    shards = data / "shards"
    if not ctx.resume and data.exists():
        shutil.rmtree(data)
    shards.mkdir(parents=True, exist_ok=True)
    done = {p.name.split(".")[0] for p in shards.glob("*.episode.json")}
    todo = [t for t in tasks if t.key not in done]
    spec = WorkerSpec(
        recipe_json=ctx.recipe.model_dump_json(),
        objects_json={k: v.model_dump_json() for k, v in ctx.loaded.objects.items()},
        controllers_json=[c.model_dump_json() for c in controllers],
        models=models,
    )
    from insertctl.progress import progress_bar

    workers = max(1, min(ctx.workers, len(todo))) if todo else 1
    with progress_bar(f"{stage} ({workers} worker{'s' if workers > 1 else ''})", len(tasks), len(tasks) - len(todo), ctx.quiet) as advance:
        if todo:
            for task, record, glances in make_backend(workers).run(spec, todo):
                write_parquet(shards / f"{task.key}.glances.parquet", pd.DataFrame(glances, columns=_GLANCE_COLUMNS if not glances else None))
                write_json(shards / f"{task.key}.episode.json", record)
                advance()
    episodes = pd.DataFrame([json.loads((shards / f"{t.key}.episode.json").read_text()) for t in tasks])
    parts = [pd.read_parquet(shards / f"{t.key}.glances.parquet") for t in tasks]
    glances = pd.concat([p for p in parts if len(p)], ignore_index=True) if any(len(p) for p in parts) else pd.DataFrame(columns=_GLANCE_COLUMNS)
    write_parquet(data / "episodes.parquet", episodes.sort_values("episode_id", kind="stable"))
    write_parquet(data / "glances.parquet", glances.sort_values(["episode_id", "glance"], kind="stable"))
    ctx.run.record_stage(
        stage, started, workers=workers, episodes=len(tasks), resumed_from=len(tasks) - len(todo),
        invalid=int(episodes["invalid"].sum()) if len(episodes) else 0,
        sim_time_s=round(float(episodes["sim_time_s"].sum()), 3) if len(episodes) else 0.0,
    )


_GLANCE_COLUMNS = ["episode_id", "object_name", "glance", "err_x_mm", "err_y_mm", "err_yaw_deg", "contact", "inserted", "flange_yaw_rad", "f_x_n", "f_y_n", "obs", "obs_bins", "samples", "phases"]


def collect(ctx: Context) -> None:
    run_episodes(ctx, "collect", models={})


def load_models(ctx: Context) -> dict:
    models = {}
    for comp in ctx.recipe.train.models:
        path = ctx.run.models / f"{comp.name}.json"
        if not path.exists():
            raise RunFailure(f"{path}: model missing; run the train stage first")
        models[comp.name] = json.loads(path.read_text())
    return models


def train(ctx: Context) -> None:
    from insertctl import parts

    started = time.time()
    data = ctx.run.stage_dir("collect") / "glances.parquet"
    if ctx.recipe.train.models and not data.exists():
        raise RunFailure(f"{data}: no collected data; run the collect stage first")
    summary = {}
    for comp in ctx.recipe.train.models:
        fit = parts.MODELS.get(comp.name).load()
        try:
            model = fit(pd.read_parquet(data), comp.params)
        except ValueError as exc:
            raise RunFailure(str(exc)) from None
        write_json(ctx.run.models / f"{comp.name}.json", model)
        summary[comp.name] = model
    ctx.run.record_stage("train", started, models=summary)


def evaluate(ctx: Context) -> None:
    run_episodes(ctx, "eval", models=load_models(ctx))


def report(ctx: Context) -> pd.DataFrame:
    from insertctl.report.tables import insertion_table, to_markdown

    started = time.time()
    data = ctx.run.stage_dir("eval") / "episodes.parquet"
    if not data.exists():
        raise RunFailure(f"{data}: no evaluation episodes; run the eval stage first")
    episodes = pd.read_parquet(data)
    table = insertion_table(episodes, ctx.recipe.report.reference)
    tables = ctx.run.tables
    write_atomic_csv(tables / "insertion.csv", table)
    header = f"# {ctx.recipe.name}: insertion\n\n{ctx.recipe.description.strip()}\n\n" if ctx.recipe.description else ""
    write_text(tables / "insertion.md", header + to_markdown(table) + _legend(ctx))
    if ctx.recipe.report.figures:
        from insertctl.report.figures import success_figure

        success_figure(table, ctx.run.figures / "success.png")
    ctx.run.record_stage("report", started)
    return table


def write_atomic_csv(path: Path, table: pd.DataFrame) -> None:
    write_text(path, table.to_csv(index=False))


def _legend(ctx: Context) -> str:
    lines = [
        "",
        "success_%: over valid episodes; glances_success: mean glances of successful episodes; "
        "glances_all: over all valid episodes; invalid: NaN or exploding state.",
    ]
    if ctx.recipe.report.reference != "none":
        from insertctl.report.references import REFERENCES

        lines.append(f"paper_*: {REFERENCES[ctx.recipe.report.reference][0]} (real robot, compliant hand), for comparison only.")
    return "\n".join(lines) + "\n"


def run_stage(ctx: Context, stage: str):
    return {"collect": collect, "train": train, "eval": evaluate, "report": report}[stage](ctx)
