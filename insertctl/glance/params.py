from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator


class PushDownParams(BaseModel):
    """The push-down every primitive begins with, and the encoding (compliant-hand paper
    III-B/C). The paper gives no force levels or durations; these are chosen."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    descent_speed_mm_s: float = Field(20.0, gt=0, description="Push-down speed until contact.")
    pushdown_force_n: float = Field(
        8.0,
        gt=0,
        description="Contact force of the push-down phase (threshold of the paper's normal force).",
    )
    pushdown_hold_s: float = Field(
        0.3, ge=0, description="Time held at the push-down force once it is reached."
    )
    press_depth_mm: float = Field(
        15.0,
        gt=0,
        description="How far below the contact height the target is held while pressing (room to slide in).",
    )
    max_descent_mm: float = Field(
        20.0,
        gt=0,
        description="Travel below the surface after which the push-down stops (the object went in).",
    )
    n_bins: int = Field(
        10, ge=1, le=200, description="K: the glance is encoded by averaging K consecutive bins."
    )


class VerticalPressParams(PushDownParams):
    """Vertical press (Fig. 3a): after the push-down, press harder and softer."""

    press_force_low_n: float = Field(
        6.0, gt=0, description="Softest contact force of the press phase."
    )
    press_force_high_n: float = Field(
        14.0, gt=0, description="Hardest contact force of the press phase."
    )
    press_period_s: float = Field(0.5, gt=0, description="Period of the harder/softer cycle.")
    press_duration_s: float = Field(1.0, gt=0, description="Length of the press phase.")

    @model_validator(mode="after")
    def _ordered(self) -> VerticalPressParams:
        if self.press_force_low_n > self.press_force_high_n:
            raise ValueError("press_force_low_n must not exceed press_force_high_n")
        return self


class ArmTiltsParams(PushDownParams):
    """Arm tilts (Fig. 3b): after the push-down, the wrist tilts back and forth about the
    contact point (the object's bottom below the flange) towards three directions."""

    tilt_deg: float = Field(4.0, gt=0, le=20, description="Tilt amplitude.")
    tilt_period_s: float = Field(0.8, gt=0, description="One back-and-forth tilt, per direction.")
    directions_deg: tuple[float, float, float] = Field(
        (0.0, 120.0, 240.0),
        description="Tilt directions in the wrist's plane, from its x axis.",
    )


class FingerPerturbationsParams(PushDownParams):
    """Finger perturbations (Fig. 3c): after the push-down, each finger in turn raises its
    tendon tension and releases it (a compliant hand with tendons)."""

    tension_gain: float = Field(
        1.0,
        gt=0,
        le=5,
        description="Peak extra tension, as a fraction of the finger's grasp tension.",
    )
    finger_period_s: float = Field(
        0.6, gt=0, description="Rise and release of one finger (a raised cosine)."
    )
