"""The torque-controlled arm under Cartesian impedance (collaborative paper eqs. (5)–(6)): the
stiffness felt is the stiffness set, and compensation alone holds the arm still."""

from __future__ import annotations

import numpy as np
import pytest

from insertctl.recipe.loader import load_recipe
from insertctl.scene.client import BulletClient
from insertctl.scene.impedance_arm import ImpedanceArm, ImpedanceParams, angle_axis
from insertctl.scene.scene import configure_physics
from tests.conftest import ROOT

# the steel pair as Table I's recipe sets it up: physics, board construction, the peg
TABLE_I = load_recipe(ROOT / "recipes" / "collaborative" / "table_i.yaml")
PHYSICS = TABLE_I.recipe.physics
DT = PHYSICS.timestep_s
STEEL = TABLE_I.objects["steel_peg"]


def settle(external, seconds: float, gains=None):
    """Flange displacement and rotation vector after `seconds` under an external wrench."""
    client = BulletClient()
    try:
        configure_physics(client, PHYSICS, DT)
        arm = ImpedanceArm(client, ImpedanceParams())
        if gains is not None:
            arm.set_gains(*gains)
        p0, o0 = arm.flange_pose()
        arm.external = external
        for _ in range(int(seconds / DT)):
            arm.step()
            client.stepSimulation()
        p1, o1 = arm.flange_pose()
        rel = client.multiplyTransforms(
            [0, 0, 0], client.invertTransform([0, 0, 0], o0)[1], [0, 0, 0], o1
        )[1]
        rot = np.array(client.getMatrixFromQuaternion(o0)).reshape(3, 3) @ angle_axis(rel)
        return p1 - p0, rot
    finally:
        client.close()


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_pushed_flange_gives_way_with_the_set_translational_stiffness(axis):
    force = np.zeros(3)
    force[axis] = 4.0
    moved, _ = settle((force, [0, 0, 0]), 3.0)
    assert force[axis] / moved[axis] == pytest.approx(400.0, rel=0.05)
    assert np.abs(np.delete(moved, axis)).max() < 0.05 * abs(moved[axis])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_twisted_flange_gives_way_with_the_set_rotational_stiffness(axis):
    torque = np.zeros(3)
    torque[axis] = 0.02
    _, turned = settle(([0, 0, 0], torque), 8.0)  # D/K = 1.4 s: settled after 8 s
    assert torque[axis] / turned[axis] == pytest.approx(2.0, rel=0.05)


def test_compensation_alone_holds_the_arm_still():
    moved, turned = settle(None, 2.0, gains=(0.0, 0.0))
    assert np.linalg.norm(moved) < 1e-3 and np.linalg.norm(turned) < 1e-3


def test_angle_axis_of_a_known_rotation():
    half = np.deg2rad(30) / 2
    q = (0.0, np.sin(half), 0.0, np.cos(half))  # 30° about y
    np.testing.assert_allclose(angle_axis(q), [0, np.deg2rad(30), 0], atol=1e-12)
    np.testing.assert_allclose(
        angle_axis((0.0, -np.sin(half), 0.0, -np.cos(half))), [0, np.deg2rad(30), 0], atol=1e-12
    )
    np.testing.assert_allclose(angle_axis((0, 0, 0, 1)), 0, atol=1e-15)


# ---- a peg on the flange, pushed into a 0.04 mm hole ---------------------------------------
def steel_pair(client, construction: str | None = None, hole_offset_m=(0.0, 0.0)):
    """The steel pair of Table I's recipe (its physics and board; another construction where
    given)."""
    from insertctl.scene.arm_scene import PegOnArm

    hole = TABLE_I.recipe.scene.hole
    configure_physics(client, PHYSICS, DT)
    return PegOnArm(
        client, ImpedanceParams(), diameter_m=STEEL.shape.diameter_mm * 1e-3,
        length_m=STEEL.height_mm * 1e-3, mass_kg=STEEL.mass_g * 1e-3, friction=STEEL.friction,
        clearance_m=STEEL.sim_clearance_mm * 1e-3, construction=construction or hole.construction,
        ring_boxes=hole.ring_boxes, hole_offset_m=hole_offset_m,
        success_depth_m=TABLE_I.recipe.kind.params.full_depth_mm * 1e-3,
    )  # fmt: skip


def push_into_hole(
    tilt_deg: float, construction: str | None = None, seconds: float = 6.0, correct_at=None
) -> tuple[float, float]:
    """(depth at `correct_at` or the end, final depth), mm, of the steel peg
    (objects/steel_peg.yaml): its reference tilted by `tilt_deg` about x, given 8 s to settle
    above the hole (the orientation loop's time constant is D/K = 1.4 s), then the tip's
    reference lowered at 20 mm/s from 5 mm above the hole to 25 mm below the board top (about
    10 N of push at k_p = 400 N/m once stalled); at `correct_at` s the reference orientation
    becomes the hole's."""
    import math

    c = BulletClient()
    try:
        s = steel_pair(c, construction)
        tilt = c.getQuaternionFromEuler([math.radians(tilt_deg), 0, 0])
        orn = c.multiplyTransforms([0, 0, 0], tilt, [0, 0, 0], s.down)[1]
        before = None
        for k in range(int((8.0 + seconds) / DT)):
            t = max(0.0, k * DT - 8.0)
            if correct_at is not None and t >= correct_at:
                before = s.depth() if before is None else before
                orn = s.down
            z = max(s.top_z + 0.005 - 0.02 * t, s.top_z - 0.025)
            s.set_tip_reference([*s.hole_xy, z], orn)
            s.step()
        return (s.depth() if before is None else before) * 1e3, s.depth() * 1e3
    finally:
        c.close()


def test_on_the_recipes_board_a_tilted_peg_jams_for_the_whole_trial_and_goes_in_once_corrected():
    trial_s = TABLE_I.recipe.kind.params.trial_s
    assert TABLE_I.recipe.scene.hole.construction == "box_ring"
    assert push_into_hole(0.0)[1] > 20.0  # aligned: all the way (25 mm asked, 0.04 mm clearance)
    jammed, freed = push_into_hole(5.0, seconds=trial_s + 4.0, correct_at=trial_s)
    assert 0.5 < jammed < 10.0  # wedged a few mm in for the whole trial's push
    assert freed > 20.0  # in within 4 s of the correction


def test_payload_compensation_carries_the_peg():
    c = BulletClient()
    try:
        s = steel_pair(c)
        start = s.tip()
        s.set_tip_reference(start, s.down)
        for _ in range(int(2.0 / DT)):
            s.step()
        assert np.linalg.norm(s.tip() - start) < 1e-4  # uncompensated it would sag 3.8 mm
    finally:
        c.close()


def spiral_search(c, offset_mm, max_time_s: float = 40.0):
    from insertctl.controller.spiral import SpiralParams, SpiralSearch

    s = steel_pair(c, hole_offset_m=(offset_mm[0] * 1e-3, offset_mm[1] * 1e-3))
    start = np.array([*s.start_xy, s.top_z + 0.005])
    s.set_tip_reference(start, s.down)
    for _ in range(int(0.5 / DT)):
        s.step()
    search = SpiralSearch(SpiralParams(max_time_s=max_time_s), start, 400.0)
    for k in range(int((max_time_s + 1) / DT)):
        s.set_tip_reference(search.reference(k * DT, s.wrench()), s.down)
        s.step()
        if search.phase in ("found", "timeout", "no_contact"):
            break
    return s, search


@pytest.mark.parametrize("offset_mm", [(4.0, 0.0), (-3.0, 3.0)])
def test_the_spiral_finds_a_hole_placed_off_the_start(offset_mm):
    """Collaborative paper V-A: down to contact, then the spiral until part of the peg drops
    into the hole (a sideways force transient)."""
    c = BulletClient()
    try:
        s, search = spiral_search(c, offset_mm)
        assert search.phase == "found"
        assert np.linalg.norm(s.tip()[:2] - s.hole_xy) < 0.01594 / 2  # the tip is over the hole
    finally:
        c.close()


def test_the_spiral_does_not_find_a_hole_where_there_is_none():
    c = BulletClient()
    try:
        _, search = spiral_search(c, (50.0, 0.0), max_time_s=8.0)  # out of the spiral's reach
        assert search.phase == "timeout"
    finally:
        c.close()


def test_the_trimesh_board_lets_a_tilted_peg_slide_deeper_which_is_why_the_pairs_use_the_box_ring():
    """A rigid 5° peg in a 0.04 mm fit can enter under 1 mm before its edges touch both walls;
    the ring wedges it about 4 mm in (its walls sunk into by a few tenths of a mm at the recipe's
    contact ERP), while on the smooth trimesh wall it slides about 40 % further."""
    assert push_into_hole(5.0, "trimesh")[1] > 1.3 * push_into_hole(5.0)[1]


def test_the_wrist_wrench_at_rest_is_the_pegs_weight_about_the_flange():
    c = BulletClient()
    try:
        s = steel_pair(c)
        s.set_tip_reference(s.tip(), s.down)
        for _ in range(int(1.0 / DT)):
            s.step()
        w = s.wrench()
        np.testing.assert_allclose(w[:3], [0, 0, -0.157 * 9.81], atol=0.01)
        lever = c.getBasePositionAndOrientation(s.peg)[0] - s.arm.flange_pose()[0]
        np.testing.assert_allclose(w[3:], np.cross(lever, w[:3]), atol=2e-3)  # weight's moment
        assert np.linalg.norm(w[3:]) < 0.01  # the peg hangs nearly straight down
    finally:
        c.close()


def test_a_tared_sensor_reads_zero_with_the_peg_at_rest_in_free_space():
    """Zeroed as a real one is before contact: the weight, its moment and the sensor's bias
    are gone, the noise stays; reset clears the tare."""
    from insertctl.recipe.schema import FTSensorConfig
    from insertctl.scene.ft_sensor import FTSensor

    c = BulletClient()
    try:
        s = steel_pair(c)
        s.sensor = FTSensor(FTSensorConfig(force_bias_n=(0.2, -0.1, 0.3), force_noise_n=0.05, torque_noise_nm=0.002))  # fmt: skip
        s.sensor_rng = np.random.default_rng(0)
        s.set_tip_reference(s.tip(), s.down)
        s.advance(int(1.0 / DT))
        s.wrench()
        s.tare(2)
        reads = []
        for _ in range(50):
            s.advance(2)
            reads.append(s.wrench())
        reads = np.array(reads)
        np.testing.assert_allclose(reads.mean(axis=0)[:3], 0.0, atol=3 * 0.05 / np.sqrt(50))
        np.testing.assert_allclose(reads.mean(axis=0)[3:], 0.0, atol=3 * 0.002 / np.sqrt(50))
        assert reads[:, :3].std(axis=0) == pytest.approx([0.05] * 3, rel=0.35)  # the noise stays
        assert np.any(s.tare_offset != 0)
    finally:
        c.close()
