from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class RandomParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    max_step_mm: float = Field(5.0, gt=0, description="Each of dx, dy ~ U[-max, max].")
    max_yaw_step_deg: float = Field(3.0, ge=0, description="dyaw ~ U[-max, max].")


class DFCParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    kp_mm_per_n: tuple[float, float] = Field(
        (1.0, 1.0), description="Diagonal of K_p in eq. (1), used when kp_source is 'recipe'."
    )
    kp_source: Literal["recipe", "trained"] = Field(
        "recipe", description="'trained' takes K_p from the train stage's dfc_gain model."
    )
    max_step_mm: float = Field(10.0, gt=0, description="Actions are clipped to this planar length.")

    def required_models(self) -> list[str]:
        return ["dfc_gain"] if self.kp_source == "trained" else []
