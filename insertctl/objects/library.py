"""Object registry: the YAML files of an objects folder, validated, by name."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from insertctl.errors import InvalidInput
from insertctl.objects.spec import ObjectSpec

PACKAGE_OBJECTS = Path(__file__).resolve().parents[2] / "objects"


SHAPE_TAGS = {"cylinder", "box", "prism", "ellipse", "star", "flower", "polygon", "tube"}


def _loc_parts(loc: tuple) -> list[str]:
    """Dotted path as the user writes it: without validator names and the shape union's tag."""
    out: list[str] = []
    for part in loc:
        if isinstance(part, str) and part.startswith("function-"):
            continue
        if out and out[-1] == "shape" and part in SHAPE_TAGS:
            continue
        out.append(str(part))
    return out


def format_validation_error(err: ValidationError, prefix: str = "") -> list[str]:
    lines = []
    for e in err.errors():
        loc = ".".join(_loc_parts(e["loc"]))
        msg = e["msg"].removeprefix("Value error, ")
        lines.append(f"{prefix}{loc}: {msg}" if loc else f"{prefix}{msg}")
    return lines


def yaml_error_line(path: Path | str, err: yaml.YAMLError) -> str:
    mark = getattr(err, "problem_mark", None)
    problem = getattr(err, "problem", None) or str(err)
    if mark is None:
        return f"{path}: {problem}"
    return f"{path}:{mark.line + 1}:{mark.column + 1}: {problem}"


def load_yaml(path: Path) -> object:
    try:
        return yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise InvalidInput([yaml_error_line(path, err)]) from None
    except OSError as err:
        raise InvalidInput([f"{path}: cannot read ({err.strerror})"]) from None
    except UnicodeDecodeError:
        raise InvalidInput([f"{path}: not a UTF-8 text file"]) from None


def load_object(path: Path) -> ObjectSpec:
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise InvalidInput([f"{path}: expected a mapping of object fields"])
    try:
        spec = ObjectSpec.model_validate(data)
    except ValidationError as err:
        raise InvalidInput(format_validation_error(err, prefix=f"{path}: ")) from None
    if spec.name != path.stem:
        raise InvalidInput([f"{path}: name: {spec.name!r} must equal the file name {path.stem!r}"])
    return spec


def object_files(directory: Path) -> dict[str, Path]:
    return {p.stem: p for p in sorted(directory.glob("*.yaml"))}


def load_library(directory: Path = PACKAGE_OBJECTS) -> dict[str, ObjectSpec]:
    return {name: load_object(path) for name, path in object_files(directory).items()}
