"""Bench files say where their figures came from: command, code, machine, wall time."""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pandas as pd

from insertctl.bench import provenance, tilt
from tests.conftest import ROOT


def test_stamp_gives_the_command_the_code_and_the_machine_with_its_reference_speeds():
    t0 = time.perf_counter()
    res = provenance.stamp({"figure": 1.0}, t0, ["--out", "x.json"], "insertctl.bench.tilt")
    assert res["figure"] == 1.0
    assert res["command"] == "python -m insertctl.bench.tilt --out x.json"
    assert set(res["code"]) == {"commit", "dirty"}
    assert 0 <= res["bench_wall_s"] < 60
    assert res["versions"]["pybullet"].startswith("3.") and res["versions"]["python"]
    m = res["machine"]
    assert m["cpu_count"] >= 1 and m["cpu_model"]
    for key in ("reference_bullet_steps_per_s", "reference_python_loops_per_s"):
        assert math.isfinite(m[key]) and m[key] > 100, key


def test_a_bench_file_is_stamped(tmp_path):
    out = tmp_path / "tilt.json"
    assert tilt.main(["--out", str(out), "--offsets-mm", "16"]) == 0
    res = json.loads(out.read_text())
    assert res["command"] == f"python -m insertctl.bench.tilt --out {out} --offsets-mm 16"
    assert res["machine"]["reference_bullet_steps_per_s"] > 0
    assert res["bench_wall_s"] > 0


def _state(link_pos, obj_pos, touch=(0.0, 0.01, 0.0)):
    ident = (0.0, 0.0, 0.0, 1.0)
    return {"links": [(link_pos, ident)], "object": (obj_pos, ident), "touch": [touch]}


def test_pad_slip_is_the_pads_travel_over_the_object_not_their_travel_together():
    """A pad and object that move together have not slipped; a pad that moves 2 mm against
    the object has slipped 2 mm; a turned pair turns its touch point with it."""
    import pybullet as p

    c = p.connect(p.DIRECT)
    try:
        client = type(
            "C",
            (),
            {n: staticmethod(getattr(p, n)) for n in ("multiplyTransforms", "invertTransform")},
        )
        before = _state((0.0, 0.0, 0.1), (0.0, 0.0, 0.05))
        assert tilt.pad_slip_mm(client, before, _state((0.01, 0.0, 0.1), (0.01, 0.0, 0.05))) == 0.0
        assert tilt.pad_slip_mm(client, before, _state((0.0, 0.0, 0.102), (0.0, 0.0, 0.05))) == 2.0
        turn = p.getQuaternionFromEuler([0.3, 0.0, 0.0])
        # both turned 0.3 rad about the object's origin: the touch point rides with the object
        link = p.multiplyTransforms((0, 0, 0.05), turn, (0, 0, 0.05), (0, 0, 0, 1))[0]
        turned = {
            "links": [(link, turn)],
            "object": ((0.0, 0.0, 0.05), turn),
            "touch": [(0.0, 0.01, 0.0)],
        }
        assert tilt.pad_slip_mm(client, before, turned) == 0.0
    finally:
        p.disconnect(c)


def test_the_tilt_bench_splits_the_tilt_into_slip_and_yield_and_times_the_no_load_creep(tmp_path):
    """On one object: the compliant hand's press slides its pads or turns its joints (one of
    them measurably), and the rigid holder does neither and does not creep."""
    hand = tilt.measure([20.0], 10.0, True, ["scene.objects=[cuboid]"], settle_s=0.5, hang_s=1.0)
    rigid = tilt.measure(
        [20.0],
        10.0,
        True,
        [
            "scene.objects=[cuboid]",
            "scene.hand={name: rigid_holder, params: {mass_g: 300}}",
            "glance.name=vertical_press",
            "glance.params={pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20}",
        ],
        settle_s=0.5,
        hang_s=1.0,
    )
    (press,) = hand["presses"]
    assert hand["lost"] == 0 and press["slide_mm"] + press["yield_deg"] > 0.5
    assert set(hand["hang"]) == {"cuboid"} and math.isfinite(hand["hang"]["cuboid"]["sink_mm"])
    (still,) = rigid["presses"]
    assert still["slide_mm"] == still["yield_deg"] == still["tilt_deg"] == 0.0
    assert rigid["hang"]["cuboid"] == {
        "tilt_deg": 0.0,
        "sink_mm": 0.0,
        "finger_speed_rms_rad_s": 0.0,
    }


def test_on_a_hand_with_soft_pads_the_slip_is_read_where_the_pads_touch():
    """With soft pads the object touches the pads, not the distal links: the grasp state
    follows the pads, and each of the three touch points lies on its pad."""
    from insertctl.recipe.loader import load_recipe, standalone
    from insertctl.scene.scene import InsertionScene

    pads = ["scene.hand.params.pad_shear_n_m=700", "scene.hand.params.pad_travel_mm=6"]
    loaded = load_recipe(tilt.RECIPE, [*standalone(tilt.RECIPE), "scene.objects=[cuboid]", *pads])
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        scene.reset("cuboid", [0.05, 0.0, 0.0, 0.0, 0.0], np.random.default_rng(0))
        tilt._ticks(scene, 20)
        state = tilt.grasp_state(scene)
        hand, c = scene.hand, scene.client
        assert len(hand.pad_joints) == 3
        tips = [s[4] for s in c.getLinkStates(hand.body, hand.pad_joints)]
        assert [pose[0] for pose in state["links"]] == tips
        touching = [c.getContactPoints(hand.body, scene.obj, j, -1) for j in hand.pad_joints]
        assert all(touching), "every pad touches the object"
        assert all(math.dist(t, (0, 0, 0)) > 1e-4 for t in state["touch"])


def test_the_harness_rotates_the_sides_keeps_each_best_round_and_checks_the_replay():
    from insertctl.bench.harness import interleaved, slowest

    calls, walls = [], {"a": iter([3.0, 1.0, 2.0, 5.0, 4.0, 6.0]), "b": iter([2.0] * 6)}

    def side(name, end):
        def run():
            calls.append(name)
            return next(walls[name]), 10.0, end

        return run

    best = interleaved(
        {"a": side("a", (0.0, 0.0)), "b": side("b", (0.0, 0.25))}, 3, (0.0, 0.0), repetitions=2
    )
    assert calls == ["a", "b", "a", "b", "b", "a", "b", "a", "a", "b", "a", "b"]
    assert best["a"].wall == 4.0 and best["a"].work == 20.0  # rounds of 3+1, 2+5, 4+6
    assert best["b"].wall == 4.0 and best["b"].rate == 5.0
    assert best["a"].max_diff == 0.0 and best["b"].max_diff == 0.25
    assert slowest({"x": 3.0, "y": 1.5}) == ("y", 1.5)


def test_the_capture_radius_is_the_largest_offset_captured_with_every_smaller_one():
    from insertctl.bench.capture import capture_radius

    def cells(rates, along="offset_mm"):
        other = "tilt_deg" if along == "offset_mm" else "offset_mm"
        return [{along: x, other: 0.0, "rate": r} for x, r in rates.items()]

    assert capture_radius(cells({0: 1.0, 0.5: 0.75, 1: 0.5, 2: 0.25, 3: 0.6})) == 1
    assert capture_radius(cells({0: 0.25, 0.5: 1.0})) is None  # even the perfect start fails
    # the tilt line is read at offset 0 only
    mixed = cells({0: 1.0, 2: 1.0}, "tilt_deg") + [{"offset_mm": 1.0, "tilt_deg": 5.0, "rate": 1.0}]
    assert capture_radius(mixed, "tilt_deg") == 2


def test_the_capture_bench_inserts_from_the_hole_and_not_from_beside_it(tmp_path, monkeypatch):
    """The quickstart's cylinder from 0 and 5 mm (1.5 mm clearance), and the collaborative
    wooden pair from straight above and 5 mm off, upright: in, and not."""
    from insertctl.bench import capture

    monkeypatch.setattr(capture, "OFFSETS_MM", (0.0, 5.0))
    monkeypatch.setattr(capture, "TILTS_DEG", (0.0,))
    out = tmp_path / "capture.json"
    monkeypatch.setattr(
        capture,
        "jobs",
        lambda kinds, attempts: [
            capture.Job("glance_loop", "recipes/quickstart.yaml", None, "cylinder", attempts),
            capture.Job("collaborative", "recipes/collaborative/table_ii.yaml", None, "wooden_peg", attempts),
        ],
    )  # fmt: skip
    figure = tmp_path / "capture.png"
    argv = ["--out", str(out), "--attempts", "2", "--workers", "1", "--figure", str(figure)]
    assert capture.main(argv) == 0
    res = json.loads(out.read_text())
    glance = res["kinds"]["glance_loop"]["quickstart:cylinder"]
    assert [c["inserted"] for c in glance["cells"]] == [2, 0]
    assert glance["capture_radius_mm"] == 0.0
    pair = res["kinds"]["collaborative"]["collaborative/table_ii:wooden_peg"]
    assert [c["inserted"] for c in pair["cells"]] == [2, 0] and pair["clearance_mm"] == 1.5
    assert pair["capture_tilt_deg"] == 0.0
    assert figure.stat().st_size > 5_000
    again = tmp_path / "again.png"
    capture.replot(out, again)  # the figure from the file alone
    assert again.stat().st_size > 5_000


def test_the_capture_bench_plays_a_tactile_attempt(monkeypatch):
    """The tactile kind's attempt: the worker's own trial, corrected by the true in-hand pose
    off by the cell's offset; from no offset peg M goes into the 2 mm hole."""
    from insertctl.bench import capture

    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(capture, "OFFSETS_MM", (0.0,))
    monkeypatch.setattr(capture, "TILTS_DEG", (0.0,))
    job = capture.Job("tactile_insertion", capture.TACTILE_RECIPE, "vertical_2.0", "tactile_peg_m", 1)  # fmt: skip
    res = capture._tactile(job)
    assert res["clearance_mm"] == 2.0
    assert [(c["inserted"], c["lost"]) for c in res["cells"]] == [(1, 0)]


def test_the_preparation_bench_gives_its_committed_trials_again():
    """One trial of each policy on the wooden pair at the recipes' held point: the outcome and
    the find the committed bench file has for that trial (the eval stage's and the collect
    stage's seeds: trial k is the table's trial k)."""
    from insertctl.bench import preparation

    committed = json.loads((ROOT / "results" / "bench" / "preparation.json").read_text())
    for policy in ("oracle", "teacher"):
        cell = committed["held"]["50"][policy]["wooden_peg"]
        out = preparation._run(preparation.Job("wooden_peg", "50", policy, 1))
        assert out["trials"] == 1 and out["per_trial"] == cell["per_trial"][0]
        assert out["found"] == 1


def test_the_localisation_bench_reads_the_bins_of_the_fits_glances():
    """Ridge and trees on the bins of the TCN's own training glances (its validation episodes
    left out) and scored on its held-out ones: where the bins carry the error linearly, ridge
    finds it and the trees come near, both far below the mean's error."""
    from insertctl.bench.localisation import _baselines
    from insertctl.model.params import TCNParams
    from tests.conftest import synthetic_glances

    rng = np.random.default_rng(0)
    train = synthetic_glances(400, 8, rng, signal="linear")
    test = synthetic_glances(200, 8, rng, signal="linear", split="test")
    test["episode_id"] += 1000
    glances = pd.concat([train, test], ignore_index=True)
    params = TCNParams(max_glances_per_object=None, test_glances=None)
    model = {"validation_episodes": list(range(20)), "objects": ["cylinder"]}
    out = _baselines(params, glances, model, seed=0)
    assert out["mean"]["n"] == out["ridge"]["n"] == out["gbm"]["n"] == 200
    # uniform errors over ±15 mm: the mean's planar error is about 11 mm
    assert 9 < out["mean"]["pos_err_mm"] < 13
    # x and y each read from 8 bins of unit noise at 1/5 per mm: 5/sqrt(8) = 1.8 mm per axis,
    # a planar norm of about 2.2 mm, the floor the glances allow
    assert 1.8 < out["ridge"]["pos_err_mm"] < 3.0
    assert out["ridge"]["pos_err_mm"] < out["gbm"]["pos_err_mm"] < 0.6 * out["mean"]["pos_err_mm"]
    # the validation episodes' glances are not learnt from: noise targets there change nothing
    noisy = glances.copy()
    noisy.loc[noisy["episode_id"] < 20, "err_x_mm"] = 1e3
    again = _baselines(params, noisy, model, seed=0, which=("ridge",))["ridge"]
    assert {k: v for k, v in again.items() if k != "fit_s"} == {k: v for k, v in out["ridge"].items() if k != "fit_s"}  # fmt: skip
