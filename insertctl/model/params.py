from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class DFCGainParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    min_kp_mm_per_n: float = Field(
        0.05,
        gt=0,
        description="K_p > 0 is required by eq. (1); fits below this are clipped and flagged.",
    )
