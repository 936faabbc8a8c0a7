"""Parameters of the episode kinds (the recipe's `kind.params`)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from insertctl.controller.spiral import SpiralParams
from insertctl.planner.pivot import PivotParams
from insertctl.scene.pivot_rig import PivotRigParams


class CollaborativeParams(BaseModel):
    """Continuous control of the collaborative paper (Sec. V): preparation (V-A), teacher
    demonstrations (V-B) in collect, autonomous insertion with a scheme (V-C) in eval."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    control_hz: float = Field(
        100.0, gt=0, le=1000, description="Reference updates and samples; divides the physics rate."
    )
    perturbation_deg: float = Field(
        20.0,
        ge=0,
        le=45,
        description="Demonstrations: reference tilt about x and y, each ~ U[-p, p] (V-B).",
    )
    eval_grid: tuple[int, int] = Field(
        (5, 10),
        description="Eval: initial tilts about x and y on this grid over [-eval_range_deg, eval_range_deg]; trial k takes point k mod (nx·ny).",
    )
    eval_range_deg: float = Field(20.0, ge=0, le=45, description="Half-width of the eval grid.")
    hole_offset_mm: float = Field(
        2.0, ge=0, le=10, description="Hole centre off the start, x and y each ~ U[-h, h]."
    )
    demo_stiffness_n_m: float = Field(
        100.0, ge=0, description="Translational stiffness while the teacher guides (V-B)."
    )
    demo_stiffness_nm_rad: float = Field(
        0.5, ge=0, description="Rotational stiffness while the teacher guides (V-B)."
    )
    tare_sensor: bool = Field(
        True,
        description="Zero the wrist sensor with the peg hanging in free space at the start of each trial (as a real one is before contact): the weight's force and the sensor's bias leave φ and the tables' norms, and the weight's moment at the start pose (as the peg turns, a real zeroed sensor feels the change of that moment too); false keeps the weight in them.",
    )
    teacher_grip: Literal["holder", "flange"] = Field(
        "flange",
        description="Where the teacher's torque acts: on the flange above the wrist sensor, as the paper's teacher grasps the robot (Fig. 1: the sensor reads the contact only), or on the holder below it (the sensed wrench includes the teacher's torque, as when a hand grasps the tool).",
    )
    held_mm: float | None = Field(
        None,
        ge=0,
        description="After the search, the point whose x-y reference the controller maintains while the reference orientation turns about it (V-C; V-B likewise): this far up the peg's axis from its tip (0: the centre of its end face; the peg's length: the flange, the arm's own end-effector frame, where the tip swings as the peg turns); none: the flange. The paper does not say; the recipes' value is chosen by the oracle's success on both pairs (the collaborative page).",
    )
    push_force_n: float = Field(3.0, gt=0, description="Gentle downward push after the search.")
    settle_s: float = Field(
        8.0, ge=0, le=60, description="Settling above the start, reference tilted."
    )
    start_height_mm: float = Field(
        5.0, gt=0, le=100, description="Tip above the board at the start."
    )
    collapse_deg: float = Field(
        60.0,
        gt=0,
        le=180,
        description="A trial ends as a failure once the peg's axis is this far off the hole's: it has collapsed sideways out of the hole (as the paper reports for B and C), and orientation adaptation cannot bring it back.",
    )
    aligned_deg: float = Field(
        5.0,
        gt=0,
        le=45,
        description="A peg counted in must also be this close to the hole's axis: one that is full depth but more tilted than the clearance allows has gone through the wall (a solver artefact) and the trial is invalid.",
    )
    full_depth_mm: float = Field(
        20.0, gt=0, description="Fully inserted: tip this far below the top."
    )
    trial_s: float = Field(
        20.0, gt=0, le=600, description="Time given after the search (success limit)."
    )
    max_angular_speed_rad_s: float = Field(
        1.0,
        gt=0,
        description="The reference turns at most this fast: ω̂ is scaled down to it (a drawn or regressed ω̂ far outside the demonstrations' range would otherwise fling the peg).",
    )
    spiral: SpiralParams = Field(default_factory=SpiralParams, description="Search (V-A).")

    @model_validator(mode="after")
    def _grid(self) -> CollaborativeParams:
        if min(self.eval_grid) < 1:
            raise ValueError("eval_grid: both sizes must be at least 1")
        return self


class TactilePoseParams(BaseModel):
    """In-hand pose data of the tactile paper (Sec. V-B): grasps of a peg at random SE(2)
    displacements from the centred grasp, each giving one image per pad."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    pairs_per_episode: int = Field(
        50, ge=1, le=10000, description="Grasps (image pairs) per episode, one shard each."
    )
    dx_range_mm: float = Field(5.0, ge=0, le=20, description="dx ~ U[-r, r] along the pads.")
    dz_range_mm: float = Field(5.0, ge=0, le=20, description="dz ~ U[-r, r] along the peg's axis.")
    dtheta_range_deg: float = Field(
        45.0, ge=0, le=90, description="dθ ~ U[-r, r], a turn about the closing axis."
    )
    open_gap_mm: float = Field(
        0.5, ge=0, le=10, description="Gap between each pad and the peg before the squeeze."
    )
    squeeze_steps: int = Field(
        40, ge=1, le=10000, description="Physics steps of closing, without gravity."
    )
    hold_steps: int = Field(
        24, ge=0, le=10000, description="Physics steps of holding under gravity before the images."
    )
    store_downsample: int = Field(
        4,
        ge=1,
        le=16,
        description="Stored images are the sensor's averaged over k × k pixel blocks (what the model sees); k divides both image sides.",
    )


class TactileInsertionParams(BaseModel):
    """The tactile paper's insertion trials (Sec. III, IV-A, V-C): pivot, grasp at a vision
    estimate, the setting's disturbance, the method's correction, insertion under force
    control. `data` is the in-hand pose data of the collect stage (as `tactile_pose`)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    data: TactilePoseParams = Field(
        default_factory=TactilePoseParams,
        description="Collect: the displaced grasps of the pose model's data.",
    )
    setting: Literal["vertical", "tilted"] = Field(
        "vertical",
        description="vertical: no disturbance; tilted: after the grasp a push turns the peg in the hand (the paper's human hand).",
    )
    pivot: PivotParams = Field(default_factory=PivotParams, description="The pivot plan.")
    pivot_rig: PivotRigParams = Field(
        default_factory=PivotRigParams, description="The pivot's finger."
    )
    vision_pos_std_mm: float = Field(
        1.0,
        ge=0,
        le=20,
        description="Vision (AprilTag-like) error of the peg's position, per axis, std.",
    )
    vision_angle_std_deg: float = Field(
        1.5, ge=0, le=20, description="Vision error of the peg's tilt in the grasp plane, std."
    )
    push_deg: tuple[float, float] = Field(
        (8.0, 20.0),
        description="tilted: the push turns the peg in the hand by U[a, b] deg, either way.",
    )
    push_force_n: float = Field(
        8.0,
        gt=0,
        description="tilted: the push's force on the peg's bottom, ramped up to this over push_s.",
    )
    push_s: float = Field(1.5, gt=0, description="tilted: the longest push.")
    hole_x_mm: float = Field(250.0, description="The hole's centre from the pivot edge, along x.")
    move_speed_mm_s: float = Field(100.0, gt=0, description="Wrist speed in free space.")
    approach_speed_mm_s: float = Field(30.0, gt=0, description="Wrist speed near contact.")
    squeeze_s: float = Field(0.4, gt=0, description="Closing time of the grasp.")
    place_force_n: float = Field(10.0, gt=0, description="Regrasp: the wrist's push while placing.")
    place_grip_force_n: float = Field(
        2.0, gt=0, description="Regrasp: the loosened grip that lets the press turn the peg flat."
    )
    hover_mm: float = Field(
        5.0, gt=0, description="The believed peg bottom above the board before descending."
    )
    insert_speed_mm_s: float = Field(10.0, gt=0, description="Descent of the wrist's reference.")
    insert_force_n: float = Field(
        10.0, gt=0, description="The wrist's force limit while inserting (force control)."
    )
    full_depth_mm: float = Field(
        10.0,
        gt=0,
        description="Success: the peg's bottom this deep in the hole (the pads hold the 50 mm shaft at its middle and dz moves them by up to 5 mm: the fingers' lower edges reach the board from about 13 mm).",
    )
    trial_s: float = Field(6.0, gt=0, description="Time limit of the descent.")
