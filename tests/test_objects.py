"""Every shipped object builds; its hole admits it centred, stops it off by clearance + 2 mm,
and the free sideways travel inside equals the nominal clearance (the clearance felt)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from insertctl.objects import geometry
from insertctl.objects.library import load_library
from insertctl.recipe.loader import resolve
from insertctl.recipe.schema import Recipe
from insertctl.scene import probe
from insertctl.scene.scene import InsertionScene

LIBRARY = load_library()
CASES = [
    (name, c)
    for name, spec in LIBRARY.items()
    for c in [spec.sim_clearance_mm, *spec.other_clearances_mm]
]
# The convex-piece board cannot hold these (README, "How the simulation is built"): the flower
# jams at 0.5 mm between mesh pieces, the wire roll feels 0.285 mm for 0.25 mm.
CONVEX_PIECES_LIMITS = {"flower_prism", "wire_roll"}
BOARD_CASES = [("trimesh", n, c) for n, c in CASES] + [
    ("convex_pieces", n, c) for n, c in CASES if n not in CONVEX_PIECES_LIMITS
]


def scene_for(name: str, clearance_mm: float, construction: str = "trimesh") -> InsertionScene:
    recipe = Recipe.model_validate(
        {
            "name": "probe",
            "scene": {
                "objects": [name],
                "hole": {"clearance_mm": clearance_mm, "construction": construction},
            },
            "controller": {"name": "random"},
        }
    )
    return InsertionScene(recipe, resolve(recipe, Path(".")))


def test_papers_objects_are_shipped():
    compliant = {
        "cylinder",
        "cuboid",
        "square_prism",
        "hex_prism",
        "elliptical_cylinder",
        "gum_box",
        "wire_roll",
        "hollow_box",
        "star_prism",
        "flower_prism",
    }
    assert compliant | {
        "tactile_peg_s",
        "tactile_peg_m",
        "tactile_peg_l",
        "steel_peg",
        "wooden_peg",
    } <= set(LIBRARY)
    # compliant-hand Table IV clearances
    table_iv = {
        "gum_box": 1.0,
        "wire_roll": 0.25,
        "hollow_box": 1.5,
        "star_prism": 2.5,
        "flower_prism": 0.5,
    }
    assert {k: LIBRARY[k].clearance_mm for k in table_iv} == table_iv
    assert {
        LIBRARY[k].clearance_mm
        for k in ("cylinder", "cuboid", "square_prism", "hex_prism", "elliptical_cylinder")
    } == {1.5}
    # tactile pegs: 17 / 22 / 27 mm, head 8 mm wider, holes 0.5 / 1 / 2 mm
    for k, side in (("s", 17), ("m", 22), ("l", 27)):
        peg = LIBRARY[f"tactile_peg_{k}"]
        assert (peg.shape.width_mm, peg.shape.depth_mm, peg.head.wider_by_mm) == (side, side, 8)
        assert sorted([peg.clearance_mm, *peg.other_clearances_mm]) == [0.5, 1.0, 2.0]
    # collaborative pairs: hole minus peg, and different friction
    assert LIBRARY["steel_peg"].shape.diameter_mm == 15.94 and LIBRARY[
        "steel_peg"
    ].clearance_mm == pytest.approx(15.98 - 15.94)
    assert LIBRARY["wooden_peg"].shape.diameter_mm == 16.5 and LIBRARY[
        "wooden_peg"
    ].clearance_mm == pytest.approx(18 - 16.5)
    assert LIBRARY["wooden_peg"].friction > LIBRARY["steel_peg"].friction


@pytest.mark.parametrize(
    "construction,name,clearance_mm", BOARD_CASES, ids=[f"{b}-{n}-{c}" for b, n, c in BOARD_CASES]
)
def test_hole_admits_stops_and_clearance_is_felt(construction, name, clearance_mm):
    with scene_for(name, clearance_mm, construction) as scene:
        assert probe.press_at(scene, name, 0.0) < -0.010, "centred object must go in"
        off = (clearance_mm + 2.0) * 1e-3
        assert probe.press_at(scene, name, off) > -0.001, (
            "object off by clearance + 2 mm must stay on the surface"
        )
        travel_mm = probe.sideways_travel(scene, name) * 1e3
    tolerance = max(0.1 * clearance_mm, 0.03)
    assert abs(travel_mm - clearance_mm) <= tolerance, (
        f"felt {travel_mm:.3f} mm vs nominal {clearance_mm} mm"
    )


@pytest.mark.parametrize("name", sorted(LIBRARY))
def test_hole_outline_is_object_grown_by_half_clearance(name):
    spec = LIBRARY[name]
    scene = scene_for(name, spec.clearance_mm)
    try:
        hole = scene.holes[name].outline
        segments = (
            len(hole.exterior.coords) - 1
            if geometry.is_curved(spec.shape)
            else geometry.CURVE_SEGMENTS
        )
        obj = geometry.outline(spec.shape, segments)
        assert hole.contains(obj)
        # everywhere, the nearest wall is half the clearance away
        assert obj.exterior.distance(hole.exterior) == pytest.approx(
            spec.clearance_mm * 1e-3 / 2, rel=1e-6
        )
        assert hole.hausdorff_distance(obj) >= spec.clearance_mm * 1e-3 / 2 * (1 - 1e-6)
    finally:
        scene.close()


def test_convex_pieces_cover_nonconvex_outline_exactly():
    from insertctl.objects.spec import Star

    star = geometry.outline(
        Star(type="star", n_points=5, outer_diameter_mm=40, inner_diameter_mm=20)
    )
    pieces = geometry.convex_pieces(star)
    assert len(pieces) > 1
    assert all(geometry.is_convex(p) for p in pieces)
    assert sum(p.area for p in pieces) == pytest.approx(star.area, rel=1e-9)


def test_hole_segments_keep_corner_error_within_tolerance():
    for r, c in ((0.016, 0.0015), (0.008, 0.00004)):
        n = geometry.hole_segments(r, c)
        corner_extra = 2 * r * (1 / np.cos(np.pi / n) - 1)
        assert corner_extra <= geometry.HOLE_CORNER_TOL * c or n == geometry.MAX_SEGMENTS


def test_objects_command_lists_dimensions_and_clearances():
    from typer.testing import CliRunner

    from insertctl.cli import app

    result = CliRunner().invoke(app, ["objects"])
    assert result.exit_code == 0
    assert (
        "steel_peg" in result.stdout
        and "0.04" in result.stdout
        and "diameter 15.94" in result.stdout
    )


@pytest.mark.parametrize(
    "vertices, message",
    [
        ([(0, 0), (10, 10), (10, 0), (0, 10)], "shape: the outline intersects itself"),
        ([(0, 0), (10, 0), (20, 0)], "shape: the outline"),
        ([(0, 0), (0, 0), (0, 0)], "shape: the outline"),
        (
            [(0, 0), (float("nan"), 0), (0, 10)],
            "shape.vertices_mm.1.0: Input should be a finite number",
        ),
    ],
)
def test_degenerate_polygons_are_input_errors(tmp_path, vertices, message):
    import yaml
    from typer.testing import CliRunner

    from insertctl.cli import app
    from tests.conftest import TINY, write_recipe

    (tmp_path / "objs").mkdir()
    spec = {
        "name": "bad",
        "paper": "user",
        "shape": {"type": "polygon", "vertices_mm": vertices},
        "height_mm": 40,
        "mass_g": 50,
        "friction": 0.5,
        "clearance_mm": 1,
    }
    (tmp_path / "objs" / "bad.yaml").write_text(yaml.safe_dump(spec))
    recipe = write_recipe(
        tmp_path / "r.yaml", {**TINY, "scene": {"objects": ["bad"], "objects_dir": "objs"}}
    )
    result = CliRunner().invoke(app, ["validate", str(recipe)])
    assert result.exit_code == 2, result.output
    assert f"bad.yaml: {message}" in result.stderr, result.stderr


def test_scene_curve_segments_sets_the_sides_of_an_ellipses_hull_and_no_round_ones():
    recipe = Recipe.model_validate(
        {
            "name": "probe",
            "scene": {"objects": ["elliptical_cylinder", "cylinder"], "curve_segments": 32},
            "controller": {"name": "random"},
        }
    )
    scene = InsertionScene(recipe, resolve(recipe, Path(".")))
    (hull,) = scene.geometry["elliptical_cylinder"].parts
    assert hull.kind == "mesh" and len(hull.polygon.exterior.coords) == 32 + 1
    (round_part,) = scene.geometry["cylinder"].parts
    assert round_part.kind == "cylinder"
    default = scene_for("elliptical_cylinder", 1.5).geometry["elliptical_cylinder"].parts[0]
    assert len(default.polygon.exterior.coords) == 64 + 1
    # the hole keeps the sides its clearance asks for
    assert scene.holes["elliptical_cylinder"].outline.equals(
        scene_for("elliptical_cylinder", 1.5).holes["elliptical_cylinder"].outline
    )
