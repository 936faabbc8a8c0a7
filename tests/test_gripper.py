"""The parallel gripper: a grasp holds the peg, and the pads report where it sits."""

from __future__ import annotations

import math

import pytest

from insertctl.objects.library import PACKAGE_OBJECTS, load_library
from insertctl.scene.client import BulletClient
from insertctl.scene.gripper import ParallelGripper, ParallelGripperParams

PEG_M = load_library(PACKAGE_OBJECTS)["tactile_peg_m"]


def grasp(dx_mm: float, dz_mm: float, dtheta_deg: float, params=None, peg_spec=PEG_M):
    """A peg (M by default) placed at an in-hand displacement between the open fingers (weightless while they
    close), then held under gravity for 1 s: (its fall in mm, the pads' views, the peg's true
    displacement (dx, dz mm, dθ deg) from the centred grasp)."""
    params = params or ParallelGripperParams()
    with BulletClient() as c:
        c.setGravity(0, 0, 0)
        c.setTimeStep(1 / 240)
        c.setPhysicsEngineParameter(numSolverIterations=150)
        gripper = ParallelGripper(c, params, [0, 0, 0.3])
        half = peg_spec.shape.width_mm / 2e3
        shape = c.createCollisionShape(
            c.GEOM_BOX, halfExtents=[half, half, peg_spec.height_mm / 2e3]
        )
        centre = [0, dx_mm * 1e-3, 0.3 - gripper.pad_depth_m + dz_mm * 1e-3]
        orn = c.getQuaternionFromEuler([math.radians(dtheta_deg), 0, 0])
        peg = c.createMultiBody(
            peg_spec.mass_g * 1e-3, shape, basePosition=centre, baseOrientation=orn
        )
        c.changeDynamics(peg, -1, lateralFriction=peg_spec.friction)
        gripper.close()
        for _ in range(240):
            c.stepSimulation()
        c.setGravity(0, 0, -9.81)
        z0 = c.getBasePositionAndOrientation(peg)[0][2]
        for _ in range(240):
            c.stepSimulation()
        pos, q = c.getBasePositionAndOrientation(peg)
        fall = (z0 - pos[2]) * 1e3
        rot = c.getMatrixFromQuaternion(q)  # row-major; the palm frame is the world's
        axis_turn = math.degrees(math.atan2(-rot[5], rot[8]))  # the peg's z axis about x
        true = (pos[1] * 1e3, (pos[2] - 0.3 + gripper.pad_depth_m) * 1e3, axis_turn)
        return fall, gripper.pad_views(peg), true


@pytest.mark.parametrize("dx,dz,dtheta", [(0, 0, 0), (3, -2, 20), (-4, 4, -40)])
def test_a_grasp_holds_the_peg_and_the_pads_see_its_displacement(dx, dz, dtheta):
    fall, (left, right), (tx, tz, ttheta) = grasp(dx, dz, dtheta)
    assert abs(fall) < 1.0  # held by friction under gravity
    # the pads report where the peg is (the label), which the squeeze moved a little
    assert (left.u_mm, left.v_mm) == pytest.approx((tx, tz), abs=1e-3)
    assert math.degrees(left.theta_rad) == pytest.approx(ttheta, abs=1e-3)
    assert (tx, tz) == pytest.approx((dx, dz), abs=1.0)  # near where it was placed
    assert ttheta == pytest.approx(dtheta, abs=2.5)
    # the pads face each other: mirrored u and θ, the same v
    assert (right.u_mm, right.v_mm) == pytest.approx((-left.u_mm, left.v_mm), abs=1e-6)
    assert right.theta_rad == pytest.approx(-left.theta_rad, abs=1e-9)
    for pad in (left, right):
        assert pad.normal_force_n == pytest.approx(20.0, rel=0.2)  # the grip force


def test_a_weak_grip_drops_the_peg():
    fall, _, _ = grasp(0, 0, 0, ParallelGripperParams(grip_force_n=0.1))
    assert fall > 5.0


def test_a_grasp_gives_pad_images_whose_groove_follows_the_peg_and_a_figure(tmp_path):
    import numpy as np

    from insertctl.report.tactile import sensor_images_figure
    from insertctl.scene.tactile import Face, GelSight, GelSightParams, pad_images
    from tests.test_tactile import _bar_centre

    sensor = GelSight(GelSightParams(noise_std=0.0))
    peg_l = load_library(PACKAGE_OBJECTS)["tactile_peg_l"]  # its face fills the pads
    face = Face.of(peg_l)
    rows, centres = [], []
    for dx in (-3.0, 3.0):
        _, views, _ = grasp(dx, 0.0, 0.0, peg_spec=peg_l)
        images = pad_images(sensor, face, views, None)
        assert all(not np.array_equal(im, sensor.background) for im in images)  # pressed
        centres.append(
            [_bar_centre(im, sensor.background, 0, sensor.u[0]) for im in images]
        )  # fmt: skip
        rows.append((views[0], *images))
    (l_minus, r_minus), (l_plus, r_plus) = centres
    assert l_plus - l_minus == pytest.approx(6.0, abs=0.5)  # pad 0 sees the peg move by +6 mm
    assert r_plus - r_minus == pytest.approx(-6.0, abs=0.5)  # pad 1, facing it, sees −6 mm
    sensor_images_figure(rows, tmp_path / "sensor_images.png")
    assert (tmp_path / "sensor_images.png").stat().st_size > 10_000
