from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class DFCGainParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    min_kp_mm_per_n: float = Field(
        0.05,
        gt=0,
        description="K_p > 0 is required by eq. (1); fits below this are clipped and flagged.",
    )


class GMMParams(BaseModel):
    """A Gaussian mixture over (wrench φ, angular velocity ω), K chosen by BIC."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    k_max: int = Field(20, ge=1, le=60, description="BIC sweep over K = 1…k_max.")
    seed: int = Field(0, ge=0, description="EM initialisation seed.")
    n_init: int = Field(1, ge=1, le=20, description="EM restarts per K.")
    objects: list[str] = Field(
        default_factory=list,
        description="Demonstrations of these objects only (default: all collected).",
    )
