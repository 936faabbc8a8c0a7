"""A WSG-32-like parallel gripper, the hand of the tactile paper (Sec. III-B, V-A): two coupled
prismatic fingers closing along the palm's x axis under a force limit, holding a box peg by
friction, with a GelSight-like pad on each finger (`insertctl.scene.tactile`).

After a grasp the physics says where the peg sits between the pads; `pad_views` gives each
pad's view of the peg's face: the offset and rotation in the pad's plane and the pad's normal
force, from which `GelSight` makes the images. The labels of a tactile dataset are this
physics-reported pose, never the commanded one.

Frames: the palm frame's x axis is the closing direction (finger 0 at −x, finger 1 at +x), y
horizontal along the pads, z up (the peg's axis when grasped upright). A pad's frame has u and
v in the pad's plane and its normal towards the peg, right-handed: finger 0 (normal +x) has u
along the palm's y, finger 1 (normal −x) along −y; v is the palm's z for both. The in-hand
displacement (dx, dz, dθ) of the paper is the peg's centre moved by dx along y and dz along z
from the centred grasp, turned by dθ about x.

Pitfall (measured): at 50 solver iterations a 20 N squeeze ejects a 25 g box peg from box
fingers at 240 Hz; 150 iterations (or 1 kHz) hold it within 0.05 mm with a fixed palm. A palm
carried by the wrist's constraint needs 300: at 150 the peg creeps round the closing axis
(9° during a 100 mm/s lift, out of the hand at 10 mm/s). Keep the palm clear of the
peg's top: an overlap there pushes the peg out of the grasp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

PALM_HALF_M = (0.03, 0.015, 0.01)


class ParallelGripperParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    stroke_mm: float = Field(34.0, gt=0, le=200, description="Largest opening between the pads.")
    grip_force_n: float = Field(20.0, gt=0, le=200, description="Squeeze (force limit per finger).")
    finger_speed_mm_s: float = Field(40.0, gt=0, description="Closing speed.")
    finger_mass_g: float = Field(60.0, gt=0, description="Mass of each finger.")
    finger_friction: float = Field(1.0, gt=0, le=2, description="Pad friction (gel on plastic).")
    finger_length_mm: float = Field(
        50.0, gt=0, description="From the palm's underside down to the pads' centres."
    )
    pad_width_mm: float = Field(18.6, gt=0, description="Pad extent along the palm's y.")
    pad_height_mm: float = Field(14.3, gt=0, description="Pad extent along the palm's z.")
    finger_thickness_mm: float = Field(8.0, gt=0, description="Finger size along x.")


@dataclass(frozen=True)
class PadView:
    u_mm: float  # the face's centre in the pad frame
    v_mm: float
    theta_rad: float  # the face's rotation about the pad's normal
    normal_force_n: float


class ParallelGripper:
    """Palm and two fingers as one multibody: a fixed palm (`palm_mass` 0), or one that a
    floating wrist carries (`insertctl.scene.robot.FloatingWrist`)."""

    def __init__(
        self, client, params: ParallelGripperParams, palm_pos, palm_orn=(0, 0, 0, 1), palm_mass=0.0
    ):
        self.c, self.p = client, params
        mm = 1e-3
        half = [params.finger_thickness_mm / 2 * mm, params.pad_width_mm / 2 * mm,
                params.pad_height_mm / 2 * mm]  # fmt: skip
        palm = client.createCollisionShape(client.GEOM_BOX, halfExtents=list(PALM_HALF_M))
        finger = client.createCollisionShape(client.GEOM_BOX, halfExtents=half)
        open_half = params.stroke_mm / 2 * mm + half[0]
        drop = -(PALM_HALF_M[2] + params.finger_length_mm * mm)
        self.pad_depth_m = -drop  # palm centre to the pads' centres
        self.body = client.createMultiBody(
            baseMass=palm_mass, baseCollisionShapeIndex=palm, basePosition=list(palm_pos),
            baseOrientation=list(palm_orn),
            linkMasses=[params.finger_mass_g * mm] * 2,
            linkCollisionShapeIndices=[finger, finger], linkVisualShapeIndices=[-1, -1],
            linkPositions=[[-open_half, 0, drop], [open_half, 0, drop]],
            linkOrientations=[[0, 0, 0, 1]] * 2,
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0], linkJointTypes=[client.JOINT_PRISMATIC] * 2,
            linkJointAxis=[[1, 0, 0], [-1, 0, 0]],  # a positive joint value closes either
        )  # fmt: skip
        for link in (0, 1):
            client.changeDynamics(self.body, link, lateralFriction=params.finger_friction)
        # coupled fingers, as a WSG's drive couples them: they close symmetrically
        gear = client.createConstraint(
            self.body, 0, self.body, 1, client.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0]
        )
        client.changeConstraint(gear, gearRatio=-1, maxForce=5 * params.grip_force_n, erp=0.2)
        self.drive(0.0)

    def drive(self, closed_m: float, force_n: float | None = None) -> None:
        """Each finger towards `closed_m` closed (0: open), pushing with at most `force_n`
        (default: the grip force)."""
        for joint in (0, 1):
            self.c.setJointMotorControl2(
                self.body, joint, self.c.POSITION_CONTROL, targetPosition=closed_m,
                force=force_n or self.p.grip_force_n, maxVelocity=self.p.finger_speed_mm_s * 1e-3,
            )  # fmt: skip

    def close(self, force_n: float | None = None) -> None:
        """Squeeze: the target is fully closed, so the fingers stop on the peg and press it with
        the grip force (or `force_n`)."""
        self.drive(self.p.stroke_mm / 2 * 1e-3, force_n)

    def open(self) -> None:
        self.drive(0.0)

    def pad_views(self, peg: int) -> list[PadView]:
        """Each pad's view of the peg: the peg's centre projected on the pad's plane, in the pad
        frame; the peg's rotation about the pad's normal; the pad's normal force from its
        contact points with the peg."""
        c = self.c
        peg_pos, peg_orn = c.getBasePositionAndOrientation(peg)
        peg_rot = np.array(c.getMatrixFromQuaternion(peg_orn)).reshape(3, 3)
        views = []
        for link, sign in ((0, 1.0), (1, -1.0)):
            ls = c.getLinkState(self.body, link, computeForwardKinematics=1)
            pad_rot = np.array(c.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
            rel = pad_rot.T @ (np.asarray(peg_pos) - np.asarray(ls[4]))
            z_axis = pad_rot.T @ peg_rot[:, 2]  # the peg's axis in the finger frame
            theta = math.atan2(-z_axis[1], z_axis[2])  # a turn about x
            force = sum(pt[9] for pt in c.getContactPoints(self.body, peg, link, -1))
            views.append(PadView(sign * rel[1] * 1e3, rel[2] * 1e3, sign * theta, force))
        return views
