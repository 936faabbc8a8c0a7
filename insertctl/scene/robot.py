"""Robots. `floating` is a wrist flange moved in Cartesian space by a force-limited constraint,
standing for the arm. The URDF arms bundled with pybullet load by name for later issues."""

from __future__ import annotations

from typing import Protocol

from pydantic import BaseModel, ConfigDict, Field

from insertctl.later import added_later


class CartesianWrist(Protocol):
    """A robot whose wrist goes where it is told under a force limit (capability
    `cartesian_wrist`): what the glance scene and the tactile insertion rig call. Built as
    `cls(params)`, its params with `free_space_force_n` and `move_speed_mm_s`."""

    params: BaseModel
    constraint: int  # its reaction is what the wrist F/T sensor reads

    def attach(self, client, palm: int, flange_in_palm, flange_pos, flange_orn) -> int: ...

    def command(self, pos, orn, max_force: float) -> None: ...


class FloatingParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    free_space_force_n: float = Field(
        200.0, gt=0, description="Constraint force limit while moving in free space."
    )
    move_speed_mm_s: float = Field(
        50.0, gt=0, description="Cartesian speed of moves between glances."
    )
    settle_mm: float | None = added_later(
        None,
        gt=0,
        description="A move between glances ends once the wrist is within this distance of "
        "its goal (and within settle_deg of its yaw), the goal held meanwhile for at most "
        "settle_max_s; null: it ends with its ramp, the wrist behind (0.5 mm at 50 mm/s, half "
        "of a yaw turn made on the spot).",
    )
    settle_deg: float = added_later(0.01, gt=0, description="The yaw's share of settle_mm.")
    settle_max_s: float = added_later(
        1.0, gt=0, description="The longest a move waits to settle (then it goes on)."
    )


class FloatingWrist(CartesianWrist):
    """Holds the palm with a JOINT_FIXED constraint to the world.

    The constraint row forces are limited to `max_force`: pushing a target below a surface
    therefore presses with a known force (weight + max_force), which is how glances control
    contact force. `getConstraintState` gives the reaction, read by the F/T sensor.
    """

    def __init__(self, params: FloatingParams) -> None:
        self.params = params

    def attach(self, client, palm: int, flange_in_palm, flange_pos, flange_orn) -> int:
        self.client = client
        self.constraint = client.createConstraint(
            palm,
            -1,
            -1,
            -1,
            client.JOINT_FIXED,
            [0, 0, 0],
            list(flange_in_palm),
            list(flange_pos),
        )
        self.command(flange_pos, flange_orn, self.params.free_space_force_n)
        return self.constraint

    def command(self, pos, orn, max_force: float) -> None:
        self.client.changeConstraint(
            self.constraint, jointChildPivot=pos, jointChildFrameOrientation=orn, maxForce=max_force
        )


ARM_URDFS = {"kuka_iiwa": "kuka_iiwa/model.urdf", "franka_panda": "franka_panda/panda.urdf"}


def load_arm(client, name: str) -> int:
    """Load a bundled arm with a fixed base at the origin; returns the body id."""
    import pybullet_data

    client.setAdditionalSearchPath(pybullet_data.getDataPath())
    return client.loadURDF(ARM_URDFS[name], useFixedBase=True)
