from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class JudgedParams(BaseModel):
    """A glance-loop controller whose episodes an insertion classifier may end (the
    compliant-hand paper's protocol); without one, ground truth ends them."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    classifier: str | None = Field(
        None,
        description="The insertion classifier that ends the episode (a train.models label); null: ground truth ends it.",
    )

    def required_models(self) -> list[str]:
        return [self.classifier] if self.classifier else []


class RandomParams(JudgedParams):
    max_step_mm: float = Field(5.0, gt=0, description="Each of dx, dy ~ U[-max, max].")
    max_yaw_step_deg: float = Field(3.0, ge=0, description="dyaw ~ U[-max, max].")


class OracleParams(JudgedParams):
    """Not in the paper: each move by the object's true error (what the simulation knows),
    optionally off by Gaussian noise, as a localisation of that accuracy would be."""

    noise_mm: float = Field(0.0, ge=0, le=50, description="σ of the aim's error in x and y (mm).")
    noise_deg: float = Field(0.0, ge=0, le=45, description="σ of the aim's error in yaw (deg).")
    noise_from: str | None = Field(
        None,
        description="A localisation TCN (a train.models label) whose held-out mean errors set the noise: σ such that the aim's mean planar and yaw errors equal the model's (in place of noise_mm, noise_deg).",
    )

    @model_validator(mode="after")
    def _one_source(self):
        if self.noise_from and (self.noise_mm or self.noise_deg):
            raise ValueError("noise_from sets the noise: leave noise_mm and noise_deg at 0")
        return self

    def required_models(self) -> list[str]:
        return super().required_models() + ([self.noise_from] if self.noise_from else [])


class ResampleParams(BaseModel):
    """Data collection of the compliant-hand paper (IV-B): after each glance the wrist moves so
    that the object's error is a fresh draw from the recipe's uncertainty ranges, or (with
    probability `inside_fraction`) one small enough that the object goes into the hole."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    inside_fraction: float = Field(
        0.0, ge=0, le=1, description="Share of targets drawn inside the hole (classifier data)."
    )
    inside_mm: float = Field(
        0.4, ge=0, le=5, description="Inside targets: x, y ~ U[-r, r] mm (under the clearance)."
    )
    inside_deg: float = Field(0.5, ge=0, le=10, description="Inside targets: yaw ~ U[-r, r] deg.")


class ActionBounds:
    """Marks parameters whose `max_step_mm` and `max_yaw_step_deg` bound the learners' actions
    too: the glance environment scales its [-1, 1] actions by them where the recipe's
    controller has such parameters (SL's, eq. 2), and by SL's defaults otherwise."""


class SLParams(JudgedParams, ActionBounds):
    """a_t = -f_sl(o_t), eq. (2): the TCN's estimate of the error, negated."""

    model: str = Field("tcn", description="The localisation model (train.models label).")
    classifier: str | None = Field(
        "insertion_classifier",
        description="The insertion classifier that ends the episode (train.models label); null: ground truth ends it.",
    )
    max_step_mm: float = Field(15.0, gt=0, description="Planar step bound.")
    max_yaw_step_deg: float = Field(12.0, gt=0, description="Yaw step bound.")

    def required_models(self) -> list[str]:
        return [self.model, *super().required_models()]


class DFCParams(JudgedParams):
    kp_mm_per_n: tuple[float, float] = Field(
        (1.0, 1.0), description="Diagonal of K_p in eq. (1), used when kp_source is 'recipe'."
    )
    kp_source: Literal["recipe", "trained"] = Field(
        "recipe", description="'trained' takes K_p from the train stage's dfc_gain model."
    )
    max_step_mm: float = Field(10.0, gt=0, description="Actions are clipped to this planar length.")

    def required_models(self) -> list[str]:
        return (["dfc_gain"] if self.kp_source == "trained" else []) + super().required_models()


class RLParams(JudgedParams):
    """A trained RL policy (the train stage's `td3` model, method rl or resrl)."""

    model: str = Field("resrl", description="The td3 model (train.models label).")
    classifier: str | None = Field(
        "insertion_classifier",
        description="The insertion classifier that ends the episode (train.models label); null: ground truth ends it.",
    )

    def required_models(self) -> list[str]:
        return [self.model, *super().required_models()]


class TeacherParams(BaseModel):
    """The simulated teacher of the collaborative demonstrations (Sec. V-B): a PI corrective
    torque on the end-effector towards the hole axis, from what it saw `delay_s` ago."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    gain_nm_rad: float = Field(6.0, ge=0, description="Proportional gain on the axis error.")
    integral_nm_rad_s: float = Field(6.0, ge=0, description="Integral gain on the axis error.")
    delay_s: float = Field(0.2, ge=0, le=2, description="Reaction time.")
    noise_nm: float = Field(0.02, ge=0, description="Std of the Gaussian noise on the torque.")
    limit_nm: float = Field(
        1.0, gt=0, description="Torque limit (the integral stops growing there)."
    )


class SchemeParams(BaseModel):
    """An orientation scheme of the collaborative paper (V-C)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    model: str = Field(
        "gmm", description="The trained gmm model (its key in train.models) the scheme draws on."
    )

    def required_models(self) -> list[str]:
        return [self.model]


class NoCorrectionParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class AxisOracleParams(BaseModel):
    """Not in the paper: the reference turned towards the hole's axis from the true pose."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    gain_per_s: float = Field(
        1.0,
        gt=0,
        le=100,
        description="k of ω̂ = k · e, e the rotation vector that turns the peg's true axis onto the hole's (1/s).",
    )


READ_AT = Field(
    "grasp",
    description="Where the in-hand pose is read: grasp, once after the grasp (and the push or regrasp), before the wrist's turn and carry (the paper's); hover, read again over the hole just before the descent, where the wrist corrects once more (not in the paper).",
)


class PoseOracleParams(BaseModel):
    """Not in the paper: Vis + Tac with the true in-hand pose as the estimate, optionally off
    by Gaussian noise, as a tactile estimate of that accuracy would be."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    noise_mm: float = Field(
        0.0, ge=0, le=10, description="σ of the estimate's error in dx and dz (mm)."
    )
    noise_deg: float = Field(0.0, ge=0, le=45, description="σ of the estimate's error in dθ (deg).")
    read_at: Literal["grasp", "hover"] = READ_AT


class PoseEstimateParams(BaseModel):
    """A tactile pose estimator (tactile paper V-B): a trained pose_vit model."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    model: str = Field(description="The trained pose_vit model (its key in train.models).")

    def required_models(self) -> list[str]:
        return [self.model]


class InsertionEstimateParams(PoseEstimateParams):
    """A Table II method that reads the pads: its pose_vit model, and where it reads."""

    read_at: Literal["grasp", "hover"] = READ_AT
