"""A Model-O-like underactuated compliant hand (compliant-hand paper IV-A).

Three fingers, each a proximal and a distal link on spring-loaded revolute joints, with one
tendon per finger running over a pulley at each joint. The tendon tension T_f gives each joint

    tau_j = r_j T_f - k_j (q_j - q0_j)          (pulley r_j, spring k_j, rest q0_j)

applied every physics step to all six finger joints in one batched TORQUE_CONTROL call. With
the default `servo` actuator each tendon's servo reels in until the grasp tension and then
holds its position: T_f = k_t (s_f - e_f(q)), e_f = sum_j r_j (q_j - q0_j), between slack and
the servo's limit, as the Model-O's position-controlled servos and elastic tendons do. One
finger (the thumb) is fixed to the palm; the other two sit on palm joints about the vertical,
turned by the same angle the opposite way (the Model-O's coupled pre-shape). The thumb closes
along +y of the palm, the two fingers along -y, at x = +-spacing/2.

Grasp: the object stands where the grasp puts it (in a jig) while the tendons reel in, the
pads frictionless while they slide over it; then the pads grip, the jig lets go, and the grasp
settles under gravity. From then on only contact and gravity hold the object.

Chosen values (the paper gives none; Model-O public sources give the layout, one tendon servo
per finger, one for the coupled spread, the thumb fixed; not link lengths, springs, pulleys or
tendons). They were found in this order, each step measured with seeded glance episodes:
- The object seated against the palm (`gap_mm` 0). Fingertip grasps far below the palm
  (15-50 mm) held the objects still, but every press slid them up into the hand by up to the
  gap: an underactuated finger curls under an upward fingertip load.
- Contacts above the object's centre of mass: fingertips that close near an object's bottom
  let it topple in the grasp. Links 32 / 26 mm reach about 53 mm; shorter objects are grasped
  lower (`tip_clearance_mm`), so the fingers stay off the board.
- A stiff servo-held tendon (k_t = 40 kN/m, 50 N per finger, a thumb twice as strong). With a
  constant tension (`force`) the grasp has no stiffness of its own: objects wandered and
  tilted 10-30° in the grasp. The stiff tendon needs a physics step of 1/480 s; the recipe
  check says so.
- A 20° pre-shape: with parallel pads a cylinder rolled along the finger pair and out.
- Springs 0.12 N·m/rad at rest 0°: stiffer return springs at that rest angle cancel the
  tendon's torque near the grasp posture and the object slips out (but see the distal springs
  at the end).
With these the hand holds the training objects under gravity with under 3° of tilt, and
through presses tilts them by a few degrees; it does not hold them through every episode of
15 glances (README: the hold rate measured).
- Later, with `python -m insertctl.bench.hold`: finger links of 70 g instead of 30 (mass
  scaling, a numerical device) bring the tendon's omega * dt from 1.0 to 0.7 at the same step,
  and the lost episodes of 15 glances fall from 13 in 100 to 5 (with a 2 mm contact
  threshold, `physics.contact_threshold_mm`). The rest were Bullet's solver: with 70 g links
  at 1/480 s, 25 / 35 / 50 solver iterations held 56 / 83 / 95 of the bench's 100 episodes
  and 80 held all. With 140 g links at 1/360 s (the tendon's omega * dt 0.64), 80 iterations
  held all 100 with finger perturbations but 97 with Table II's arm tilts and 96 with its
  vertical press; 120 iterations held all 100 with each, at 18-22 % more wall time, so Tables
  II-V's recipes set 140 g links, a 1/360 s step and 120 iterations (the hand study too; the
  iterations until their re-run on Dantzig). A 1/240 s step
  held at most 90 % of 30 episodes, with 280 g links and 200 iterations. An inextensible
  tendon (a Bullet gear constraint per finger, no stiffness limit on the step) held fewer:
  70-77 % of 30 episodes at 1/480 and 1/240 s. The default stays 30 g, the hand of the
  in-grasp tilt test: pressed beside the hole edge the object tilts and, released, comes back.
  With heavier links it mostly stays where the press left it. With 70 g (and 2 mm), in 10 of
  12 presses tried (the cuboid and the cylinder, 15-25 mm over the edge, 10 and 14 N) it ended
  more than half its tilt away from where it hung before. With the tables' hand and physics
  of then (140 g, 1/360 s, 120 iterations), after a first press on the board has seated the
  object, 10 N presses 16 and 20 mm over the edge tilted the five training objects by 0-2.6° (median
  1.04°), and none of the 10 came back by half its tilt (`python -m insertctl.bench.tilt`).
Every figure above was measured while each lift after a press began with a 185 N press (the
move started from the target below the surface, under the free-space force limit), which
pushed the object back against the palm every time. With that fixed, the tables' hand of then
held 76 of the hold bench's 100 episodes (the object sags and tilts glance by glance until it
falls out), and 4 of its 6 measurable edge-press tilts come back by half (README).
The hold bench's posture report then showed what this grasp is: with springs this soft the
tendon curls the distal joints onto their 110° limit (14 of the 15 over the five objects, the
last at 108°) before the fingertip meets the object, and the proximal joint is pushed open
(-12 to -24°), so the object hangs between three rigid hooks, touching their ends at one to
four points, with no compliance left in the distal joints. Measured on the bench's 100 episodes with lifts fixed (README): a distal spring of
0.4 N·m/rad at rest -30° keeps the grasped distal joints off their 110° limit (the rest angle
is the lower limit, where a slack finger's distal joint lies) and holds 97 %, but 32 of the
held episodes tip past 20° at some glance; pad torsional and rolling friction of 3 and 1 mm
(`pad_spin_mm`, `pad_roll_mm`, standing in for a soft pad's contact patch; 1.5 and 0.5 mm on
the objects' 0.5 friction) hold 89 %; both together hold all 100 (22 tipped) and were the
tables' hand until their re-run on Dantzig (and the hand study's until its re-run; the
defaults stay the first hand's, the tilt test's).
Run through all 15 glances of every episode (the bench no longer stops at the episodes' drift
bounds) it holds 99 with finger perturbations (27 tipped), 100 with Table II's vertical press
and 84 with arm tilts of 4° (52 tipped): the pressed object stays flat while the wrist turns
about it, so it turns in the grasp at every tilt; with tilts of 2° (Table II's since) all 100,
and 233 of Table II's own 240 collection episodes. With lifts fixed
the default hand's object, pressed beside the hole edge, no longer comes back when released
(the tilt test's return is an expected failure).
Most of that wall time was Bullet's 120 solver iterations (three quarters of a step, by its
profile timings). Bullet's Dantzig solver (`physics.solver`, with a global CFM of 1e-8 so that
a face's redundant contacts do not make its matrix singular) solves each step's normal,
friction and joint rows at once, but leaves torsional and rolling friction unsolved (the pads'
3 and 1 mm did nothing under it: the same trajectory to the last digit), so the hand of Tables
II-V and of the hand study has them no more (the recipe check refuses them with Dantzig).
With the distal springs alone
it held 100 / 99 / 100 of the hold bench's episodes with finger perturbations, the vertical
press and arm tilts, 1 / 1 / 5 tipped past 20° (code 58db9cd; Table III's recipe at c14c0c0,
on another machine, 99 with finger perturbations, none tipped). A 1/300 s step with it was 1.2x
faster again, but held 97 of 100 with arm tilts of 2° (12 tipped; 99 with finger perturbations,
100 with the vertical press: README, hold table); at 1/240 s glances ended early (objects lost):
neither adopted.
Every hand above had undamped joints, and its grasp was never at rest: hung out of contact,
Table III's hand rang in a sustained limit cycle of about 30 Hz (the proximal and distal joints
counter-rotating by about 2°, 3-8 rad/s RMS, the pads' normal forces swinging by a third),
with the servo-held tendon and with a constant tension alike, on Dantzig and on the
iterations, at half the step too; the ringing walked the object through the pads' friction
(the cuboid sank 2.3 mm in 2 s with no load), and this, not the friction itself, was the
creep the tilt bench's `hang` had measured. Joint damping of 0.002 N·m·s/rad
(`joint_damping_nms_rad`) stops it dead: the joints' RMS speed falls to 0.000 rad/s and no
object turns or sinks in 5 s of hanging (`python -m insertctl.bench.tilt`); the grasp is then
rigid below the pads' friction limit (an external torque of 0.1 N·m turned the cuboid by under
0.01°) and slides beyond it, so an edge press still leaves the object where it put it.
The pinch loads the fingers along their length, where the links are rigid; a real pad gives
there, shearing. Soft pads (`pad_shear_n_m`): each distal link carries its pad on a slide
along the link with a spring (and `pad_damping_ns_m`), an explicit force in the same batched
write, so that the pinched object turns elastically, its contacts moving along the fingers.
On Table III's hand at 700 N/m with 6 mm of travel (30 g pads, omega * dt 0.51 at 1/300 s),
not seated first, all 10 of the tilt bench's edge presses tilted the object (median 6.0°) and
all 10 came back by more than half; 30 of 30 hold-bench episodes held (none tipped). The
tables' recipes do not use them: in the hand study the tilting object's traces read worse.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from insertctl.later import added_later
from insertctl.scene.hand import TendonHand
from insertctl.units import deg_to_rad, g_to_kg, mm_to_m

# explicit viscous joint damping stays stable while c dt / I <= this, I the distal link's
# inertia about its joint: 30 g links at 1/480 s ran at 0.31 and blew up at 0.61, 140 g links
# at 1/360 s ran at 0.44 and blew up at 0.88 (throw-away grasps and hangs; the recipe check's
# test is in tests/test_physics.py)
DAMPING_DT_PER_INERTIA = 0.4
# the pads' explicit slide springs: omega * dt at most this (explicit springs go unstable
# towards 2, contact leaves less; as the tendon's 1.1)
PAD_OMEGA_DT = 1.0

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
        20.0, ge=0, description="x distance between the two coupled fingers' bases."
    )
    spread_deg: float = Field(
        20.0,
        ge=-45,
        le=45,
        description="Pre-shape: the two coupled fingers turn by +-this about the vertical, their pads forming a V that centres a round object (0: side by side and parallel, where a cylinder rolls along the pair and out).",
    )
    proximal_mm: float = Field(32.0, gt=0, description="Proximal link length.")
    distal_mm: float = Field(26.0, gt=0, description="Distal link length.")
    finger_width_mm: float = Field(14.0, gt=0, description="Link width (along the joint axis).")
    finger_thickness_mm: float = Field(8.0, gt=0, description="Link thickness.")
    link_mass_g: float = Field(
        30.0,
        gt=0,
        description="Mass of each finger link (the thumb's: times thumb_tension_ratio); with the tendon's stiffness it sets the fingers' natural frequency, which Bullet's step must resolve.",
    )
    spring_nm_rad: tuple[float, float] = Field(
        (0.12, 0.12),
        description="Joint spring stiffness k, proximal and distal (return springs: stiffer ones eat the grip, r T - k q).",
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
    actuator: Literal["servo", "force"] = Field(
        "servo",
        description="servo: each tendon's servo reels in until the grasp tension, then holds its position, the tendon's elasticity giving the tension (a Model-O's position-controlled servos); force: a constant tension (a current-controlled motor).",
    )
    tendon_force_n: float = Field(
        50.0, ge=0, description="Tendon tension of the grasp, each of the two coupled fingers."
    )
    tendon_stiffness_n_m: float = Field(
        40000.0,
        gt=0,
        description="servo: tendon stretch stiffness (line and its elastic mount); the grasp's stiffness against being opened is k_t r r^T in joint space.",
    )
    max_tension_n: float = Field(
        150.0, gt=0, description="servo: the servo's force limit, per coupled finger."
    )
    servo_speed_mm_s: float = Field(
        60.0, gt=0, description="servo: tendon reel-in speed while closing."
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
    pad_spin_mm: float = Field(
        0.0,
        ge=0,
        le=20,
        description="Finger pad torsional friction: each pad contact resists turning about its normal with up to this lever times its normal force (Bullet's spinning friction, multiplied, like `friction`, with the object's friction), as a soft pad's contact patch does; 0: a rigid point contact, which lets a pinched object pivot freely about the line between the thumb and the fingers.",
    )
    pad_roll_mm: float = Field(
        0.0,
        ge=0,
        le=20,
        description="Finger pad rolling friction: each pad contact resists the object rolling over it with up to this lever times its normal force (Bullet's rolling friction, multiplied with the object's friction).",
    )
    joint_damping_nms_rad: float = added_later(
        0.0,
        ge=0,
        description="Viscous damping c of every finger joint (the thumb's times thumb_tension_ratio, as its springs and links): tau_j -= c dq_j/dt, the losses of a real finger's flexures and tendon sheaths. Without it the grasped fingers and object ring in a sustained 30 Hz limit cycle (joint speeds of 3-8 rad/s RMS with the object hanging still in the hand) that walks the object through the pads' friction: the grasp creeps with no load. Applied explicitly, so at most max_damping (the recipe check says so).",
    )
    pad_shear_n_m: float = added_later(
        0.0,
        ge=0,
        description="Finger pad shear stiffness: each distal link carries its pad on a slide along the link, held by a spring of this stiffness (N/m, the thumb's times thumb_tension_ratio), standing in for a soft pad's shear compliance, so that the pinched object can turn in the grasp elastically, its contacts moving along the fingers; 0: no slide, the link's face is the pad (rigid along the finger).",
    )
    pad_travel_mm: float = added_later(
        3.0, gt=0, le=10, description="pad_shear_n_m: the slide's travel either way."
    )
    pad_mass_g: float = added_later(
        30.0,
        gt=0,
        description="pad_shear_n_m: each pad's mass (the thumb's times thumb_tension_ratio); with the stiffness it sets the pad's natural frequency, which the step must resolve (the recipe check says so).",
    )
    pad_damping_ns_m: float = added_later(
        2.0, ge=0, description="pad_shear_n_m: viscous damping of the slide (N·s/m)."
    )
    pad_thickness_mm: float = added_later(
        2.0,
        gt=0,
        le=10,
        description="pad_shear_n_m: the pad's thickness, standing proud of the distal link's inner face.",
    )
    gap_mm: float = Field(
        0.0,
        ge=0,
        description="Object top below the palm underside when grasped (0: seated on the palm); more for objects too short for the fingers (tip_clearance_mm).",
    )
    tip_clearance_mm: float = Field(
        10.0,
        ge=0,
        description="The fingertips close at least this far above the object's bottom: a shorter object is grasped lower below the palm, so that the fingers do not reach the board.",
    )
    drop_mm: float = Field(
        25.0,
        gt=0,
        description="The object counts as dropped once it is this far from where the grasp put it, in the palm frame.",
    )
    close_s: float = Field(
        0.5, gt=0, description="Closing on the object held in its jig (the tension ramp)."
    )
    settle_s: float = Field(1.0, ge=0, description="Settling under gravity after closing.")


def _rod_inertia(mass_g: float, length_mm: float) -> float:
    """A finger link's inertia about its joint (kg m^2), as a rod about its end."""
    return g_to_kg(mass_g) * mm_to_m(length_mm) ** 2 / 3


def max_timestep(p: ModelOParams) -> float | None:
    """The longest physics step that resolves the servo-held tendon: its stiffness on the
    proximal joint, k_t r^2, against the link's inertia (a rod about its end), at
    omega * dt <= 1.1 (explicit torques go unstable towards 2; contact and the joint limits
    leave less). None for the constant-tension actuator."""
    if p.actuator != "servo":
        return None
    inertia = _rod_inertia(p.link_mass_g, p.proximal_mm)
    omega = math.sqrt(p.tendon_stiffness_n_m * mm_to_m(p.pulley_mm[0]) ** 2 / inertia)
    return 1.1 / omega


def max_damping(p: ModelOParams, timestep_s: float) -> float:
    """The largest joint damping (N·m·s/rad) an explicit step of `timestep_s` keeps stable:
    c dt / I <= DAMPING_DT_PER_INERTIA, I the distal link's inertia about its joint (a rod
    about its end; the finger's, the thumb's damping and inertia scale alike)."""
    return DAMPING_DT_PER_INERTIA * _rod_inertia(p.link_mass_g, p.distal_mm) / timestep_s


def pad_damping_dt_per_mass(p: ModelOParams, timestep_s: float) -> float:
    """c dt / m of the pads' explicit slide damping, held to DAMPING_DT_PER_INERTIA as the
    joints' c dt / I is (the thumb's damping and mass scale alike)."""
    return p.pad_damping_ns_m * timestep_s / g_to_kg(p.pad_mass_g)


def max_pad_shear(p: ModelOParams, timestep_s: float) -> float:
    """The stiffest pad slide (N/m) an explicit step of `timestep_s` resolves: the pad's
    omega * dt <= PAD_OMEGA_DT on its own mass (the thumb's stiffness and mass scale alike)."""
    return g_to_kg(p.pad_mass_g) * (PAD_OMEGA_DT / timestep_s) ** 2


def recipe_problems(hand: ModelOParams, recipe) -> list[str]:
    """The time step and damping this hand is stable under, and the friction its pads need
    of the solver (registry `checks`)."""
    out = []
    if recipe.physics.solver == "dantzig":
        out += [
            f"scene.hand.params.{key}: Bullet's Dantzig solver (physics.solver) leaves torsional and rolling friction unsolved, so {getattr(hand, key):g} mm would do nothing; set it to 0, or physics.solver to sequential_impulse"
            for key in ("pad_spin_mm", "pad_roll_mm")
            if getattr(hand, key) > 0
        ]
    longest = max_timestep(hand)
    if longest is not None and recipe.physics.timestep_s > longest:
        out.append(
            f"physics.timestep_s: {recipe.physics.timestep_s:.4g} s is too long for model_o's servo-held tendon (at most {longest:.4g} s; or soften scene.hand.params.tendon_stiffness_n_m)"
        )
    most = max_damping(hand, recipe.physics.timestep_s)
    if hand.joint_damping_nms_rad > most:
        out.append(
            f"scene.hand.params.joint_damping_nms_rad: {hand.joint_damping_nms_rad:g} is more than an explicit step of {recipe.physics.timestep_s:.4g} s keeps stable with {hand.link_mass_g:g} g links (at most {most:.3g}; or heavier links, or a shorter step)"
        )
    pad_c = pad_damping_dt_per_mass(hand, recipe.physics.timestep_s)
    if hand.pad_shear_n_m > 0 and pad_c > DAMPING_DT_PER_INERTIA:
        out.append(
            f"scene.hand.params.pad_damping_ns_m: {hand.pad_damping_ns_m:g} is more than an explicit step of {recipe.physics.timestep_s:.4g} s keeps stable with {hand.pad_mass_g:g} g pads (c dt / m at most {DAMPING_DT_PER_INERTIA:g}; or heavier pads, or a shorter step)"
        )
    stiffest = max_pad_shear(hand, recipe.physics.timestep_s)
    if hand.pad_shear_n_m > stiffest:
        out.append(
            f"scene.hand.params.pad_shear_n_m: {hand.pad_shear_n_m:g} N/m is stiffer than an explicit step of {recipe.physics.timestep_s:.4g} s resolves with {hand.pad_mass_g:g} g pads (at most {stiffest:.4g}; or heavier pads, or a shorter step)"
        )
    return out


class ModelO(TendonHand):
    """The hand's bodies and tendon actuation; built into each fresh Bullet world."""

    actuated = True

    def __init__(self, params: ModelOParams) -> None:
        p = self.params = params
        self.palm_mass = g_to_kg(p.mass_g)
        link = g_to_kg(p.link_mass_g)
        self.pads = p.pad_shear_n_m > 0  # the pads on slides (a link each) or the links' faces
        pad = g_to_kg(p.pad_mass_g) if self.pads else 0.0
        self.mass = (
            self.palm_mass + (2 * link + pad) * (2 + p.thumb_tension_ratio) + 2 * g_to_kg(5.0)
        )
        self.height = mm_to_m(p.palm_height_mm)
        self.gap = mm_to_m(p.gap_mm)
        self.drop_distance = mm_to_m(p.drop_mm)
        scale = [p.thumb_tension_ratio, 1.0, 1.0]
        self.k = [p.spring_nm_rad[i % 2] * scale[i // 2] for i in range(2 * N_FINGERS)]
        self.c = [p.joint_damping_nms_rad * scale[i // 2] for i in range(2 * N_FINGERS)]
        self.q0 = [deg_to_rad(p.rest_deg[i % 2]) for i in range(2 * N_FINGERS)]
        self.r = [mm_to_m(p.pulley_mm[i % 2]) for i in range(2 * N_FINGERS)]
        # joint indices: thumb 0, 1; spread a 2; finger a 3, 4; spread b 5; finger b 6, 7; with
        # the pads on slides each finger's pad follows its distal link: thumb 0, 1, pad 2, ...
        if self.pads:
            self.finger_joints, self.spread_joints, self.pad_joints = (
                [0, 1, 4, 5, 8, 9],
                [3, 7],
                [2, 6, 10],
            )
            self.actuate = self._actuate_with_pads
        else:
            self.finger_joints, self.spread_joints, self.pad_joints = [0, 1, 3, 4, 6, 7], [2, 5], []
        self._driven = self.finger_joints + self.pad_joints
        self.kp = [p.pad_shear_n_m * f for f in scale]
        self.cp = [p.pad_damping_ns_m * f for f in scale]
        self.kt = [p.tendon_stiffness_n_m * f for f in scale]
        self.t_max = [p.max_tension_n * f for f in scale]
        self.servo_mode = p.actuator == "servo"
        self.tension = [0.0] * N_FINGERS  # force mode: the set tension; servo: the last computed
        self.servo = [0.0] * N_FINGERS  # servo mode: reeled-in tendon (m) beyond the rest pose
        self.held = [0.0] * N_FINGERS  # servo: the grasp's reel-in, where perturbations start
        self._rest_torque = [self.k[j] * self.q0[j] for j in range(2 * N_FINGERS)]
        # tendon excursion at rest: e(q) = sum_j r_j (q_j - q0_j) is measured from it
        self._e0 = [
            self.r[2 * f] * self.q0[2 * f] + self.r[2 * f + 1] * self.q0[2 * f + 1]
            for f in range(N_FINGERS)
        ]

    def set_object(self, height: float) -> None:
        """The grasp for an object of this height: seated `gap_mm` below the palm, or lower
        where the fingertips would otherwise reach below its bottom (the fingers' reach is
        taken at the grasp's typical 35° distal flexion)."""
        p = self.params
        reach = mm_to_m(p.proximal_mm) + mm_to_m(p.distal_mm) * math.cos(math.radians(35.0))
        self.gap = max(mm_to_m(p.gap_mm), reach + mm_to_m(p.tip_clearance_mm) - height)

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
        pad_t = mm_to_m(p.pad_thickness_mm)
        if self.pads:
            pad_shape = c.createCollisionShape(
                c.GEOM_BOX, halfExtents=[w / 2, pad_t / 2, 0.4 * lengths[1]]
            )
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

        def finger(base_parent, at, o, mass):
            prox = link(
                mass,
                shapes[0],
                at,
                o,
                [0, 0, -lengths[0] / 2],
                base_parent,
                c.JOINT_REVOLUTE,
                [1, 0, 0],
            )
            # joint positions are given in the parent's link (joint) frame
            distal = link(
                mass,
                shapes[1],
                [0, 0, -lengths[0]],
                ident,
                [0, 0, -lengths[1] / 2],
                prox,
                c.JOINT_REVOLUTE,
                [1, 0, 0],
            )
            if self.pads:  # on the inner face (+y: every finger closes that way), sliding along
                pad_mass = g_to_kg(p.pad_mass_g) * mass / m_link
                at = [0, t / 2 + pad_t / 2, -lengths[1] / 2]
                link(
                    pad_mass, pad_shape, at, ident, [0, 0, 0], distal, c.JOINT_PRISMATIC, [0, 0, 1]
                )

        # the thumb: twice as strong (see thumb_tension_ratio) and as heavy, so it is as quick
        finger(0, [0, -R, z], ident, m_link * p.thumb_tension_ratio)
        for x in (d, -d):
            hub_index = link(
                m_hub, hub, [x, R, z], yaw_in, [0, 0, 0], 0, c.JOINT_REVOLUTE, [0, 0, 1]
            )
            finger(hub_index, [0, 0, 0], ident, m_link)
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
            c.changeDynamics(body, j, jointLowerLimit=lo, jointUpperLimit=hi)
        travel = mm_to_m(p.pad_travel_mm)
        for j in self.pad_joints:
            c.changeDynamics(body, j, jointLowerLimit=-travel, jointUpperLimit=travel)
        self._pads(c, grip=True)
        spread = deg_to_rad(p.spread_deg)
        for j, sign in zip(self.spread_joints, (1.0, -1.0), strict=True):
            c.resetJointState(body, j, sign * spread)
        for j, q0 in zip(self.finger_joints, self.q0, strict=True):
            c.resetJointState(body, j, q0)
        # Bullet's default velocity motors would hold every joint: off for the finger joints,
        # stiff position motors for the coupled spread (its servo holds the pre-shape)
        c.setJointMotorControlArray(
            body, self._driven, c.VELOCITY_CONTROL, forces=[0.0] * len(self._driven)
        )
        c.setJointMotorControlArray(
            body,
            self.spread_joints,
            c.POSITION_CONTROL,
            targetPositions=[spread, -spread],
            forces=[5.0, 5.0],
        )
        self.tension = [0.0] * N_FINGERS
        self.servo = [0.0] * N_FINGERS
        return body

    def _pads(self, client, grip: bool) -> None:
        """The finger pads' friction: gripping (lateral, torsional and rolling, as set), or
        none while they slide over the object as the fingers close."""
        p = self.params
        lateral, spin, roll = (p.friction, mm_to_m(p.pad_spin_mm), mm_to_m(p.pad_roll_mm))
        if not grip:
            lateral = spin = roll = 0.0
        for j in self._driven:
            client.changeDynamics(
                self.body, j, lateralFriction=lateral, spinningFriction=spin, rollingFriction=roll
            )

    # ---- actuation ----------------------------------------------------------------------
    def grasp_tension(self) -> list[float]:
        t = self.params.tendon_force_n
        return [t * self.params.thumb_tension_ratio, t, t]

    def set_tension(self, tensions) -> None:
        """force mode: the tension per finger (N), held until changed."""
        self.tension = [float(v) for v in tensions]

    def perturb(self, extra) -> None:
        """Raise each finger's tendon by `extra` of its grasp tension (0: as grasped): in force
        mode the tension itself, in servo mode the servo reels in what would raise the tension
        by that much at a still finger."""
        grasp = self.grasp_tension()
        if self.servo_mode:
            self.servo = [self.held[f] + extra[f] * grasp[f] / self.kt[f] for f in range(N_FINGERS)]
        else:
            self.set_tension([grasp[f] * (1.0 + extra[f]) for f in range(N_FINGERS)])

    def actuate(self, client) -> None:
        """Tendon, spring and damping torques on the six finger joints, one read and one
        batched write: tau_j = r_j T_f - k_j (q_j - q0_j) - c_j dq_j/dt; in servo mode T_f = k_t (s_f - e_f(q)),
        between 0 (slack) and the servo's limit, with e_f(q) = sum_j r_j (q_j - q0_j). Bullet
        clears applied torques after each step, so this runs before every step: the fingers
        are written out rather than looped, which cuts its Python time by two thirds."""
        client.setJointMotorControlArray(
            self.body,
            self.finger_joints,
            client.TORQUE_CONTROL,
            forces=self.joint_torques(*client.getJointStates(self.body, self.finger_joints)),
        )

    def _actuate_with_pads(self, client) -> None:
        """`actuate` with the pads' slides: their springs and damping, f_p = -k_p x_p - c_p
        dx_p/dt, in the same read and write."""
        states = client.getJointStates(self.body, self._driven)
        forces = self.joint_torques(*states[:6])
        (x0, v0, *_), (x1, v1, *_), (x2, v2, *_) = states[6:]
        (k0, k1, k2), (c0, c1, c2) = self.kp, self.cp
        forces += [-k0 * x0 - c0 * v0, -k1 * x1 - c1 * v1, -k2 * x2 - c2 * v2]
        client.setJointMotorControlArray(
            self.body, self._driven, client.TORQUE_CONTROL, forces=forces
        )

    def joint_torques(self, s0, s1, s2, s3, s4, s5) -> list[float]:
        """The six finger joints' torques from their states (position, speed, ...), the law
        `actuate` applies (in servo mode the tensions follow from `servo`)."""
        q0, q1, q2, q3, q4, q5 = s0[0], s1[0], s2[0], s3[0], s4[0], s5[0]
        r0, r1, r2, r3, r4, r5 = self.r
        if self.servo_mode:
            (e0, e1, e2), (kt0, kt1, kt2), (m0, m1, m2) = self._e0, self.kt, self.t_max
            v0, v1, v2 = self.servo
            t0 = kt0 * (v0 - (r0 * q0 + r1 * q1 - e0))
            t1 = kt1 * (v1 - (r2 * q2 + r3 * q3 - e1))
            t2 = kt2 * (v2 - (r4 * q4 + r5 * q5 - e2))
            t0 = 0.0 if t0 < 0.0 else (m0 if t0 > m0 else t0)
            t1 = 0.0 if t1 < 0.0 else (m1 if t1 > m1 else t1)
            t2 = 0.0 if t2 < 0.0 else (m2 if t2 > m2 else t2)
            self.tension = [t0, t1, t2]
        else:
            t0, t1, t2 = self.tension
        k0, k1, k2, k3, k4, k5 = self.k
        b0, b1, b2, b3, b4, b5 = self._rest_torque
        c0, c1, c2, c3, c4, c5 = self.c  # 0 * a finite speed subtracts nothing: undamped as before
        return [
            r0 * t0 + b0 - k0 * q0 - c0 * s0[1],
            r1 * t0 + b1 - k1 * q1 - c1 * s1[1],
            r2 * t1 + b2 - k2 * q2 - c2 * s2[1],
            r3 * t1 + b3 - k3 * q3 - c3 * s3[1],
            r4 * t2 + b4 - k4 * q4 - c4 * s4[1],
            r5 * t2 + b5 - k5 * q5 - c5 * s5[1],
        ]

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
        # the pads slide over the object while the fingers close: without friction then, no
        # sliding drag is left locked in the grasp as a couple that would turn the object
        self._pads(c, grip=False)
        if self.servo_mode:
            # reel in at the servo's speed until each tendon pulls the grasp tension, then hold
            ds = mm_to_m(self.params.servo_speed_mm_s) * scene.dt
            self.servo = [0.0] * N_FINGERS
            for _ in range(n_close):
                for f in range(N_FINGERS):
                    if self.tension[f] < grasp[f]:
                        self.servo[f] += ds
                scene.step_hand()
            self.held = list(self.servo)
        else:
            for i in range(n_close):
                self.set_tension([t * (i + 1) / n_close for t in grasp])
                scene.step_hand()
        self._pads(c, grip=True)
        c.removeConstraint(jig)
        for _ in range(n_settle):
            scene.step_hand()

    def contacts(self, client) -> dict:
        """Contact count per finger link with the object (diagnostics and tests)."""
        out = {}
        for j in self.finger_joints:
            out[j] = len(client.getContactPoints(self.body, self.obj, j, -1))
        return out
