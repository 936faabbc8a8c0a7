"""Parameters of the episode kinds (the recipe's `kind.params`)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from insertctl.controller.spiral import SpiralParams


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
    teacher_grip: Literal["holder", "flange"] = Field(
        "holder",
        description="Where the teacher's torque acts: on the holder below the wrist sensor (the sensed wrench includes it, as when a hand grasps the tool) or on the flange above it (the sensor reads contact only).",
    )
    push_force_n: float = Field(2.0, gt=0, description="Gentle downward push after the search.")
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
