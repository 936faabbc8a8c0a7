"""A Model-O-like underactuated compliant hand (compliant-hand paper IV-A).

Three fingers, each a proximal and a distal link on spring-loaded revolute joints, with one
tendon per finger running over a pulley at each joint. The tendon tension T gives each joint
the torque

    tau_j = r_j T - k_j (q_j - q0_j)          (tendon over pulley r_j, spring k_j, rest q0_j)

applied every physics step to all six finger joints in one batched TORQUE_CONTROL call. One
finger (the thumb) is fixed to the palm; the other two sit on palm joints about the vertical
axis, coupled to turn by the same angle the opposite way (the Model-O's pre-shape). The thumb
closes along +y of the palm, the two fingers along -y, side by side at x = +-spacing/2.

Grasp: with the object placed below the palm, the tendons pull to the set tension with gravity
off, then gravity comes on and the grasp settles. Only contact and gravity hold the object:
no constraint fixes it to the hand.

Chosen values (the paper gives none; Model-O public sources give the layout, one tendon
actuator per finger, one for the coupled spread, and the thumb fixed; not link lengths,
springs or pulleys): links 40 / 30 mm, springs 0.12 / 0.12 N·m/rad and pulleys 8 / 6 mm
(free closing at the grasp tension: about 75° / 55°), tendon 20 N per finger and a thumb
twice as strong, pad friction 2.0 (1.0 on the prints): with these the hand holds the training
objects still under gravity. Under repeated presses this layout does not yet hold well: the
object turns about the palm's x axis (the thumb's fingertip goes up while the two fingers'
go down) and is dropped in many episodes; the hold rate is measured, not assumed (README).
`gap_mm` (object top below the palm) makes the grasp a fingertip grasp, where a press can
tilt the object; 0 seats it on the palm.
"""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field

from insertctl.units import deg_to_rad, g_to_kg, mm_to_m

N_FINGERS = 3
FINGER_NAMES = ("thumb", "finger_a", "finger_b")


class ModelOParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    mass_g: float = Field(
        300.0, gt=0, description="Palm mass (servos, frame), carried by the F/T sensor."
    )
    palm_size_mm: float = Field(90.0, gt=0, description="Palm side length.")
    palm_height_mm: float = Field(
        20.0, gt=0, description="Palm thickness, flange to palm underside."
    )
    base_radius_mm: float = Field(
        30.0, gt=0, description="Finger bases from the palm centre along the closing axis (y)."
    )
    spacing_mm: float = Field(
        30.0, ge=0, description="x distance between the two coupled fingers' bases."
    )
    spread_deg: float = Field(
        0.0,
        ge=-45,
        le=45,
        description="Pre-shape: the two coupled fingers turn by +-this about the vertical (0: side by side, opposite the thumb).",
    )
    proximal_mm: float = Field(40.0, gt=0, description="Proximal link length.")
    distal_mm: float = Field(30.0, gt=0, description="Distal link length.")
    finger_width_mm: float = Field(14.0, gt=0, description="Link width (along the joint axis).")
    finger_thickness_mm: float = Field(8.0, gt=0, description="Link thickness.")
    link_mass_g: float = Field(15.0, gt=0, description="Mass of each finger link.")
    spring_nm_rad: tuple[float, float] = Field(
        (0.12, 0.12), description="Joint spring stiffness k, proximal and distal."
    )
    rest_deg: tuple[float, float] = Field(
        (0.0, 0.0),
        description="Spring rest angles q0, proximal and distal (negative opens the finger).",
    )
    pulley_mm: tuple[float, float] = Field(
        (8.0, 6.0), description="Tendon moment arms r (pulley radii), proximal and distal."
    )
    joint_limits_deg: tuple[float, float] = Field(
        (-30.0, 110.0), description="Lower and upper limit of every finger joint."
    )
    tendon_force_n: float = Field(
        20.0, ge=0, description="Tendon tension of the grasp, each of the two coupled fingers."
    )
    thumb_tension_ratio: float = Field(
        2.0,
        gt=0,
        le=4,
        description="A stronger thumb: its tension and springs are a finger's times this, so it closes as a finger does with the force of two, which it opposes (its own actuator, as on the Model-O).",
    )
    friction: float = Field(
        2.0,
        gt=0,
        le=3,
        description="Finger pad lateral friction (Bullet multiplies it with the object's: 2.0 on a 0.5 print gives 1.0, rubber on PLA).",
    )
    gap_mm: float = Field(
        15.0,
        ge=0,
        description="Object top below the palm underside when grasped (0: seated on the palm).",
    )
    drop_mm: float = Field(
        25.0,
        gt=0,
        description="The object counts as dropped once it is this far from where the grasp put it, in the palm frame.",
    )
    close_s: float = Field(0.3, gt=0, description="Tendon ramp to the grasp tension, gravity off.")
    settle_s: float = Field(1.0, ge=0, description="Settling under gravity after closing.")


class ModelO:
    """The hand's bodies and tendon actuation; built into each fresh Bullet world."""

    def __init__(self, params: ModelOParams) -> None:
        p = self.params = params
        self.palm_mass = g_to_kg(p.mass_g)
        self.mass = self.palm_mass + 2 * N_FINGERS * g_to_kg(p.link_mass_g) + 2 * g_to_kg(5.0)
        self.height = mm_to_m(p.palm_height_mm)
        self.gap = mm_to_m(p.gap_mm)
        self.drop_distance = mm_to_m(p.drop_mm)
        scale = [p.thumb_tension_ratio, 1.0, 1.0]
        self.k = [p.spring_nm_rad[i % 2] * scale[i // 2] for i in range(2 * N_FINGERS)]
        self.q0 = [deg_to_rad(p.rest_deg[i % 2]) for i in range(2 * N_FINGERS)]
        self.r = [mm_to_m(p.pulley_mm[i % 2]) for i in range(2 * N_FINGERS)]
        # joint indices: thumb 0, 1; spread a 2; finger a 3, 4; spread b 5; finger b 6, 7
        self.finger_joints = [0, 1, 3, 4, 6, 7]
        self.spread_joints = [2, 5]
        self.tension = [0.0] * N_FINGERS
        # r_j T_f per joint, refreshed when a tension changes; the spring part per step
        self._drive = [0.0] * (2 * N_FINGERS)
        self._rest_torque = [self.k[j] * self.q0[j] for j in range(2 * N_FINGERS)]

    @property
    def flange_to_grasp(self) -> float:
        return self.height + self.gap

    @property
    def flange_in_palm(self) -> list[float]:
        return [0.0, 0.0, self.height / 2]

    # ---- building ----------------------------------------------------------------------
    def build(self, client, flange_pos, flange_orn) -> int:
        p = self.params
        c = client
        half = mm_to_m(p.palm_size_mm) / 2
        palm_shape = c.createCollisionShape(c.GEOM_BOX, halfExtents=[half, half, self.height / 2])
        w, t = mm_to_m(p.finger_width_mm), mm_to_m(p.finger_thickness_mm)
        lengths = (mm_to_m(p.proximal_mm), mm_to_m(p.distal_mm))
        # box links: capsules (one smooth fingertip point) let a cylinder roll out of the
        # grasp in prototypes, boxes held it
        shapes = [
            c.createCollisionShape(
                c.GEOM_BOX, halfExtents=[w / 2, t / 2, L / 2], collisionFramePosition=[0, 0, -L / 2]
            )
            for L in lengths
        ]
        hub = c.createCollisionShape(c.GEOM_SPHERE, radius=0.002)
        R, d, z = mm_to_m(p.base_radius_mm), mm_to_m(p.spacing_mm) / 2, -self.height / 2
        m_link, m_hub = g_to_kg(p.link_mass_g), g_to_kg(5.0)
        yaw_in = c.getQuaternionFromEuler([0, 0, math.pi])
        ident = [0, 0, 0, 1]
        masses, cols, pos, orn, inert, parents, types, axes = [], [], [], [], [], [], [], []

        def link(mass, shape, at, o, com, parent, jtype, axis):
            masses.append(mass)
            cols.append(shape)
            pos.append(at)
            orn.append(o)
            inert.append(com)
            parents.append(parent)
            types.append(jtype)
            axes.append(axis)
            return len(masses)  # 1-based index as createMultiBody's parents count links

        def finger(base_parent, at, o):
            prox = link(
                m_link,
                shapes[0],
                at,
                o,
                [0, 0, -lengths[0] / 2],
                base_parent,
                c.JOINT_REVOLUTE,
                [1, 0, 0],
            )
            # joint positions are given in the parent's link (joint) frame
            link(
                m_link,
                shapes[1],
                [0, 0, -lengths[0]],
                ident,
                [0, 0, -lengths[1] / 2],
                prox,
                c.JOINT_REVOLUTE,
                [1, 0, 0],
            )

        finger(0, [0, -R, z], ident)
        for x in (d, -d):
            hub_index = link(
                m_hub, hub, [x, R, z], yaw_in, [0, 0, 0], 0, c.JOINT_REVOLUTE, [0, 0, 1]
            )
            finger(hub_index, [0, 0, 0], ident)
        center = c.multiplyTransforms(flange_pos, flange_orn, [0, 0, -self.height / 2], ident)[0]
        body = c.createMultiBody(
            baseMass=self.palm_mass,
            baseCollisionShapeIndex=palm_shape,
            basePosition=center,
            baseOrientation=flange_orn,
            linkMasses=masses,
            linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=[-1] * len(masses),
            linkPositions=pos,
            linkOrientations=orn,
            linkInertialFramePositions=inert,
            linkInertialFrameOrientations=[ident] * len(masses),
            linkParentIndices=parents,
            linkJointTypes=types,
            linkJointAxis=axes,
        )
        self.body = self.palm = body
        lo, hi = (deg_to_rad(v) for v in p.joint_limits_deg)
        for j in self.finger_joints:
            c.changeDynamics(
                body, j, jointLowerLimit=lo, jointUpperLimit=hi, lateralFriction=p.friction
            )
        spread = deg_to_rad(p.spread_deg)
        for j, sign in zip(self.spread_joints, (1.0, -1.0), strict=True):
            c.resetJointState(body, j, sign * spread)
        for j, q0 in zip(self.finger_joints, self.q0, strict=True):
            c.resetJointState(body, j, q0)
        # Bullet's default velocity motors would hold every joint: off for the finger joints,
        # stiff position motors for the coupled spread (its servo holds the pre-shape)
        c.setJointMotorControlArray(
            body, self.finger_joints, c.VELOCITY_CONTROL, forces=[0.0] * len(self.finger_joints)
        )
        c.setJointMotorControlArray(
            body,
            self.spread_joints,
            c.POSITION_CONTROL,
            targetPositions=[spread, -spread],
            forces=[5.0, 5.0],
        )
        self.set_tension([0.0] * N_FINGERS)
        return body

    # ---- actuation ----------------------------------------------------------------------
    def set_tension(self, tensions) -> None:
        """Tendon tension per finger (N), held until changed."""
        self.tension = [float(v) for v in tensions]
        self._drive = [self.r[j] * self.tension[j // 2] for j in range(2 * N_FINGERS)]

    def grasp_tension(self) -> list[float]:
        t = self.params.tendon_force_n
        return [t * self.params.thumb_tension_ratio, t, t]

    def actuate(self, client) -> None:
        """Tendon and spring torques on the six finger joints: one read, one batched write.
        Bullet clears applied torques after each step, so this runs before every step."""
        states = client.getJointStates(self.body, self.finger_joints)
        k, drive, rest = self.k, self._drive, self._rest_torque
        tau = [drive[j] + rest[j] - k[j] * states[j][0] for j in range(6)]
        client.setJointMotorControlArray(
            self.body, self.finger_joints, client.TORQUE_CONTROL, forces=tau
        )

    def joint_angles(self, client) -> list[float]:
        return [s[0] for s in client.getJointStates(self.body, self.finger_joints)]

    # ---- grasp --------------------------------------------------------------------------
    def grasp(self, client, obj: int, obj_com_local, obj_in_grasp_pos, obj_in_grasp_orn) -> None:
        """Nothing fixes the object: the fingers close on it once the wrist holds the palm
        (`close`)."""
        self.obj = obj

    def close(self, scene) -> None:
        """Ramp the tendons to the grasp tension while the object stands in a fixture (held
        where it was placed, as when it is picked from a jig), then let go of it and settle
        under gravity: from then on only the fingers' contacts hold it."""
        c = scene.client
        pos, orn = c.getBasePositionAndOrientation(self.obj)
        jig = c.createConstraint(
            self.obj,
            -1,
            -1,
            -1,
            c.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            pos,
            childFrameOrientation=orn,
        )
        n_close = max(1, round(self.params.close_s / scene.dt))
        n_settle = round(self.params.settle_s / scene.dt)
        grasp = self.grasp_tension()
        for i in range(n_close):
            self.set_tension([t * (i + 1) / n_close for t in grasp])
            scene.step_hand()
        c.removeConstraint(jig)
        for _ in range(n_settle):
            scene.step_hand()

    def contacts(self, client) -> dict:
        """Contact count per finger link with the object (diagnostics and tests)."""
        out = {}
        for j in self.finger_joints:
            out[j] = len(client.getContactPoints(self.body, self.obj, j, -1))
        return out
