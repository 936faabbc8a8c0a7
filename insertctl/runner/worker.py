"""Per-worker state: the scene is built once; each task resets it from its own seed.

`serve` is a local worker process; `serve_one` answers one task the same way for every
backend (this process, a worker process, a Ray actor)."""

from __future__ import annotations

import traceback
from dataclasses import dataclass

from insertctl import parts
from insertctl.episodes.kind import kind_of
from insertctl.episodes.task import EpisodeTask
from insertctl.objects.spec import ObjectSpec
from insertctl.recipe.loader import type_component, typed
from insertctl.recipe.schema import Component, Recipe


@dataclass(frozen=True)
class WorkerSpec:
    """Everything a worker needs, as plain data that pickles to any process or machine."""

    recipe_json: str
    objects_json: dict[str, str]
    controllers_json: list[str]  # Component per controller index, as JSON
    models: dict

    @classmethod
    def of(cls, loaded, controllers, models: dict) -> WorkerSpec:
        """From a loaded recipe (`insertctl.recipe.loader.Loaded`) and a stage's controllers."""
        recipe_json, objects_json = pack_recipe(loaded.recipe, loaded.objects)
        return cls(
            recipe_json=recipe_json,
            objects_json=objects_json,
            controllers_json=[c.model_dump_json() for c in controllers],
            models=models,
        )


def pack_recipe(recipe, objects: dict) -> tuple[str, dict[str, str]]:
    """A recipe and its object specs as JSON, for another process."""
    return recipe.model_dump_json(), {k: v.model_dump_json() for k, v in objects.items()}


def unpack_recipe(recipe_json: str, objects_json: dict[str, str]):
    """`pack_recipe`'s output read back: the typed recipe and the object specs."""

    recipe = typed(Recipe.model_validate_json(recipe_json))  # JSON has params as plain dicts
    return recipe, {k: ObjectSpec.model_validate_json(v) for k, v in objects_json.items()}


class Worker:
    """The recipe's episode kind builds its scene once; `run` plays one seeded episode."""

    def __init__(self, spec: WorkerSpec) -> None:
        recipe, objects = unpack_recipe(spec.recipe_json, spec.objects_json)
        controllers = []
        for text in spec.controllers_json:
            comp = Component.model_validate_json(text)
            type_component(comp, parts.CONTROLLERS)
            controllers.append(comp)
        self.episodes = kind_of(recipe).worker(recipe, objects, controllers, spec.models)

    def run(self, task: EpisodeTask) -> tuple[dict, list[dict]]:
        return self.episodes.run(task)

    def close(self) -> None:
        self.episodes.close()

    @classmethod
    def build(cls, spec: WorkerSpec) -> tuple[Worker | None, tuple[str, str] | None]:
        """(worker, None), or (None, (message, traceback)) when it cannot start: the slot then
        answers every task with the cause, so the stage reports it once."""
        try:
            return cls(spec), None
        except Exception as exc:
            return None, (f"{type(exc).__name__}: {exc}", traceback.format_exc())


def serve_one(
    worker: Worker | None, start_error: tuple[str, str] | None, task: EpisodeTask
) -> tuple[str, object]:
    """One task as a slot reports it (see insertctl.runner.backend)."""
    if worker is None:
        return "start_failed", start_error
    try:
        record, glances = worker.run(task)
    except Exception as exc:
        return "error", (f"{type(exc).__name__}: {exc}", traceback.format_exc())
    return "done", (task, record, glances)


def serve(conn, spec: WorkerSpec) -> None:
    """A worker process: build once, then run the tasks sent on `conn` until None or EOF."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the pool on Ctrl-C
    exit_with_parent()
    worker, start_error = Worker.build(spec)
    try:
        while True:
            try:
                task = conn.recv()
            except (EOFError, OSError):
                break
            if task is None:
                break
            conn.send(serve_one(worker, start_error, task))
    finally:
        if worker is not None:
            worker.close()


def exit_with_parent(parent: int | None = None) -> None:
    """A worker whose parent (`parent`, a pid, else the one it has now) was killed (SIGKILL
    leaves no chance to stop the pool) exits; also one whose parent died while it started."""
    import os
    import threading
    import time

    parent = os.getppid() if parent is None else parent

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="insertctl-parent-watch").start()
