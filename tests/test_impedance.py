"""The torque-controlled arm under Cartesian impedance (collaborative paper eqs. (5)–(6)): the
stiffness felt is the stiffness set, and compensation alone holds the arm still."""

from __future__ import annotations

import numpy as np
import pytest

from insertctl.scene.client import BulletClient
from insertctl.scene.impedance_arm import ImpedanceArm, ImpedanceParams, angle_axis

DT = 1 / 240


def settle(external, seconds: float, gains=None):
    """Flange displacement and rotation vector after `seconds` under an external wrench."""
    client = BulletClient()
    try:
        client.setGravity(0, 0, -9.81)
        client.setTimeStep(DT)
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
PEG_LENGTH_M, PEG_RADIUS_M, PEG_MASS_KG = 0.10, 0.01594 / 2, 0.157  # objects/steel_peg.yaml


def push_into_hole(tilt_deg: float, construction: str, seconds: float = 6.0) -> float:
    """Deepest insertion (mm) of the steel peg, held rigidly at the flange, its reference tilted
    by `tilt_deg` about x and lowered at 20 mm/s to 25 mm below the board top (about 10 N of
    push at k_p = 400 N/m once stalled)."""
    import math

    from insertctl.objects.spec import Cylinder
    from insertctl.scene.hole import HoleGeometry, create_board

    c = BulletClient()
    try:
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(DT)
        c.setPhysicsEngineParameter(numSolverIterations=50)
        arm = ImpedanceArm(c, ImpedanceParams())
        flange, down = arm.flange_pose()
        top = 0.30
        hole = HoleGeometry.for_shape(
            Cylinder(type="cylinder", diameter_mm=15.94), 0.04e-3, 0.12, 0.03, construction
        )
        board = create_board(c, hole)
        for b in board:
            c.resetBasePositionAndOrientation(b, [flange[0], flange[1], top], [0, 0, 0, 1])
        centre = c.multiplyTransforms(flange, down, [0, 0, PEG_LENGTH_M / 2], [0, 0, 0, 1])[0]
        shape = c.createCollisionShape(c.GEOM_CYLINDER, radius=PEG_RADIUS_M, height=PEG_LENGTH_M)
        peg = c.createMultiBody(PEG_MASS_KG, shape, basePosition=centre, baseOrientation=down)
        c.changeDynamics(peg, -1, lateralFriction=0.35, restitution=0.0)
        # the constraint's parent frame is the flange link's centre of mass, 0.02 m up its axis
        weld = c.createConstraint(
            arm.body,
            6,
            peg,
            -1,
            c.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0.025 + PEG_LENGTH_M / 2],
            [0, 0, 0],
        )
        c.changeConstraint(weld, maxForce=2000)
        for link in range(-1, 7):
            c.setCollisionFilterPair(arm.body, peg, link, -1, 0)
            for b in board:
                c.setCollisionFilterPair(arm.body, b, link, -1, 0)
        orn = c.multiplyTransforms(
            [0, 0, 0], c.getQuaternionFromEuler([math.radians(tilt_deg), 0, 0]), [0, 0, 0], down
        )[1]
        axis = np.array(c.getMatrixFromQuaternion(orn)).reshape(3, 3)[:, 2]
        deepest = -np.inf
        for k in range(int((1.0 + seconds) / DT)):
            t = max(0.0, k * DT - 1.0)  # one second to settle above the hole
            tip_z = max(top + 0.005 - 0.02 * t, top - 0.025)
            arm.set_reference(np.array([flange[0], flange[1], tip_z]) - PEG_LENGTH_M * axis, orn)
            arm.step()
            c.stepSimulation()
            pos, q = c.getBasePositionAndOrientation(peg)
            peg_axis = np.array(c.getMatrixFromQuaternion(q)).reshape(3, 3)[:, 2]
            deepest = max(deepest, top - (pos[2] + peg_axis[2] * PEG_LENGTH_M / 2))
        return deepest * 1e3
    finally:
        c.close()


def test_on_the_box_ring_an_aligned_peg_goes_in_and_a_tilted_one_stalls_at_the_rim():
    assert push_into_hole(0.0, "box_ring") > 20.0
    for tilt in (3.0, 5.0):
        assert push_into_hole(tilt, "box_ring") < 1.0, tilt
