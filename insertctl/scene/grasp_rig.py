"""The tactile paper's data rig (Sec. V-B): the parallel gripper held still, one peg at a time
placed between its open pads at an in-hand displacement, squeezed, then held under gravity;
the pads report where the peg ended up (`ParallelGripper.pad_views`).

Built once per worker: every object's peg is made at the start and parked away from the
gripper; a grasp resets the fingers and the chosen peg, so no body is created per grasp.
"""

from __future__ import annotations

import math

from insertctl import parts
from insertctl.scene.scene import configure_physics
from insertctl.units import GRAVITY

PALM_Z_M = 0.5
PARK_M = (1.0, 0.0, 0.1)  # where the pegs not in use wait, far from the pads


class GraspRig:
    def __init__(self, recipe, objects: dict, client) -> None:
        self.c = c = client
        self.recipe = recipe
        configure_physics(c, recipe.physics, recipe.physics.timestep_s)
        hand = recipe.scene.hand  # a parallel_jaw hand (`insertctl.scene.hand.ParallelJaw`)
        self.gripper = parts.HANDS.get(hand.name).load()(c, hand.params, [0, 0, PALM_Z_M])
        self.centre_z = PALM_Z_M - self.gripper.pad_depth_m  # the centred grasp's peg centre
        self.specs = objects
        self.pegs = {}
        for i, (name, spec) in enumerate(objects.items()):
            if spec.shape.type != "box":
                raise ValueError(f"{name}: the grasp rig holds box pegs only")
            half = [spec.shape.width_mm / 2e3, spec.shape.depth_mm / 2e3, spec.height_mm / 2e3]
            shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=half)
            park = [PARK_M[0] + 0.2 * i, PARK_M[1], PARK_M[2]]
            body = c.createMultiBody(spec.mass_g * 1e-3, shape, basePosition=park)
            c.changeDynamics(body, -1, lateralFriction=spec.friction, activationState=4)
            self.pegs[name] = (body, park)
        self.active: str | None = None

    def grasp(self, name: str, dx_mm: float, dz_mm: float, dtheta_deg: float, params):
        """Grasp peg `name` displaced by (dx, dz, dθ) from the centred grasp: the fingers open
        to `open_gap_mm` from its faces, close for `squeeze_steps` without gravity, then hold
        it under gravity for `hold_steps`. The pads' views after the hold."""
        c, g = self.c, self.gripper
        body, _ = self.pegs[name]
        if self.active not in (None, name):
            other, park = self.pegs[self.active]
            c.resetBasePositionAndOrientation(other, park, [0, 0, 0, 1])
            c.resetBaseVelocity(other, [0, 0, 0], [0, 0, 0])
        self.active = name
        spec = self.specs[name]
        orn = c.getQuaternionFromEuler([math.radians(dtheta_deg), 0, 0])
        pos = [0.0, dx_mm * 1e-3, self.centre_z + dz_mm * 1e-3]
        c.resetBasePositionAndOrientation(body, pos, orn)
        c.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0])
        start = (g.p.stroke_mm - spec.shape.width_mm) / 2e3 - params.open_gap_mm * 1e-3
        for joint in (0, 1):
            c.resetJointState(g.body, joint, max(0.0, start), 0.0)
        g.close()
        c.setGravity(0, 0, 0)
        for _ in range(params.squeeze_steps):
            c.stepSimulation()
        c.setGravity(0, 0, -GRAVITY)
        for _ in range(params.hold_steps):
            c.stepSimulation()
        return g.pad_views(body)

    def sim_time_s(self, grasps: int, params) -> float:
        """Simulated seconds of `grasps` grasps."""
        steps = params.squeeze_steps + params.hold_steps
        return round(grasps * steps * self.recipe.physics.timestep_s, 6)
