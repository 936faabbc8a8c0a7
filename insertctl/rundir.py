"""The run folder `<out>/<recipe name>/` and its manifest.

recipe.resolved.yaml, manifest.json, data/<stage>/ (parquet), models/, tables/, figures/.
"""

from __future__ import annotations

import json
import platform
import subprocess
import time
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

from insertctl.atomic import write_json, write_text

CODE_PATHS = ["insertctl", "recipes", "objects", "pyproject.toml"]
PACKAGES = [
    "insertctl",
    "pybullet",
    "numpy",
    "pandas",
    "pyarrow",
    "pydantic",
    "shapely",
    "scikit-learn",
    "torch",
    "typer",
]


def git_commit() -> dict:
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5
        )
        # only what makes the numbers counts: a run rewriting results/ or an edited README
        # leaves the code clean
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", *CODE_PATHS],  # untracked code counts too
            cwd=root,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    if head.returncode != 0:
        return {"commit": None, "dirty": None}
    return {"commit": head.stdout.strip(), "dirty": bool(dirty.stdout.strip())}


def versions() -> dict:
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


class RunDir:
    def __init__(self, out: Path, name: str, command: str = "") -> None:
        self.root = out / name
        self.command = command

    def stage_dir(self, stage: str) -> Path:
        return self.root / "data" / stage

    @property
    def models(self) -> Path:
        return self.root / "models"

    @property
    def tables(self) -> Path:
        return self.root / "tables"

    @property
    def figures(self) -> Path:
        return self.root / "figures"

    @property
    def manifest_path(self) -> Path:
        return self.root / "manifest.json"

    def manifest(self) -> dict:
        if self.manifest_path.exists():
            return json.loads(self.manifest_path.read_text())
        return {}

    def begin(self, resolved_yaml: str, seed: int, objects: dict) -> None:
        write_text(self.root / "recipe.resolved.yaml", resolved_yaml)
        import yaml

        write_text(self.root / "objects.resolved.yaml", yaml.safe_dump(objects, sort_keys=False))
        m = self.manifest()
        m.update({"seed": seed, "code": git_commit(), "versions": versions()})
        m.setdefault("stages", {})
        write_json(self.manifest_path, m)

    def record_stage(self, stage: str, started: float, **info) -> None:
        m = self.manifest()
        m.setdefault("stages", {})[stage] = {
            "command": self.command,
            "finished_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "wall_s": round(time.time() - started, 3),
            **info,
        }
        m["code"] = git_commit()
        write_json(self.manifest_path, m)


def read_models(models_dir: Path, names: list[str]) -> dict:
    """The fitted models by name; a missing one is a run failure naming the stage to run."""
    from insertctl.errors import RunFailure

    models = {}
    for name in names:
        path = models_dir / f"{name}.json"
        if not path.exists():
            raise RunFailure(f"{path}: model missing; run the train stage first")
        models[name] = json.loads(path.read_text())
    return models
