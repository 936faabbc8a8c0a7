"""Does the object turn in the compliant grasp when pressed beside the hole edge, and come back?

The in-grasp tilt probe of the compliant-hand issue, on a recipe's hand and physics (default
recipes/compliant_hand/table_iii.yaml, `--set` overrides as `insertctl run --set` takes them):
each training object is grasped, optionally seated first by a press on the board well away
from the hole (`--no-seat` skips it; every glance episode starts with such a press, which
slides the object up against the palm), then held over the hole with its centre `offsets_mm`
beside the hole's centre line, so that part of it overhangs the edge, pressed down with
`--force-n` and lifted off again. Reported per press: the in-grasp roll / pitch change under
the press (`tilt_deg`) and after the lift (`back_deg`, against the pose before the press), and
again once the lifted object has hung `--settle-s` longer (`settled_back_deg`); whether it
tilted measurably (at least 1°) and whether it then came back by more than half its tilt; and
where the tilt went: how far the object moved against the finger pads under the press
(`slide_mm`: where each fingertip, a distal link or on a hand with soft pads its pad, touched
it before the press, carried with the tip, against the object's surface; the largest over
the fingers: the pads slipping) and how far the finger joints turned (`yield_deg`, the
largest change of a joint angle: the fingers giving way). Over all presses: the median tilt
and the counts that tilted and came back.

`hang` is the grasp with no load at all: each object grasped and hung `--hang-s` over the
board, out of contact, and how far it turned (`tilt_deg`) and sank (`sink_mm`) in the grasp
meanwhile, and how fast the finger joints moved (`finger_speed_rms_rad_s`); a grasp that held
it still would read 0 for all three. Without joint damping (`joint_damping_nms_rad`, default 0)
the fingers ring: a sustained limit cycle of about 30 Hz with the object in the grasp, which
walks it through the pads' friction.

    python -m insertctl.bench.tilt --out results/bench/tilt.json
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import numpy as np

from insertctl.bench.harness import bench_main
from insertctl.recipe.loader import load_recipe, standalone
from insertctl.scene.scene import InsertionScene, InvalidEpisode

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_iii.yaml"
SEAT_OFFSET_M = 0.030  # the seating press: this far beyond the probe's offset, on the board
HANG_OFFSET_M = 0.050  # the hang: this far beside the hole, at the hover height, over the board
MEASURABLE_DEG = 1.0  # a tilt the in-grasp tilt test counts as measurable


def _ticks(scene, n: int) -> None:
    for _ in range(n):  # F/T sample periods
        scene.tick()


def _roll_pitch_deg(scene) -> np.ndarray:
    return np.degrees(np.array(scene.in_grasp()[3:5]))


def grasp_state(scene) -> dict:
    """The in-grasp (roll, pitch) in degrees; for a hand with fingers also their joint angles
    (degrees), the poses of the fingertips (the distal links, or their pads on a hand with soft
    pads, which are what touches the object there) and of the object, and where on each
    fingertip the object touches it (the centroid of its contact points, in the tip's frame;
    the tip's origin where none)."""
    state = {"rp": _roll_pitch_deg(scene), "joints": np.zeros(0), "links": [], "touch": []}
    hand, c = scene.hand, scene.client
    joints = getattr(hand, "finger_joints", None)
    if joints:
        state["joints"] = np.degrees(hand.joint_angles(c))
        state["object"] = c.getBasePositionAndOrientation(scene.obj)
        tips = getattr(hand, "pad_joints", None) or joints[1::2]
        for j, link in zip(tips, c.getLinkStates(hand.body, tips), strict=True):
            pose = (link[4], link[5])
            points = [q[5] for q in c.getContactPoints(hand.body, scene.obj, j, -1)]
            touch = [0.0, 0.0, 0.0]
            if points:
                inv = c.invertTransform(*pose)
                touch = c.multiplyTransforms(*inv, np.mean(points, axis=0), [0, 0, 0, 1])[0]
            state["links"].append(pose)
            state["touch"].append(touch)
    return state


def pad_slip_mm(client, before: dict, after: dict) -> float:
    """How far the pads slid over the object between two grasp states: each fingertip's
    (`grasp_state`) touch point of `before`, carried with the tip, against the object's
    surface (in the object's frame), the largest over the fingers (0 for a hand without them).
    A finger that turns with the object moves its touch point with the object's surface: no
    slip."""
    slips = []
    for link0, link1, touch in zip(before["links"], after["links"], before["touch"], strict=True):
        seen = []
        for link, obj in ((link0, before["object"]), (link1, after["object"])):
            world = client.multiplyTransforms(*link, touch, [0, 0, 0, 1])[0]
            inv = client.invertTransform(*obj)
            seen.append(client.multiplyTransforms(*inv, world, [0, 0, 0, 1])[0])
        slips.append(np.linalg.norm(np.subtract(*seen)))
    return round(float(max(slips, default=0.0)) * 1e3, 2)


def _press_and_lift(scene, pos, yaw: float, force_n: float, press: int, lift: int):
    """Press down at `pos` with `force_n` towards a target 30 mm below, then lift to 10 mm
    above `pos`. Returns the grasp state (`grasp_state`) under the press and after the lift."""
    scene.command([pos[0], pos[1], pos[2] - 0.03], yaw, force_n)
    _ticks(scene, press)
    pressed = grasp_state(scene)
    scene.move_to([pos[0], pos[1], pos[2] + 0.01], yaw)
    _ticks(scene, lift)
    return pressed, grasp_state(scene)


def edge_press(
    scene,
    obj: str,
    offset_m: float,
    force_n: float = 10.0,
    seat: bool = True,
    hang: int = 50,
    press: int = 100,
    lift: int = 50,
    states: list | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grasp `obj` with its centre `offset_m` beside the hole's centre along x (seated first
    by a press `SEAT_OFFSET_M` further out, on the board, if `seat`), press it down with
    `force_n` towards a target 30 mm below, lift it 10 mm. `hang`, `press` and `lift` are
    counted in F/T sample periods. Returns the in-grasp (roll, pitch) in degrees before the
    press, under it and after the lift; `states`, where given, receives the three grasp
    states (`grasp_state`)."""
    start = offset_m + (SEAT_OFFSET_M if seat else 0.0)
    scene.reset(obj, np.array([start, 0.0, 0.0, 0.0, 0.0]), np.random.default_rng(0))
    _ticks(scene, hang)
    pos, yaw = scene.flange()
    if seat:
        _press_and_lift(scene, pos, yaw, force_n, press, lift)
        pos = np.array([pos[0] - SEAT_OFFSET_M, pos[1], pos[2]])
        scene.move_to([pos[0], pos[1], pos[2] + 0.01], yaw)
        _ticks(scene, hang)
    before = grasp_state(scene)
    pressed, after = _press_and_lift(scene, pos, yaw, force_n, press, lift)
    if states is not None:
        states.extend((before, pressed, after))
    return before["rp"], pressed["rp"], after["rp"]


def hang_creep(scene, obj: str, ticks: int) -> dict:
    """`obj` grasped and hung over the board, out of contact, for `ticks` F/T sample
    periods: how far it turned (degrees of roll and pitch together) and sank (mm) in the
    grasp meanwhile, and how fast the finger joints moved (the RMS over the joints of their
    speeds read at every sample, rad/s; 0 without fingers): a grasp at rest reads about 0,
    a ringing one (undamped fingers, `joint_damping_nms_rad`) several rad/s."""
    scene.reset(obj, np.array([HANG_OFFSET_M, 0.0, 0.0, 0.0, 0.0]), np.random.default_rng(0))
    _, _, z0, r0, p0, _ = scene.in_grasp()
    joints = getattr(scene.hand, "finger_joints", None) or []
    read, body = scene.client.getJointStates, getattr(scene.hand, "body", None)
    squares = 0.0
    for _ in range(ticks):
        scene.tick()
        if joints:
            squares += sum(s[1] * s[1] for s in read(body, joints))
    _, _, z1, r1, p1, _ = scene.in_grasp()
    rms = math.sqrt(squares / (ticks * len(joints))) if joints and ticks else 0.0
    return {
        "tilt_deg": round(float(np.degrees(np.hypot(r1 - r0, p1 - p0))), 2),
        "sink_mm": round((z0 - z1) * 1e3, 2),
        "finger_speed_rms_rad_s": round(rms, 3),
    }


def _turn_deg(rp0: np.ndarray, rp1: np.ndarray) -> float:
    """The in-grasp turn from one (roll, pitch) in degrees to another, both together."""
    return float(np.hypot(*(rp1 - rp0)))


def _yield_deg(before: dict, after: dict) -> float:
    """The largest turn of a finger joint between two grasp states (0 without fingers)."""
    a, b = before["joints"], after["joints"]
    return round(float(np.abs(b - a).max()), 2) if a.size else 0.0


def measure(
    offsets_mm: list[float],
    force_n: float,
    seat: bool,
    overrides: list[str],
    settle_s: float = 3.0,
    hang_s: float = 5.0,
) -> dict:
    loaded = load_recipe(RECIPE, [*standalone(RECIPE), *overrides])
    objects = loaded.recipe.eval.objects or loaded.recipe.scene.objects
    presses, hang = [], {}
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        samples = lambda s: round(s / scene.sample_dt)  # noqa: E731
        for obj in objects:
            for off in offsets_mm:
                states: list[dict] = []
                try:
                    edge_press(scene, obj, off / 1000, force_n, seat, states=states)
                    before, pressed, after = states
                    _ticks(scene, samples(settle_s))
                    settled = _roll_pitch_deg(scene)
                except InvalidEpisode as e:  # lost from the grasp: counted, not measured
                    presses.append({"object": obj, "offset_mm": off, "lost": str(e)})
                    continue
                tilt = _turn_deg(before["rp"], pressed["rp"])
                back = _turn_deg(before["rp"], after["rp"])
                presses.append(
                    {
                        "object": obj,
                        "offset_mm": off,
                        "tilt_deg": round(tilt, 2),
                        "back_deg": round(back, 2),
                        "settled_back_deg": round(_turn_deg(before["rp"], settled), 2),
                        "tilted": tilt >= MEASURABLE_DEG,
                        "came_back": tilt >= MEASURABLE_DEG and back < 0.5 * tilt,
                        "slide_mm": pad_slip_mm(scene.client, before, pressed),
                        "yield_deg": _yield_deg(before, pressed),
                    }
                )
        for obj in objects:
            try:
                hang[obj] = hang_creep(scene, obj, samples(hang_s))
            except InvalidEpisode as e:
                hang[obj] = {"lost": str(e)}
    measured = [p for p in presses if "lost" not in p]
    held = [h for h in hang.values() if "lost" not in h]

    def median(key, rows):
        return round(statistics.median(r[key] for r in rows), 2) if rows else None

    return {
        "recipe": str(RECIPE.relative_to(RECIPE.parents[2])),
        "overrides": overrides,
        "force_n": force_n,
        "seated_first": seat,
        "settle_s": settle_s,
        "presses": presses,
        "median_tilt_deg": median("tilt_deg", measured),
        "tilted": sum(p["tilted"] for p in measured),
        "came_back": sum(p["came_back"] for p in measured),
        "n": len(presses),
        "lost": len(presses) - len(measured),
        "median_slide_mm": median("slide_mm", measured),
        "median_yield_deg": median("yield_deg", measured),
        "hang_s": hang_s,
        "hang": hang,
        "hang_lost": len(hang) - len(held),
        "hang_median_tilt_deg": median("tilt_deg", held),
        "hang_median_sink_mm": median("sink_mm", held),
        "hang_median_finger_speed_rad_s": median("finger_speed_rms_rad_s", held),
    }


def _options(ap) -> None:
    ap.add_argument("--offsets-mm", type=float, nargs="+", default=[16.0, 20.0])
    ap.add_argument("--force-n", type=float, default=10.0)
    ap.add_argument("--no-seat", dest="seat", action="store_false")
    ap.add_argument(
        "--settle-s", type=float, default=3.0, help="hang after the lift, then read again"
    )
    ap.add_argument("--hang-s", type=float, default=5.0, help="the no-load hang's length")
    ap.add_argument("--set", dest="overrides", action="append", default=[])


main = bench_main(
    "insertctl.bench.tilt",
    __doc__,
    _options,
    lambda args: measure(
        args.offsets_mm, args.force_n, args.seat, args.overrides, args.settle_s, args.hang_s
    ),
    lambda res: [str({k: v for k, v in res.items() if k not in ("presses", "hang")})],
)

if __name__ == "__main__":
    raise SystemExit(main())
