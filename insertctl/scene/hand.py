"""Hands. A hand is built below the wrist flange and holds the object.

Frames: the flange is the wrist point the robot drives; the palm hangs below it; the grasp
point is the centre of the palm's underside, where the object's top face sits.
"""

from __future__ import annotations

from typing import Protocol

from pydantic import BaseModel, ConfigDict, Field

from insertctl.units import g_to_kg, mm_to_m


class Hand:
    """A hand that a glance scene carries on its wrist (capability `grasps`): every hook the
    scene calls, with the defaults of a hand that simply holds. A hand overrides what it does
    beyond that; its registry entry declares `grasps`, and `tendon` where it also implements
    `TendonHand`'s hooks."""

    mass: float  # kg carried by the wrist sensor besides the object
    palm: int  # body the robot drives
    # the object may move this far in the grasp (m) before the scene calls it dropped; None: a
    # hand that cannot drop it
    drop_distance: float | None = None
    # whether `actuate` runs before every physics step (a hand with joints to drive)
    actuated = False

    @property
    def flange_to_grasp(self) -> float:
        """Distance from the wrist flange down to the grasp point (m)."""
        raise NotImplementedError

    @property
    def flange_in_palm(self) -> list[float]:
        """The flange point in the driven body's centre-of-mass frame."""
        raise NotImplementedError

    def set_object(self, height: float) -> None:
        """Prepare the grasp for an object of this height (before `build`)."""

    def build(self, client, flange_pos, flange_orn) -> int:
        """Create the hand's bodies below the flange; return the body the robot drives."""
        raise NotImplementedError

    def grasp(self, client, obj: int, obj_com_local, obj_in_grasp_pos, obj_in_grasp_orn) -> None:
        """Take hold of the object, placed at `obj_in_grasp_*` relative to the grasp point."""
        raise NotImplementedError

    def close(self, scene) -> None:
        """Once the wrist holds the palm: close the fingers on the object (a hand whose
        `grasp` fixes the object does nothing)."""

    def actuate(self, client) -> None:
        """Drive the hand's joints for one physics step (called only where `actuated`)."""


class TendonHand(Hand):
    """A hand whose fingers are pulled by tendons (capability `tendon`): the hooks a glance
    that perturbs the fingers calls."""

    def grasp_tension(self) -> list[float]:
        """Each finger's tendon tension while it holds the object (N)."""
        raise NotImplementedError

    def perturb(self, extra) -> None:
        """Each finger's tendon pulled by `extra` beyond its grasp (N, + harder)."""
        raise NotImplementedError


class ParallelJaw(Protocol):
    """A two-finger gripper with a tactile pad on each finger (capabilities `parallel_jaw`,
    `tactile_pads`), as the tactile rigs build it: `cls(client, params, palm_pos, palm_orn,
    palm_mass)`, its params with `stroke_mm` (the widest peg it takes) and `grip_force_n`."""

    body: int  # palm (base) and the fingers (links 0 and 1)
    pad_depth_m: float  # palm centre down to the pads' centres

    def drive(self, closed_m: float, force_n: float | None = None) -> None: ...

    def close(self, force_n: float | None = None) -> None: ...

    def open(self) -> None: ...

    def pad_views(self, peg: int) -> list: ...


class RigidHolderParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    mass_g: float = Field(300.0, gt=0, description="Palm mass, carried by the F/T sensor.")
    palm_size_mm: float = Field(60.0, gt=0, description="Palm side length.")
    palm_height_mm: float = Field(20.0, gt=0, description="Palm thickness, flange to grasp point.")


class RigidHolder(Hand):
    """The object fixed to the palm by a stiff constraint: no in-hand motion."""

    def __init__(self, params: RigidHolderParams) -> None:
        self.mass = g_to_kg(params.mass_g)
        self.size = mm_to_m(params.palm_size_mm)
        self.height = mm_to_m(params.palm_height_mm)

    @property
    def flange_to_grasp(self) -> float:
        return self.height

    @property
    def flange_in_palm(self) -> list[float]:
        return [0.0, 0.0, self.height / 2]

    def build(self, client, flange_pos, flange_orn) -> int:
        shape = client.createCollisionShape(
            client.GEOM_BOX, halfExtents=[self.size / 2, self.size / 2, self.height / 2]
        )
        center = client.multiplyTransforms(
            flange_pos, flange_orn, [0, 0, -self.height / 2], [0, 0, 0, 1]
        )[0]
        self.palm = client.createMultiBody(
            baseMass=self.mass,
            baseCollisionShapeIndex=shape,
            basePosition=center,
            baseOrientation=flange_orn,
        )
        return self.palm

    def grasp(self, client, obj: int, obj_com_local, obj_in_grasp_pos, obj_in_grasp_orn) -> None:
        """Fix the object so its frame sits at `obj_in_grasp_*` relative to the grasp point.

        Bullet constraint frames are relative to each body's centre of mass: the palm's is its
        centre, the object's is `obj_com_local` in the object frame.
        """
        for link in range(-1, client.getNumJoints(obj)):
            client.setCollisionFilterPair(self.palm, obj, -1, link, 0)
        pos, orn = client.multiplyTransforms(
            [0, 0, -self.height / 2], [0, 0, 0, 1], obj_in_grasp_pos, obj_in_grasp_orn
        )
        self.constraint = client.createConstraint(
            self.palm,
            -1,
            obj,
            -1,
            client.JOINT_FIXED,
            [0, 0, 0],
            pos,
            [-c for c in obj_com_local],
            parentFrameOrientation=orn,
        )
        client.changeConstraint(self.constraint, maxForce=1e4)
