"""Stage entry points: collect → train → eval → report. The only place that seeds and writes.

Each episode is written as soon as it finishes (`data/<stage>/shards/`, atomically); a stage's
merged parquet files are written last. `resume=True` keeps finished shards and runs the rest.

Every stage output carries a fingerprint of the settings it was made with (the recipe sections
it depends on, the objects' specs, and the fingerprints of its inputs). A stage refuses inputs
made with other settings, and `--resume` refuses to mix settings in one dataset.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from insertctl import parts
from insertctl.atomic import write_json, write_parquet
from insertctl.episodes.kind import kind_of
from insertctl.episodes.task import EpisodeTask
from insertctl.errors import DamagedFile, InvalidInput, RunFailure
from insertctl.later import drop_later_defaults
from insertctl.progress import progress_bar
from insertctl.recipe.loader import Loaded, resolved_yaml, section
from insertctl.report import paper
from insertctl.report.paper import table_name
from insertctl.rundir import (
    COLLECT_REMEDY,
    RunDir,
    RunLock,
    git_commit,
    read_json,
    read_models,
    read_table,
    write_model,
)
from insertctl.runner.backend import Backend
from insertctl.runner.backends import make_backend
from insertctl.runner.fits import fit_all
from insertctl.runner.worker import WorkerSpec

STAGES = ("collect", "train", "eval", "report")
DESCRIPTIVE = {"notes", "role", "paper", "other_clearances_mm"}  # object fields with no effect
WORLD = ("seed", "kind", "scene", "physics")  # and the sections the episode kind reads
STAGE_SECTIONS = {"collect": ("collect",), "train": ("train",), "eval": ("controller", "eval")}


class Context:
    def __init__(
        self,
        loaded: Loaded,
        out: Path,
        workers: int,
        resume: bool,
        quiet: bool,
        command: str = "",
        backend: Backend | None = None,
        variant: str | None = None,
        siblings: tuple = (),
    ) -> None:
        self.loaded = loaded
        self.recipe = loaded.recipe
        self.variant = variant
        # a variant's run folder is <out>/<recipe>/<variant>/; `siblings` are the contexts of
        # the variants before it, whose collected data and models it may reuse
        self.run = RunDir(
            out / self.recipe.name if variant else out, variant or self.recipe.name, command
        )
        self.siblings = siblings
        self.workers = workers
        self.resume = resume
        self.quiet = quiet
        self.backend = backend or make_backend("local", workers)
        self.kind = kind_of(self.recipe)
        # train.from_recipe: the recipe whose collect and train stages give this one's models
        self.upstream = (
            Context(loaded.upstream, out, workers, resume, quiet, command, self.backend)
            if loaded.upstream is not None
            else None
        )
        # collect.from_recipe: the recipe (variant) whose collect stage gives this one's data
        self.source = (
            Context(
                loaded.source,
                out,
                workers,
                resume,
                quiet,
                command,
                self.backend,
                variant=loaded.collect_from.from_variant,
            )
            if loaded.source is not None
            else None
        )

    def lock(self):
        """The run lock of this context's recipe (a variant's is its recipe's)."""

        out = self.run.root.parent.parent if self.variant else self.run.root.parent
        return RunLock(out, self.recipe.name, self.run.command)

    def maker(self) -> Context:
        """The context whose collect and train stages made this recipe's data and models."""
        return self.upstream.maker() if self.upstream is not None else self

    def sections(self, stage: str) -> tuple[str, ...]:
        """The recipe sections (dotted paths) a stage's outputs depend on."""
        if stage == "train" and self.source is not None:
            # the data's fingerprint leaves out this recipe's seed and world, which models
            # that play episodes (and every model's seed) read
            return (*WORLD, *self.kind.sections, *STAGE_SECTIONS[stage])
        if stage == "train":
            return STAGE_SECTIONS[stage]
        narrowed = self.kind.stage_sections(stage)
        if narrowed is not None:
            return (*narrowed, *STAGE_SECTIONS[stage])
        return (*WORLD, *self.kind.sections, *STAGE_SECTIONS[stage])

    def rows_path(self, stage: str) -> Path:
        """The stage's merged per-episode rows (glances, time samples)."""
        return self.run.stage_dir(stage) / f"{self.kind.rows}.parquet"

    def episodes_path(self, stage: str) -> Path:
        """The stage's merged episode records, one row per episode."""
        return self.run.stage_dir(stage) / "episodes.parquet"

    def forget(self, stage: str) -> None:
        """The stage runs again: its record and those of the stages after it are dropped, so
        that `--resume` keeps none of them on the strength of an older run's record."""
        self.run.drop_stages(STAGES[STAGES.index(stage) :])

    def start(self) -> None:
        """Called by a stage once its inputs are checked: nothing is written before."""
        objects = {k: v.model_dump(mode="json") for k, v in self.loaded.objects.items()}
        resolved = resolved_yaml(
            self.recipe, self.loaded.path.parent, self.run.root, self.loaded.collect_from
        )
        self.run.begin(resolved, self.recipe.seed, objects)

    def settings(self, stage: str, *inputs: str) -> dict:
        """Hash per recipe section the stage depends on, per object (the fields that reach the
        simulation, not its notes), and of its inputs; collect.from_recipe's for its data."""
        if stage == "collect" and self.source is not None:
            return self.source.settings(stage, *inputs)
        dump = self.recipe.model_dump(mode="json")
        drop_later_defaults(self.recipe, dump)  # fields added later leave old runs' hashes
        parts = {k: section(dump, k) for k in self.sections(stage)}
        if stage != "train":
            parts |= {
                f"objects/{k}": v.model_dump(mode="json", exclude=DESCRIPTIVE)
                for k, v in self.loaded.objects.items()
            }
        parts["inputs"] = list(inputs)
        return {k: _hash(v) for k, v in parts.items()}

    def fingerprint(self, stage: str, *inputs: str) -> str:
        return _hash(self.settings(stage, *inputs))

    def train_settings(self) -> dict:
        """The settings the train stage's models carry: those of the recipe's own sections and
        of the collected data they are fitted on."""
        return self.settings("train", self.fingerprint("collect"))


def _hash(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()[:16]


def _stored_settings(path: Path, remedy: str) -> dict:
    """A settings.json ({"fingerprint", "parts"}); {} when there is none."""
    if not path.exists():
        return {}
    stored = read_json(path, remedy)
    if not isinstance(stored, dict) or not isinstance(stored.get("parts", {}), dict):
        raise DamagedFile(path, "not a settings record", remedy)
    return stored


def _stored_fingerprint(path: Path, remedy: str = "run the stage that made it again") -> str | None:
    return _stored_settings(path, remedy).get("fingerprint")


def _differing_keys(stored: dict, settings: dict) -> list[str]:
    """The parts (recipe sections, objects, inputs) whose hashes differ."""
    return sorted(k for k in set(stored) | set(settings) if stored.get(k) != settings.get(k))


def _differing(path: Path, settings: dict) -> str:
    """Which settings differ from those stored at `path` (a settings.json)."""
    stored = _stored_settings(path, "run the stage that made it again").get("parts", {})
    keys = _differing_keys(stored, settings)
    return ", ".join(k.replace("inputs", "the stage's inputs") for k in keys) or "unknown"


# ---- episodes ------------------------------------------------------------------------------
def stage_tasks(loaded: Loaded, stage: str) -> tuple[list[EpisodeTask], list]:
    """The stage's episodes in episode-id order (controller, object, trial), and its
    controllers."""
    r = loaded.recipe
    if stage == "collect":
        controllers, per_object = [r.collect.policy], r.collect.episodes_per_object
        objects = r.collect_objects()
        held_out = r.collect.test_episodes_per_object
    else:
        controllers, per_object = r.controllers(), r.eval.episodes_per_object
        objects = r.eval_objects()
        held_out = 0
    tasks, eid = [], 0
    for ci in range(len(controllers)):
        for oi, name in enumerate(loaded.objects):
            if name not in objects:
                continue
            first, last = 0, per_object + held_out
            if stage == "collect" and name in r.collect.test_objects:
                first = per_object
                last = per_object + (r.collect.test_object_episodes or held_out)
            for trial in range(first, last):
                tasks.append(EpisodeTask(stage, eid, name, oi, trial, ci))
                eid += 1
    return tasks, controllers


def _shard_paths(shards: Path, key: str, rows: str) -> tuple[Path, Path]:
    return shards / f"{key}.episode.json", shards / f"{key}.{rows}.parquet"


def _finished_shards(
    shards: Path, tasks: list[EpisodeTask], fingerprint: str, rows: str
) -> dict[str, dict | None]:
    """Keys of the episodes whose shards read back whole, each with its shard's `made` (how
    it was made: see `_made`). An episode's glances are written
    before its record, so a record marks a finished episode; a damaged pair (truncated, empty
    or garbage, as a crash or a full disk leaves it) is removed, to be run again. A shard made
    with other settings refuses the resume."""
    done, damaged = {}, []
    for task in tasks:
        record_path, glances_path = _shard_paths(shards, task.key, rows)
        if not record_path.exists():
            continue
        try:
            shard = read_json(record_path, "")
            pq.read_table(glances_path)
            ok = (
                isinstance(shard, dict)
                and shard.get("record", {}).get("episode_id") == task.episode_id
            )
        except (DamagedFile, OSError, ValueError, pa.ArrowException, AttributeError):
            ok = False
        if not ok:
            damaged.append(task.key)
            record_path.unlink()
            glances_path.unlink(missing_ok=True)
        elif shard.get("fingerprint") != fingerprint:
            raise InvalidInput(
                [
                    f"--resume: {record_path} was made with other settings; repeat the interrupted command's settings, or run without --resume to start over"
                ]
            )
        else:
            done[task.key] = shard.get("made")
    if damaged:
        shown = ", ".join(damaged[:5]) + (", …" if len(damaged) > 5 else "")
        print(
            f"--resume: {len(damaged)} damaged episode shard{'s' if len(damaged) > 1 else ''} in {shards} ({shown}) will be run again",
            file=sys.stderr,
        )
    return done


def _read_settings_for_resume(stored: Path, settings: dict, fingerprint: str) -> None:
    """--resume continues only the same settings; a damaged settings.json is rewritten (each
    shard carries its own fingerprint, checked by `_finished_shards`)."""
    try:
        previous = _stored_fingerprint(stored)
    except DamagedFile:
        print(f"--resume: {stored} was damaged; it is written again", file=sys.stderr)
        return
    if previous not in (None, fingerprint):
        raise InvalidInput(
            [
                f"--resume: {stored.parent} was made with other settings ({_differing(stored, settings)} differ); repeat the interrupted command's settings, or run without --resume to start over"
            ]
        )


def _kept(ctx: Context, stage: str, fingerprint: str, *outputs: Path) -> bool:
    """--resume keeps a stage that finished with the same settings: its manifest record is
    there (a stage that runs again drops it first, with the records of the stages after it:
    `RunDir.forget`) and its merged files read back whole. It is not run again, and its
    record (wall time, code) stays. A damaged merged file is rebuilt from the shards."""
    record = ctx.run.manifest().get("stages", {}).get(stage) or {}
    if not (ctx.resume and record.get("fingerprint") == fingerprint):
        return False
    try:
        for path in outputs:
            pq.read_table(path)
    except (OSError, pa.ArrowException):
        return False
    if not ctx.quiet:
        print(f"{stage}: finished with the same settings; kept (--resume)", file=sys.stderr)
    return True


def _episodes_kept(ctx: Context, stage: str, fingerprint: str) -> bool:
    """`_kept` for an episode stage, whose settings.json must also still say its settings."""
    try:
        stored = _stored_fingerprint(ctx.run.stage_dir(stage) / "settings.json")
    except DamagedFile:
        return False
    return stored == fingerprint and _kept(
        ctx, stage, fingerprint, ctx.episodes_path(stage), ctx.rows_path(stage)
    )


def _code_id(code: dict) -> str | None:
    commit = code.get("commit")
    return f"{commit} (uncommitted changes)" if commit and code.get("dirty") else commit


def _made(done: dict[str, dict | None]) -> dict:
    """What the shards of earlier invocations say about how they were made: the stage's wall
    time before this invocation (each earlier invocation's time up to its last finished
    episode), how many invocations there were, and the code that made the episodes (commit,
    and whether it had uncommitted changes). Shards written before they carried this are
    counted as untimed."""
    spans, codes, untimed = {}, set(), 0
    for made in done.values():
        if not isinstance(made, dict):
            untimed += 1
            continue
        inv = made.get("invocation")
        spans[inv] = max(spans.get(inv, 0.0), float(made.get("elapsed_s", 0.0)))
        codes.add(made.get("code"))
    return {"before_s": sum(spans.values()), "invocations": len(spans), "codes": codes,
            "untimed": untimed}  # fmt: skip


def run_episodes(ctx: Context, stage: str, models: dict, settings: dict) -> None:
    started = time.time()
    fingerprint = _hash(settings)
    tasks, controllers = stage_tasks(ctx.loaded, stage)
    data = ctx.run.stage_dir(stage)
    shards = data / "shards"
    stored = data / "settings.json"
    resuming = ctx.resume and shards.exists()
    if resuming:
        _read_settings_for_resume(stored, settings, fingerprint)
    kind = ctx.kind
    done = _finished_shards(shards, tasks, fingerprint, kind.rows) if resuming else {}
    ctx.start()
    ctx.forget(stage)
    if not ctx.resume and data.exists():
        shutil.rmtree(data)
    shards.mkdir(parents=True, exist_ok=True)
    write_json(stored, {"fingerprint": fingerprint, "parts": settings})
    todo = [t for t in tasks if t.key not in done]
    invocation = datetime.fromtimestamp(started, timezone.utc).isoformat(timespec="milliseconds")
    before = _made(done)
    code = _code_id(git_commit())
    spec = WorkerSpec.of(ctx.loaded, controllers, models)

    backend = ctx.backend.describe()
    workers = max(1, min(backend.get("workers", ctx.workers), len(todo)))
    label = f"{stage} ({backend['name']}, {workers} worker{'s' if workers > 1 else ''})"
    with progress_bar(label, len(tasks), len(tasks) - len(todo), ctx.quiet) as advance:
        for task, record, rows in ctx.backend.run(spec, todo) if todo else ():
            record_path, rows_path = _shard_paths(shards, task.key, kind.rows)
            write_parquet(rows_path, pd.DataFrame(rows, columns=kind.columns_for(stage)))
            made = {"invocation": invocation, "elapsed_s": round(time.time() - started, 3),
                    "code": code}  # fmt: skip
            write_json(record_path, {"fingerprint": fingerprint, "record": record, "made": made})
            advance()
    remedy = f"run `{stage} --resume` to run its episode again"
    paths = [_shard_paths(shards, t.key, kind.rows) for t in tasks]
    episodes = pd.DataFrame([read_json(p[0], remedy)["record"] for p in paths])
    parts = [p for p in (read_table(p[1], remedy) for p in paths) if len(p)]
    columns = kind.columns_for(stage)
    rows = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=columns)
    write_parquet(ctx.episodes_path(stage), episodes.sort_values("episode_id", kind="stable"))
    write_parquet(ctx.rows_path(stage), rows.sort_values(list(kind.row_order), kind="stable"))
    # wall_s counts every invocation that ran this stage's episodes, resumes included
    resumed = {"invocations": before["invocations"] + 1}
    if before["untimed"]:
        resumed["untimed_episodes"] = before["untimed"]
    if before["codes"] - {code}:
        resumed["episode_codes"] = sorted(str(c) for c in before["codes"] | {code})
    ctx.run.record_stage(
        stage,
        started - before["before_s"],
        **resumed,
        workers=workers,
        backend=backend,
        episodes=len(tasks),
        resumed_from=len(tasks) - len(todo),
        invalid=int(episodes["invalid"].sum()),
        sim_time_s=round(float(episodes["sim_time_s"].sum()), 3),
        fingerprint=fingerprint,
    )


def _require(path: Path, settings: dict, stage: str) -> None:
    """Inputs must exist and come from the current settings."""
    stored = path.parent / "settings.json"
    if not path.exists():
        raise RunFailure(f"{path}: missing; run the {stage} stage first")
    if _stored_fingerprint(stored, f"run the {stage} stage again") != _hash(settings):
        raise RunFailure(
            f"{path.parent}: made with other settings ({_differing(stored, settings)} differ); run the {stage} stage again"
        )


def _link_tree(src: Path, dst: Path) -> None:
    """dst becomes a copy of src made of hard links (a plain copy where links fail), whole or
    not at all."""
    import os

    tmp = dst.with_name(f".tmp-{dst.name}")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp, copy_function=_link_tree_file)
    shutil.rmtree(dst, ignore_errors=True)
    os.replace(tmp, dst)


def _reuse(ctx: Context, stage: str, fingerprint: str) -> bool:
    """An earlier variant of this run that finished `stage` with the same settings lends its
    output (hard links): variants that differ only in what a later stage reads collect and
    train once."""
    for sib in ctx.siblings:
        record = sib.run.manifest().get("stages", {}).get(stage)
        if not record or record.get("fingerprint") != fingerprint:
            continue
        message = f"{stage}: the same settings as variant {sib.variant!r}; its output is reused"
        _borrow(ctx, stage, sib, record, message, reused_from=sib.variant)
        return True
    return False


def _borrow(ctx: Context, stage: str, lender: Context, record: dict, message: str, **mark) -> None:
    """`lender`'s output of `stage` becomes this run's (hard links), recorded as the lender
    recorded it (its fingerprint, counts) plus `mark`."""
    started = time.time()
    ctx.start()
    if stage == "train":
        _link_models(lender.run.models, ctx.run.models, ctx.recipe.train.models)
    else:
        _link_tree(lender.run.stage_dir(stage), ctx.run.stage_dir(stage))
    info = {
        k: v for k, v in record.items() if k not in ("command", "finished_utc", "wall_s", "code")
    }
    ctx.forget(stage)
    ctx.run.record_stage(stage, started, **(info | mark))
    if not ctx.quiet:
        print(message, file=sys.stderr)


def _link_models(src: Path, dst: Path, models) -> None:
    """The named models' files (record and weights) of one run's models/ linked into another's."""
    dst.mkdir(parents=True, exist_ok=True)
    for comp in models:
        for suffix in (".json", ".npz"):
            if (path := src / f"{comp.key}{suffix}").exists():
                (dst / path.name).unlink(missing_ok=True)
                _link_tree_file(path, dst / path.name)


def _link_tree_file(src: Path, dst: Path) -> None:
    import os

    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _finished(ctx: Context, stage: str) -> bool:
    """Whether `stage` (collect or train) of this run finished with the current settings and
    its outputs are there."""
    maker = ctx.maker()
    if stage == "collect":
        record = ctx.run.manifest().get("stages", {}).get("collect") or {}
        done = record.get("fingerprint") == maker.fingerprint("collect")
        return done and maker.rows_path("collect").exists()
    expected = _hash(maker.train_settings())
    try:
        models = read_models(ctx.run.models, [m.key for m in maker.recipe.train.models])
    except (RunFailure, DamagedFile):
        return False
    return all(m.get("fingerprint") == expected for m in models.values())


def _from_upstream(ctx: Context, stage: str) -> None:
    """train.from_recipe: the named recipe's `stage` runs (under its own run lock) unless it
    finished with its current settings; its models are then linked into this run's models/."""
    started = time.time()
    up = ctx.upstream
    maker = ctx.maker()

    def take() -> None:
        ctx.start()
        if stage == "train":
            _link_models(up.run.models, ctx.run.models, maker.recipe.train.models)

    if not _run_first(ctx, up, stage, "train.from_recipe", take) and not ctx.quiet:
        print(
            f"{stage}: {up.run.root} finished it with the same settings (train.from_recipe); its output is used",
            file=sys.stderr,
        )
    if stage == "collect":
        fingerprint = maker.fingerprint("collect")
    else:
        fingerprint = _hash(maker.train_settings())
    ctx.forget(stage)
    ctx.run.record_stage(stage, started, from_recipe=str(up.run.root), fingerprint=fingerprint)


def _run_first(ctx: Context, other: Context, stage: str, key: str, take) -> bool:
    """`other`'s `stage` (the recipe named by `key`) runs unless it finished with its current
    settings, then `take()` links its output: both under `other`'s run lock, so that no run
    of that recipe rewrites the output between the check and the links (a run of it beside
    this one makes this one stop with the lock's message). Whether the stage ran."""
    with other.lock():
        ran = not _finished(other, stage)
        if ran:
            if not ctx.quiet:
                print(f"{stage}: {other.loaded.path} ({key}) first", file=sys.stderr)
            run_stage(other, stage)
        take()
    return ran


def _from_source(ctx: Context) -> None:
    """collect.from_recipe: the named recipe's (variant's) collect stage runs (under its own
    run lock) unless it finished with its current settings; its data is then linked into this
    run's data/collect/, where train reads it as its own."""
    src = ctx.source
    named = f"{src.run.root} (collect.from_recipe)"
    if _finished(ctx, "collect"):
        if not ctx.quiet:
            print(f"collect: the data of {named} is here; kept", file=sys.stderr)
        return

    def take() -> None:
        record = src.run.manifest().get("stages", {}).get("collect") or {}
        message = f"collect: the data of {named} is used"
        _borrow(ctx, "collect", src, record, message, from_recipe=str(src.run.root))

    _run_first(ctx, src, "collect", "collect.from_recipe", take)


def collect(ctx: Context) -> None:
    if ctx.upstream is not None:
        return _from_upstream(ctx, "collect")
    if ctx.source is not None:
        return _from_source(ctx)
    settings = ctx.settings("collect")
    # a finished collection is kept before a sibling's would be linked over it
    if _episodes_kept(ctx, "collect", _hash(settings)) or _reuse(ctx, "collect", _hash(settings)):
        return
    run_episodes(ctx, "collect", models={}, settings=settings)


def train(ctx: Context) -> None:
    if ctx.upstream is not None:
        return _from_upstream(ctx, "train")
    started = time.time()
    collected = ctx.settings("collect")
    data = ctx.rows_path("collect")
    if ctx.recipe.train.models:
        _require(data, collected, "collect")
    settings = ctx.train_settings()
    if ctx.recipe.train.models and _finished(ctx, "train") and _kept(ctx, "train", _hash(settings)):
        return
    if ctx.recipe.train.models and _reuse(ctx, "train", _hash(settings)):
        return
    ctx.forget("train")
    summary, arrays = {}, {}
    models = ctx.recipe.train.models
    entries = [parts.MODELS.get(comp.name) for comp in models]
    if any(e.meta.get("session") for e in entries):
        ctx.start()  # a model that plays episodes keeps checkpoints in the run folder
    alone = [i for i, e in enumerate(entries) if not e.meta.get("session")]
    offset = ctx.recipe.train.seed  # a replicate's (train.replicates)
    params = [_seeded(comp.params, offset) for comp in models]
    try:  # all are fitted before any is written
        jobs = [(models[i].key, models[i].name, params[i]) for i in alone]
        fits = fit_all(jobs, data, ctx.workers)
        fitted_alone = dict(zip(alone, fits, strict=True))
        for i, (comp, entry) in enumerate(zip(models, entries, strict=True)):
            if i in fitted_alone:
                model = fitted_alone[i]
            else:  # it plays episodes with the models listed before it
                fitted = {k: v | {"arrays": arrays[k]} for k, v in summary.items()}
                session = TrainSession(ctx, comp.key, fitted)
                model = entry.load()(read_table(data, COLLECT_REMEDY), params[i], session)
            summary[comp.key] = model | {"fingerprint": _hash(settings), "parts": settings}
            arrays[comp.key] = summary[comp.key].pop("arrays", None)
    except ValueError as exc:
        raise RunFailure(str(exc)) from None
    ctx.start()
    for name, model in summary.items():
        write_model(ctx.run.models, name, model, arrays[name])
    ctx.run.record_stage("train", started, models=summary, fingerprint=_hash(settings))


def _seeded(params, offset: int):
    """A model's params with train.seed added to its own seed (where it has one)."""
    if not offset or "seed" not in getattr(type(params), "model_fields", {}):
        return params
    return params.model_copy(update={"seed": params.seed + offset})


class TrainSession:
    """What a train-stage model that plays episodes (meta `session`) gets besides the data:
    the recipe and objects, the models fitted before it in `train.models`, a checkpoint path
    kept on `--resume` (removed otherwise), a progress callback per episode, and the cores
    it may use (`workers`, the run's)."""

    def __init__(self, ctx: Context, label: str, fitted: dict) -> None:
        self.ctx, self.label, self._fitted = ctx, label, fitted
        self.workers = max(1, int(getattr(ctx, "workers", 1) or 1))
        self.recipe, self.objects = ctx.recipe, ctx.loaded.objects
        self._started = time.time()
        self._recent: list[bool] = []  # successes of the last window, for `progress`
        self._played = 0

    def model(self, label: str) -> dict:
        if label not in self._fitted:
            raise ValueError(
                f"train.models: {self.label} needs the model {label!r} listed before it"
            )
        return self._fitted[label]

    def checkpoint(self, params) -> Path:
        path = self.ctx.run.models / "checkpoints" / f"{self.label}.pt"
        if path.exists() and not self.ctx.resume:
            path.unlink()
        return path

    def progress(self, row: dict, total: int, window: int = 10) -> None:
        """Every `window` episodes: the episode, success over the last window, the level,
        the time so far and the estimate of what is left."""
        self._recent = [*self._recent, bool(row["success"])][-window:]
        self._played += 1
        done = row["episode"] + 1
        if self.ctx.quiet or (done % window and done != total):
            return
        spent = time.time() - self._started
        eta = spent / self._played * (total - done)
        level = f", level {row['level']}" if row["level"] else ""
        print(
            f"train {self.label}: episode {done}/{total}, success "
            f"{100 * sum(self._recent) / len(self._recent):.0f} % over the last "
            f"{len(self._recent)}{level}, {spent:.0f} s, about {eta:.0f} s left",
            file=sys.stderr,
        )


def required_models(controllers) -> list[str]:
    """Models the given controllers need, in order, once each."""
    names = [n for c in controllers for n in getattr(c.params, "required_models", lambda: [])()]
    return list(dict.fromkeys(names))


def load_models(ctx: Context, controllers=None) -> dict:
    """The trained models the controllers need (default: the eval stage's), checked to come
    from the current settings."""
    needed = required_models(ctx.recipe.controllers() if controllers is None else controllers)
    maker = ctx.maker()  # train.from_recipe's run where the recipe names one
    expected = maker.train_settings()
    models = read_models(ctx.run.models, needed)
    for name, model in models.items():
        if model.get("fingerprint") != _hash(expected):
            differ = [k for k in _differing_keys(model.get("parts", {}), expected) if k != "inputs"]
            if model.get("parts", {}).get("inputs") != expected["inputs"]:
                # the model's input is the collected data: name what changed in its settings
                changed = _differing(
                    maker.run.stage_dir("collect") / "settings.json", maker.settings("collect")
                )
                differ.append("collected data" if changed == "unknown" else changed)
            raise RunFailure(
                f"{ctx.run.models / name}.json: trained with other settings ({', '.join(differ) or 'unknown'} differ); "
                "run the collect and train stages again"
            )
    return models


def _eval_settings(ctx: Context, models: dict) -> dict:
    return ctx.settings("eval", *(m["fingerprint"] for _, m in sorted(models.items())))


def evaluate(ctx: Context) -> None:
    models = load_models(ctx)
    settings = _eval_settings(ctx, models)
    if _episodes_kept(ctx, "eval", _hash(settings)):
        return
    run_episodes(ctx, "eval", models=models, settings=settings)


def report(ctx: Context) -> pd.DataFrame:
    started = time.time()
    data = ctx.episodes_path("eval")
    if not data.exists():
        raise RunFailure(f"{data}: missing; run the eval stage first")
    models = load_models(ctx)
    _require(data, _eval_settings(ctx, models), "eval")
    ctx.start()
    table = paper.report(ctx, read_table(data, "run `eval --resume` to rebuild it"), models)
    ctx.run.record_stage("report", started)
    return table


def run_stage(ctx: Context, stage: str):
    return {"collect": collect, "train": train, "eval": evaluate, "report": report}[stage](ctx)


def join_variants(base: Loaded, variants: list[Context], out: Path, command: str):
    """The report of a recipe with variants: the kind joins the variants' tables into the
    paper's layout under <out>/<recipe>/tables/; the recipe's own manifest lists them.
    Returns (table, path of its markdown)."""
    started = time.time()
    parent = Context(base, out, 1, False, True, command)
    parent.start()
    table = paper.join(parent, variants)
    parent.run.record_stage(
        "report", started, variants={c.variant: str(c.run.root.relative_to(out)) for c in variants}
    )
    return table, parent.run.tables / f"{table_name(base.recipe)}.md"
