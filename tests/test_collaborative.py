"""The collaborative paper's schemes A–E, the reference integration, and a demonstration with
the simulated teacher."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from insertctl.controller.orientation import SCHEMES, Scheme, rotate_by
from insertctl.model.gmm import fit_gmm_bic
from insertctl.scene.client import BulletClient


def demo_data(n: int = 600, seed: int = 0):
    """Synthetic (φ, ω): ω follows the torque about x and y, as a teacher's correction would."""
    rng = np.random.default_rng(seed)
    phi = rng.normal(0, [1, 1, 3, 0.1, 0.1, 0.01], size=(n, 6))
    omega = np.column_stack([-2 * phi[:, 3], -2 * phi[:, 4], np.zeros(n)]) + rng.normal(
        0, 0.01, (n, 3)
    )
    return phi, omega


def test_rotate_by_turns_the_reference_about_a_base_frame_axis():
    with BulletClient() as c:
        start = c.getQuaternionFromEuler([0.3, -0.2, 0.1])
        turned = rotate_by(start, np.array([0.0, 0.0, 0.5]), 0.2, c)  # 0.1 rad about base z
        rel = c.multiplyTransforms(
            [0, 0, 0], turned, [0, 0, 0], c.invertTransform([0, 0, 0], start)[1]
        )[1]
        np.testing.assert_allclose(c.getEulerFromQuaternion(rel), [0, 0, 0.1], atol=1e-6)
        assert rotate_by(start, np.zeros(3), 0.01, c) == tuple(start)


def test_schemes_draw_what_the_paper_says():
    phi, omega = demo_data()
    gmm, _ = fit_gmm_bic(np.hstack([phi, omega]), k_max=3, seed=0)
    rng = np.random.default_rng(1)
    s = {name: Scheme.fit(name, phi, omega, gmm) for name in SCHEMES}
    probe = np.array([0, 0, 0, 0.1, -0.05, 0])
    assert np.all(s["A"](probe, rng) == 0)
    b = np.array([s["B"](probe, rng) for _ in range(4000)])
    np.testing.assert_allclose(np.cov(b.T), np.cov(omega.T), atol=0.01)
    np.testing.assert_allclose(b.mean(0), 0, atol=0.02)
    cdraw = np.array([s["C"](probe, rng) for _ in range(2000)])
    centred = omega - omega.mean(0)
    assert np.all(cdraw >= centred.min(0)) and np.all(cdraw <= centred.max(0))
    # D and E follow the wrench: the learned ω ≈ −2 τ_xy
    np.testing.assert_allclose(s["E"](probe, rng)[:2], [-0.2, 0.1], atol=0.03)
    d = np.array([s["D"](probe, rng) for _ in range(2000)])
    np.testing.assert_allclose(d.mean(0)[:2], [-0.2, 0.1], atol=0.03)
    with pytest.raises(ValueError, match="scheme D needs the GMM"):
        Scheme.fit("D", phi, omega)


@pytest.mark.parametrize("seed", [0])
def test_the_simulated_teacher_guides_a_perturbed_peg_in(seed):
    from insertctl.controller.params import TeacherParams
    from insertctl.episodes.collaborative import Rates, demonstration, perturbed_by
    from insertctl.episodes.params import CollaborativeParams
    from tests.test_impedance import DT, steel_pair

    with BulletClient() as c:
        scene = steel_pair(c)
        orn = perturbed_by(scene, math.radians(12), math.radians(-8))
        out = demonstration(
            scene, orn, TeacherParams(), np.random.default_rng([1, seed]),
            CollaborativeParams(), Rates.of(DT, 100),
        )  # fmt: skip
    assert out.found and out.inserted
    data = np.array(out.rows)
    assert data.shape[1] == 13 and len(data) > 50  # t, φ, ω and the axis error e
    assert np.all(np.diff(data[:, 0]) == pytest.approx(0.01, abs=1e-9))  # 100 Hz
    assert np.abs(data[:, 7:9]).max() > math.radians(1)  # the teacher turned the peg
    # towards the hole's axis: ω along e while the peg is tilted
    from insertctl.report.collaborative import aim_cos

    frame = pd.DataFrame(data[:, 7:13], columns=["w_x_rad_s", "w_y_rad_s", "w_z_rad_s", "e_x_rad", "e_y_rad", "e_z_rad"])  # fmt: skip
    assert aim_cos(frame) > 0.2  # (ω also holds the peg's wobble and its spin about z)


def test_the_axis_oracle_turns_the_reference_towards_the_hole_axis():
    """ω̂ = k·e: for a peg tilted 10° about x (its tip, pointing down, swung towards +y), e
    turns it back about −x, at k times the angle."""
    import math

    from insertctl.controller.orientation import AxisOracle
    from insertctl.episodes.collaborative import axis_error

    tilt = math.radians(10)
    axis = np.array([0.0, math.sin(tilt), -math.cos(tilt)])  # about +x by 10° from (0, 0, -1)
    e = axis_error(axis)
    np.testing.assert_allclose(e, [-tilt, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(AxisOracle(2.0)(np.zeros(6), None, e), [-2 * tilt, 0, 0])


def test_the_learned_map_turns_a_tilted_peg_back_towards_the_hole_axis():
    """Fig. 1's teacher grasps the robot above the sensor, so φ is the contact's: the GMM over
    (φ, ω) of demonstrations tilted about +x and about −x regresses, from the wrenches of
    each, ω̂ about x of the sign that turns that peg back (−x for a +x tilt)."""
    from insertctl.controller.params import TeacherParams
    from insertctl.episodes.collaborative import Rates, demonstration, perturbed_by
    from insertctl.episodes.params import CollaborativeParams
    from insertctl.model.gmm import OMEGA, PHI, fit_gmm
    from insertctl.model.params import GMMParams
    from tests.test_impedance import DT, steel_pair

    rows, side = [], []
    for sign in (1.0, -1.0):
        for seed in (0, 1):
            with BulletClient() as c:
                scene = steel_pair(c)
                orn = perturbed_by(scene, sign * math.radians(10), 0.0)
                out = demonstration(
                    scene, orn, TeacherParams(), np.random.default_rng([2, seed]),
                    CollaborativeParams(), Rates.of(DT, 100),
                )  # fmt: skip
            assert out.inserted
            tilted = np.array(out.rows)[: len(out.rows) // 2, 1:10]  # while still tilted
            rows.append(tilted)
            side += [sign] * len(tilted)
    data = np.concatenate(rows)
    frame = pd.DataFrame(data, columns=PHI + OMEGA)
    frame["object_name"], frame["episode_id"] = "steel_peg", np.repeat(np.arange(4), [len(r) for r in rows])  # fmt: skip
    model = fit_gmm(frame, GMMParams(k_max=4, completed_only=False))
    gmr = Scheme.from_model("E", model)
    side = np.array(side)
    omega_x = np.array([gmr(phi, None)[0] for phi in data[:, :6]])
    assert np.median(omega_x[side > 0]) < 0 < np.median(omega_x[side < 0])


def test_the_held_point_reference_keeps_that_point_of_the_peg_at_its_x_y():
    """set_held_reference: the flange reference is the held point's, up the reference axis."""
    import pybullet

    from insertctl.scene.arm_scene import PegOnArm

    class Arm:
        def set_reference(self, pos, orn):
            self.pos = pos

    scene = PegOnArm.__new__(PegOnArm)  # the geometry alone: no simulation
    scene.client, scene.arm, scene.length = pybullet, Arm(), 0.1

    tilt = math.radians(20)  # the peg's axis (tip-wards) turned about x from straight down
    orn = pybullet.getQuaternionFromEuler([math.pi + tilt, 0, 0])
    axis = np.array(pybullet.getMatrixFromQuaternion(orn))[[2, 5, 8]]
    for held in (0.0, 0.05, 0.1):
        scene.set_held_reference([0.3, 0.2], held, 0.25, orn)
        tip = scene.arm.pos + scene.length * axis  # the tip's reference under this flange's
        point = tip - held * axis
        np.testing.assert_allclose(point[:2], [0.3, 0.2], atol=1e-12)
        assert tip[2] == pytest.approx(0.25)
    assert scene.held_m(None) == scene.held_m(500) == 0.1


def test_the_lowest_point_of_a_tilted_end_face_is_on_its_rim_below_the_tip():
    import types

    from insertctl.episodes import collaborative as C

    tilt = math.radians(20)
    axis = np.array([0.0, math.sin(tilt), -math.cos(tilt)])  # the tip swung towards +y
    scene = types.SimpleNamespace(radius=0.008, peg_margin=0.0)
    orig = C.tip_and_axis
    C.tip_and_axis = lambda s: (np.zeros(3), axis)
    try:
        low = C.lowest_point(scene)
    finally:
        C.tip_and_axis = orig
    # in the end face's plane (⟂ the axis), 8 mm from the tip, 8·sin 20° mm below it
    assert abs(low @ axis) < 1e-12 and np.linalg.norm(low) == pytest.approx(0.008)
    # on the side the peg leans from: its top is at −y, the end face's low edge too
    assert low[2] == pytest.approx(-0.008 * math.sin(tilt)) and low[1] < 0


def test_found_means_part_of_the_end_face_is_below_the_top_inside_the_hole(monkeypatch):
    """The ground truth of a find, on Bullet's cylinder (its edges rounded by its margin)."""
    import types

    from insertctl.episodes import collaborative as C

    r, m, hole_r = 0.008, 0.001, 0.00802
    tilt = math.radians(20)
    tilted = np.array([0.0, math.sin(tilt), -math.cos(tilt)])  # its low edge towards −y
    # the lowest point: the core's rim (radius r − m, m up the axis from the tip), m below it
    drop = (r - m) * math.sin(tilt) + m * (1 - math.cos(tilt))  # tip height over it

    def scene(axis, tip):
        pose = (np.asarray(tip, dtype=float), np.asarray(axis, dtype=float))
        monkeypatch.setattr(C, "tip_and_axis", lambda s: pose)
        return types.SimpleNamespace(
            radius=r, peg_margin=m, hole_xy=np.zeros(2), hole_radius=hole_r, top_z=0.0
        )

    down = [0.0, 0.0, -1.0]
    assert C.end_face_in_hole(scene(down, [0, 0, -0.001]))  # upright, 1 mm in
    assert not C.end_face_in_hole(scene(down, [0.02, 0, -0.0001]))  # beside the hole, sunk
    assert not C.end_face_in_hole(scene(down, [0, 0, 0.0005]))  # over it, not in
    # resting flat across the rim, sunk 10 µm into the board as a contact does: not in
    assert not C.end_face_in_hole(scene(down, [0.012, 0, -1e-5]))
    # tilted, the low edge 2 mm into the hole, 4 mm inside its wall: in
    low_y = -(r - m) * math.cos(tilt) - m * math.sin(tilt)  # the lowest point's y from the tip
    assert C.end_face_in_hole(scene(tilted, [0, -0.004 - low_y, drop - 0.002]))
    # the same pose with the low edge 0.5 mm beyond the rim, resting on the top: not in
    assert not C.end_face_in_hole(scene(tilted, [0, -hole_r - 0.0005 - low_y, drop + 1e-6]))
    low = C.lowest_point(scene(tilted, [0, 0, 0]))
    assert low[2] == pytest.approx(-drop) and low[1] == pytest.approx(low_y)


def test_a_transient_confirms_the_hole_only_where_the_end_face_then_sinks():
    """confirm_mm: a sideways transient holds the spiral where it was felt; the end face's
    lowest point sinking confirm_mm below the surface finds the hole, else the spiral goes on
    from where it paused, deaf to transients for confirm_s; null: the transient finds it."""
    from insertctl.controller.spiral import SpiralParams, SpiralSearch

    def run(params, sink_at: float | None):
        s = SpiralSearch(params, [0.0, 0.0, 0.1], 400.0)
        dt, t, paused = 0.01, 0.0, []
        while s.phase not in ("found", "timeout") and t < 10:
            touching = t > 0.05
            fz = -3.0 if touching else 0.0
            fxy = 3.0 if 1.0 < t < 1.2 or 3.0 < t < 3.2 else 0.2  # two rims
            z = s.surface_z - (0.0005 if sink_at is not None and t > sink_at else 0.0)
            ref = s.reference(t, [fxy, 0.0, fz], z if touching else 0.05)
            if s.phase == "confirm":
                paused.append(ref[:2].copy())
            t += dt
        return s, t, paused

    s, t, _ = run(SpiralParams(max_time_s=9.0), None)
    assert s.phase == "found" and t == pytest.approx(1.02, abs=0.02)  # the first rim
    confirm = SpiralParams(max_time_s=9.0, confirm_mm=0.3, confirm_s=0.5)
    s, t, paused = run(confirm, sink_at=3.3)
    assert s.phase == "found" and s.rejected == 1 and 3.3 < t < 3.6  # the second rim sank
    assert np.allclose(paused[0], paused[len(paused) // 3])  # held where it was felt
    s, _, _ = run(confirm, sink_at=None)
    assert s.phase == "timeout" and s.rejected == 2  # neither rim sank
