"""Property-based fuzzing: mutated recipes (every field of a resolved recipe: other types,
ranges, NaN, inf, huge and tiny numbers, unicode, missing and extra keys, broken YAML) and
degenerate object files go through `validate` and a one-episode `run`. Every case exits 0, 1
or 2, never with a traceback, and leaves no half-written file.

The default suite runs 60 cases; the slow suite (`make test-slow`) runs 1,050 more."""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from insertctl.cli import app
from tests.conftest import ROOT, TINY

runner = CliRunner()
COUNT = {"recipes": 0, "objects": 0}
ONE_EPISODE = (
    "--set", "collect.episodes_per_object=1", "--set", "eval.episodes_per_object=1",
    "--set", "eval.baselines=[]", "--set", "episode.max_glances=1",
)  # fmt: skip
RUN_LIMIT_S = 3  # a valid recipe may ask for hours of simulated time: stop it there


def _base() -> dict:
    """Every field of the tiny recipe, defaults included (what recipe.resolved.yaml holds)."""
    from insertctl.recipe.loader import load_recipe, resolved_yaml

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "tiny.yaml"
        path.write_text(yaml.safe_dump(TINY))
        return yaml.safe_load(resolved_yaml(load_recipe(path).recipe))


BASE = _base()


def _paths(node, prefix=()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


PATHS = _paths(BASE)

NASTY = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1, 1e-300, 1e300, -1e300, math.nan, math.inf, -math.inf, -0.0, 10**30]),
    st.text(max_size=12),
    st.sampled_from(["", "ünïcödé", "名前", "🙂", "../..", "a" * 300, "nan", "1e999", "\x00"]),
    st.lists(st.integers(-3, 3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(-3, 3), max_size=2),
)


def _get(node, path):
    for key in path:
        node = node[key]
    return node


@st.composite
def recipes(draw) -> str:
    """A recipe's YAML text: the base with 1–3 mutations, or now and then broken YAML."""
    if draw(st.integers(0, 19)) == 0:
        return draw(st.sampled_from(["{", "a: [1, 2", "seed: *x", ":\n  - :", "\t- x"])) + draw(
            st.text(max_size=20)
        )
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        try:
            parent = _get(data, path[:-1])
            op = draw(st.sampled_from(["set", "set", "delete", "extra"]))
            if op == "set":
                parent[path[-1]] = draw(NASTY)
            elif op == "delete":
                del parent[path[-1]]
            elif isinstance(parent, dict):
                parent[draw(st.text(min_size=1, max_size=8))] = draw(NASTY)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or replaced this path
    return yaml.safe_dump(data, allow_unicode=True, sort_keys=False)


class _Overtime(BaseException):
    """Not an Exception: insertctl's handlers must not turn it into an exit code."""


def _alarm(signum, frame):
    raise _Overtime


def _check_folder(out: Path) -> None:
    """Nothing half-written: no temporary files, every JSON and parquet file reads back."""
    import pandas as pd

    assert not list(out.rglob(".tmp-*")), list(out.rglob(".tmp-*"))
    for path in out.rglob("*.json"):
        json.loads(path.read_text())
    for path in out.rglob("*.parquet"):
        pd.read_parquet(path)


def _invoke(args: list[str]) -> int | None:
    """The exit code, or None when a run outlasts RUN_LIMIT_S (huge but valid durations)."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, RUN_LIMIT_S)
    try:
        result = runner.invoke(app, args, catch_exceptions=True)
    except _Overtime:
        return None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    if isinstance(result.exception, _Overtime):
        return None
    assert "Traceback" not in result.output, result.output
    # an error insertctl did not foresee is a bug the fuzzing found, however politely it exits
    assert "failed with an unexpected" not in result.output, (args, result.output)
    assert isinstance(result.exception, SystemExit | None), (args, repr(result.exception))
    assert result.exit_code in (0, 1, 2), (args, result.exit_code, result.output)
    return result.exit_code


def _validate_and_run(folder: Path, recipe_text: str) -> None:
    recipe = folder / "r.yaml"
    recipe.write_text(recipe_text)
    code = _invoke(["validate", str(recipe)])
    assert code in (0, 2)
    if code == 0:
        out = folder / "out"
        _invoke(["run", str(recipe), "--out", str(out), "--quiet", "--workers", "1", *ONE_EPISODE])
        if out.exists():
            _check_folder(out)


def _recipes_case(text: str) -> None:
    COUNT["recipes"] += 1
    with tempfile.TemporaryDirectory() as d:
        _validate_and_run(Path(d), text)


# ---- objects -------------------------------------------------------------------------------
POINT = st.tuples(
    st.one_of(st.floats(-60, 60), st.sampled_from([0.0, 1e-9, 1e9, math.nan, math.inf])),
    st.one_of(st.floats(-60, 60), st.sampled_from([0.0, 1e-9, -1e9, math.nan])),
)
DEGENERATE = st.sampled_from(
    [
        [(0, 0), (10, 10), (10, 0), (0, 10)],  # self-intersecting bow tie
        [(0, 0), (10, 0), (20, 0)],  # collinear
        [(0, 0), (0, 0), (0, 0)],  # zero area
        [(0, 0), (10, 0), (10, 0), (10, 10), (0, 10)],  # duplicate vertex
        [(0, 0), (10, 0), (5, 1e-12)],  # sliver
        [(-1e6, -1e6), (1e6, -1e6), (0, 1e6)],  # huge
        [(0, 0), (1e-6, 0), (0, 1e-6)],  # tiny
    ]
)
SIZE = st.one_of(st.floats(1e-6, 500), st.sampled_from([1e-12, 1e9, math.inf, math.nan, 0.0, -5.0]))


@st.composite
def objects(draw) -> dict:
    kind = draw(st.sampled_from(["polygon", "polygon", "box", "cylinder", "star", "prism"]))
    if kind == "polygon":
        shape = {
            "type": "polygon",
            "vertices_mm": draw(st.one_of(DEGENERATE, st.lists(POINT, max_size=8))),
        }
    elif kind == "box":
        shape = {"type": "box", "width_mm": draw(SIZE), "depth_mm": draw(SIZE)}
    elif kind == "cylinder":
        shape = {"type": "cylinder", "diameter_mm": draw(SIZE)}
    elif kind == "star":
        shape = {
            "type": "star",
            "n_points": draw(st.integers(0, 20)),
            "outer_diameter_mm": draw(SIZE),
            "inner_diameter_mm": draw(SIZE),
        }
    else:
        shape = {
            "type": "prism",
            "n_sides": draw(st.integers(-1, 70)),
            "across_flats_mm": draw(SIZE),
        }
    spec = {
        "name": "fuzzed",
        "paper": "user",
        "shape": shape,
        "height_mm": draw(st.one_of(st.just(40.0), SIZE)),
        "mass_g": draw(st.one_of(st.just(50.0), SIZE)),
        "friction": draw(st.one_of(st.just(0.5), st.floats(allow_nan=True))),
        # larger than the object now and then
        "clearance_mm": draw(
            st.one_of(st.just(1.0), st.floats(1e-9, 1e4), st.sampled_from([math.nan, math.inf]))
        ),
    }
    if draw(st.booleans()):
        key = draw(st.sampled_from(sorted(spec)))
        if draw(st.booleans()):
            del spec[key]
        else:
            spec[key] = draw(NASTY)
    return spec


def _objects_case(spec: dict) -> None:
    COUNT["objects"] += 1
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        (folder / "objs").mkdir()
        (folder / "objs" / "fuzzed.yaml").write_text(yaml.safe_dump(spec, allow_unicode=True))
        data = copy.deepcopy(BASE)
        data["scene"]["objects"] = ["fuzzed"]
        data["scene"]["objects_dir"] = "objs"
        _validate_and_run(folder, yaml.safe_dump(data, sort_keys=False))


FEW = settings(
    max_examples=30, deadline=None, database=None, derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)  # fmt: skip
# fixed cases, so CI is repeatable; INSERTCTL_FUZZ_RANDOM=1 explores new ones
MANY = settings(FEW, max_examples=700, derandomize=not os.environ.get("INSERTCTL_FUZZ_RANDOM"))
MANY_OBJECTS = settings(MANY, max_examples=350)


@FEW
@given(recipes())
def test_mutated_recipes_exit_cleanly(text):
    _recipes_case(text)


@FEW
@given(objects())
def test_degenerate_objects_exit_cleanly(spec):
    _objects_case(spec)


@pytest.mark.slow
def test_over_a_thousand_fuzz_cases_exit_cleanly():
    before = sum(COUNT.values())
    MANY(given(recipes())(_recipes_case))()
    MANY_OBJECTS(given(objects())(_objects_case))()
    ran = sum(COUNT.values()) - before
    print(f"fuzz cases: {ran}")
    assert ran >= 1000, COUNT


def test_fuzz_base_recipe_covers_every_section():
    assert {
        "scene",
        "physics",
        "uncertainty",
        "episode",
        "glance",
        "controller",
        "collect",
        "train",
        "eval",
        "report",
    } <= set(BASE)
    assert len(PATHS) > 60
    assert (ROOT / "objects").is_dir()
