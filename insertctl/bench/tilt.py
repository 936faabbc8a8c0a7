"""Does the object turn in the compliant grasp when pressed beside the hole edge, and come back?

The in-grasp tilt probe of the compliant-hand issue, on a recipe's hand and physics (default
recipes/compliant_hand/table_iii.yaml, `--set` overrides as `insertctl run --set` takes them):
each training object is grasped, optionally seated first by a press on the board well away
from the hole (`--no-seat` skips it; every glance episode starts with such a press, which
slides the object up against the palm), then held over the hole with its centre `offsets_mm`
beside the hole's centre line, so that part of it overhangs the edge, pressed down with
`--force-n` and lifted off again. Reported per press: the in-grasp roll / pitch change under
the press (`tilt_deg`) and after the lift (`back_deg`, against the pose before the press),
whether it tilted measurably (at least 1°) and whether it then came back by more than half its
tilt; and over all presses the median tilt and the counts that tilted and came back.

    python -m insertctl.bench.tilt --out results/bench/tilt.json
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from insertctl.atomic import write_json
from insertctl.bench.provenance import stamp
from insertctl.recipe.loader import load_recipe

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_iii.yaml"
SEAT_OFFSET_M = 0.030  # the seating press: this far beyond the probe's offset, on the board
MEASURABLE_DEG = 1.0  # a tilt the in-grasp tilt test counts as measurable


def _ticks(scene, n: int) -> None:
    for _ in range(n):  # F/T sample periods
        scene.tick()


def _roll_pitch_deg(scene) -> np.ndarray:
    return np.degrees(np.array(scene.in_grasp()[3:5]))


def _press_and_lift(scene, pos, yaw: float, force_n: float, press: int, lift: int):
    """Press down at `pos` with `force_n` towards a target 30 mm below, then lift to 10 mm
    above `pos`. Returns the in-grasp (roll, pitch) under the press and after the lift."""
    scene.command([pos[0], pos[1], pos[2] - 0.03], yaw, force_n)
    _ticks(scene, press)
    pressed = _roll_pitch_deg(scene)
    scene.move_to([pos[0], pos[1], pos[2] + 0.01], yaw)
    _ticks(scene, lift)
    return pressed, _roll_pitch_deg(scene)


def edge_press(
    scene,
    obj: str,
    offset_m: float,
    force_n: float = 10.0,
    seat: bool = True,
    hang: int = 50,
    press: int = 100,
    lift: int = 50,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grasp `obj` with its centre `offset_m` beside the hole's centre along x (seated first
    by a press `SEAT_OFFSET_M` further out, on the board, if `seat`), press it down with
    `force_n` towards a target 30 mm below, lift it 10 mm. `hang`, `press` and `lift` are
    counted in F/T sample periods. Returns the in-grasp (roll, pitch) in degrees before the
    press, under it and after the lift."""
    start = offset_m + (SEAT_OFFSET_M if seat else 0.0)
    scene.reset(obj, np.array([start, 0.0, 0.0, 0.0, 0.0]), np.random.default_rng(0))
    _ticks(scene, hang)
    pos, yaw = scene.flange()
    if seat:
        _press_and_lift(scene, pos, yaw, force_n, press, lift)
        pos = np.array([pos[0] - SEAT_OFFSET_M, pos[1], pos[2]])
        scene.move_to([pos[0], pos[1], pos[2] + 0.01], yaw)
        _ticks(scene, hang)
    before = _roll_pitch_deg(scene)
    pressed, after = _press_and_lift(scene, pos, yaw, force_n, press, lift)
    return before, pressed, after


def measure(offsets_mm: list[float], force_n: float, seat: bool, overrides: list[str]) -> dict:
    from insertctl.scene.scene import InsertionScene

    loaded = load_recipe(RECIPE, overrides)
    objects = loaded.recipe.eval.objects or loaded.recipe.scene.objects
    presses = []
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        for obj in objects:
            for off in offsets_mm:
                before, pressed, after = edge_press(scene, obj, off / 1000, force_n, seat)
                tilt = float(np.hypot(*(pressed - before)))
                back = float(np.hypot(*(after - before)))
                presses.append(
                    {
                        "object": obj,
                        "offset_mm": off,
                        "tilt_deg": round(tilt, 2),
                        "back_deg": round(back, 2),
                        "tilted": tilt >= MEASURABLE_DEG,
                        "came_back": tilt >= MEASURABLE_DEG and back < 0.5 * tilt,
                    }
                )
    return {
        "recipe": str(RECIPE.relative_to(RECIPE.parents[2])),
        "overrides": overrides,
        "force_n": force_n,
        "seated_first": seat,
        "presses": presses,
        "median_tilt_deg": round(statistics.median(p["tilt_deg"] for p in presses), 2),
        "tilted": sum(p["tilted"] for p in presses),
        "came_back": sum(p["came_back"] for p in presses),
        "n": len(presses),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m insertctl.bench.tilt", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--out", type=Path, default=Path("results/bench/tilt.json"))
    ap.add_argument("--offsets-mm", type=float, nargs="+", default=[16.0, 20.0])
    ap.add_argument("--force-n", type=float, default=10.0)
    ap.add_argument("--no-seat", dest="seat", action="store_false")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    result = measure(args.offsets_mm, args.force_n, args.seat, args.overrides)
    stamp(result, t0, argv, "insertctl.bench.tilt")
    write_json(args.out, result)
    print({k: v for k, v in result.items() if k != "presses"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
