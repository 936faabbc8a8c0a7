from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from insertctl.later import added_later

# torch threads of a model fit whose params leave `threads` at 0: fixed, so that a table does
# not depend on --workers or on the machine's cores (the committed tables were fitted on 2; 0
# stays the default so that their runs' recipes and fingerprints are as they were)
TRAIN_THREADS = 2


def fit_threads():
    """The `threads` field of a torch model's params (insertctl.model.training.set_threads)."""
    return Field(
        0,
        ge=0,
        le=256,
        description="torch threads of the fit (0: TRAIN_THREADS, 2), set here and not by --workers or the machine's cores: torch's CPU kernels add up in an order that depends on the thread count, so fits on 1 and 2 threads differ in their last bits, and the tables after them.",
    )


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


class PoseViTParams(BaseModel):
    """The tactile paper's pose estimator (Sec. V-B): one Vision-Transformer backbone over both
    pads' images, with a regression head or a contrastive embedding."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    head: Literal["regression", "contrastive"] = Field(
        "regression",
        description="regression: (dx, dz, dθ), MSE on normalised targets; contrastive: an embedding whose nearest training neighbour gives the estimate.",
    )
    patch_px: int = Field(10, ge=2, le=64, description="Square patch side (stored pixels).")
    dim: int = Field(64, ge=8, le=1024, description="Token width.")
    depth: int = Field(4, ge=1, le=24, description="Transformer layers.")
    heads: int = Field(4, ge=1, le=16, description="Attention heads (divide dim).")
    mlp_ratio: int = Field(2, ge=1, le=8, description="Feed-forward width / token width.")
    embedding_dim: int = Field(16, ge=2, le=512, description="contrastive: embedding size.")
    temperature: float = Field(0.1, gt=0, le=10, description="contrastive: InfoNCE temperature.")
    neighbours: int = Field(
        4,
        ge=1,
        le=100,
        description="contrastive: a positive is one of an anchor's k nearest training poses.",
    )
    epochs: int = Field(40, ge=1, le=10000, description="Most passes over the training pairs.")
    patience: int = Field(
        6,
        ge=1,
        le=1000,
        description="Early stop after this many epochs without a better validation error.",
    )
    batch_size: int = Field(64, ge=2, le=4096, description="Pairs per step.")
    lr: float = Field(1e-3, gt=0, le=1, description="AdamW learning rate (cosine decay).")
    weight_decay: float = Field(1e-4, ge=0, le=1, description="AdamW weight decay.")
    validation_episodes: int = Field(
        20, ge=1, description="The last collected episodes (by id) are the validation set."
    )
    seed: int = Field(0, ge=0, description="Initialisation and batch order.")
    threads: int = fit_threads()
    objects: list[str] = Field(
        default_factory=list, description="Pairs of these objects only (default: all collected)."
    )

    @model_validator(mode="after")
    def _heads_divide_dim(self):
        if self.dim % self.heads:
            raise ValueError(f"dim: {self.dim} is not a multiple of heads ({self.heads})")
        return self


class TCNParams(BaseModel):
    """The compliant-hand paper's TCN (Sec. IV-A, after Bai et al.): residual blocks of dilated
    causal 1-D convolutions over the K encoded F/T samples, then FC and tanh (f_sl, regressing
    e = (x, y, theta)) or a sigmoid (the insertion classifier)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    task: Literal["localisation", "classifier"] = Field(
        "localisation",
        description="localisation: e from a glance on the surface (MSE); classifier: inside the hole or not (BCE), on balanced classes.",
    )
    channels: int = Field(128, ge=4, le=1024, description="Channels of every residual block.")
    blocks: int = Field(3, ge=1, le=8, description="Residual blocks; block i dilates by 2**i.")
    kernel_size: int = Field(3, ge=2, le=9, description="Convolution kernel (time steps).")
    dropout: float = Field(0.1, ge=0, lt=1, description="Dropout inside the blocks.")
    epochs: int = Field(200, ge=1, le=100000, description="Most passes over the training glances.")
    patience: int = Field(
        20,
        ge=1,
        le=10000,
        description="Early stop after this many epochs without a better validation loss.",
    )
    min_delta: float = added_later(
        1e-9,
        ge=0,
        lt=1,
        description="Early stop: the least fall of the validation loss that counts as better. A classifier whose classes separate drives its loss towards zero, falling on by more than 1e-9 for its every epoch, and then trains to `epochs` with no better accuracy.",
    )
    batch_size: int = Field(64, ge=2, le=8192, description="Glances per step.")
    lr: float = Field(1e-3, gt=0, le=1, description="Adam learning rate.")
    validation_fraction: float = Field(
        0.15, gt=0, lt=1, description="Share of the training episodes held out for early stopping."
    )
    max_glances_per_object: int | None = Field(
        None, ge=1, description="Training glances per object, the first collected (default: all)."
    )
    max_episodes_per_object: int | None = added_later(
        None,
        ge=1,
        description="Training glances only from each object's first this many collected training episodes (default: all), before max_glances_per_object: a model trained on a share of a collection shared with another recipe (collect.from_recipe).",
    )
    train_glances: int | None = Field(
        None,
        ge=4,
        multiple_of=2,
        description="Classifier: at most this many glances in all (training and validation), half inside the hole and half on its surface, each half spread evenly over the objects (default: the smaller class whole, the larger sampled down to it at random).",
    )
    test_glances: int | None = Field(
        None,
        ge=1,
        description="Held-out test glances used (per group of objects for the classifier), spread evenly over the objects, each's first collected (default: all).",
    )
    seed: int = Field(0, ge=0, description="Initialisation, split and batch order.")
    threads: int = fit_threads()
