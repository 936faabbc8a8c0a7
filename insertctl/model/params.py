from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from insertctl.later import added_later
from insertctl.model.curriculum import CurriculumParams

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
    completed_only: bool = Field(
        True,
        description="Fit on the demonstrations that completed the insertion only (the paper's 15 were completed collaborative insertions); false keeps the failed ones too.",
    )
    demonstrations: int | None = Field(
        None,
        ge=1,
        description="Per object, the first this many completed demonstrations in the collect's order (a failed attempt is replaced by the next one; collect more attempts than this); none: every completed one. With completed_only false, the first this many attempts.",
    )
    decimate: int = Field(
        10,
        ge=1,
        le=100,
        description="A second BIC sweep on every n-th sample of each demonstration (10: the 100 Hz samples at 10 Hz), whether the samples' correlation in time drives BIC to large K; its K is reported, the fit keeps every sample. 1: none.",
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


class TD3Params(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    gamma: float = Field(0.95, gt=0, le=1, description="Discount delta of the POMDP's return.")
    tau: float = Field(0.005, gt=0, le=1, description="Polyak rate of the target networks.")
    actor_lr: float = Field(1e-4, gt=0, le=1, description="Adam learning rate, actor.")
    critic_lr: float = Field(1e-3, gt=0, le=1, description="Adam learning rate, critics.")
    batch_size: int = Field(64, ge=1, le=4096, description="Transitions per update.")
    policy_delay: int = Field(2, ge=1, le=100, description="Critic updates per actor update.")
    policy_noise: float = Field(
        0.2, ge=0, le=2, description="Target smoothing noise sigma (action units)."
    )
    noise_clip: float = Field(0.5, ge=0, le=2, description="Target smoothing noise clip c.")
    exploration_noise: float = Field(
        0.1, ge=0, le=2, description="Gaussian exploration noise while training."
    )
    updates_per_step: int = Field(
        4, ge=0, le=1000, description="Gradient steps per environment step (per glance)."
    )
    warmup_transitions: int = Field(
        64, ge=1, description="No updates until the buffer holds this many transitions."
    )
    buffer_size: int = Field(20_000, ge=1, description="Replay capacity (transitions).")
    per_alpha: float = Field(0.6, ge=0, le=1, description="PER priority exponent alpha.")
    per_beta0: float = Field(0.4, ge=0, le=1, description="PER IS exponent at the start.")
    per_beta_steps: int = Field(5000, ge=1, description="Updates over which beta is annealed to 1.")
    train_trunk: bool = Field(
        False,
        description="Also train the actor's TCN trunk (false: the bootstrapped SL trunk stays fixed, the embeddings e~ are stored with each transition and the updates train the FC head only, a fraction of the cost).",
    )
    actor_hidden: tuple[int, int] = Field((256, 256), description="Actor FC layers.")
    critic_hidden: tuple[int, int, int] = Field((128, 128, 64), description="Critic FC layers.")
    error_scale: tuple[float, float, float] = Field(
        (25.0, 25.0, 25.0),
        description="e_t is divided by this before the critic (mm, mm, deg: the drift bounds).",
    )


class RLTrainParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    method: Literal["rl", "resrl"] = Field("resrl", description="rl: pi_phi alone; resrl: eq. (4).")
    episodes: int = Field(320, ge=1, le=100_000, description="Training episodes (the paper: 320).")
    frozen_episodes: int = Field(
        30, ge=0, description="The actor is frozen while the critics learn (the paper: 30)."
    )
    checkpoint_every: int = Field(
        10, ge=1, description="Episodes between checkpoints (at the end of a round)."
    )
    rollout_batch: int = Field(
        4,
        ge=1,
        le=256,
        description="Episodes per round: played with one copy of the actor (by the train stage's workers, in parallel), then learnt from in episode order. The numbers depend on it, never on the number of workers.",
    )
    td3: TD3Params = Field(default_factory=TD3Params, description="The agent's settings.")
    curriculum: CurriculumParams | None = Field(
        None, description="Object-hole levels, easy to hard (None: objects drawn at random)."
    )


class TD3ModelParams(RLTrainParams):
    """A TD3 agent trained in the train stage on the recipe's environment."""

    bootstrap: str | None = Field(
        "bootstrap_tcn",
        description="An SL localisation TCN (a train.models label listed before this one) the actor starts from, as the paper's SL policy on 350 random-policy glances; null: a fresh actor.",
    )
    bootstrap_glances: int = Field(
        350, ge=1, description="Collected glances the actor's head is fitted on (the paper: 350)."
    )
    prior: str = Field(
        "dfc_gain",
        description="resrl: the dfc_gain model (a train.models label) giving K_p of pi_f.",
    )
    prior_max_step_mm: float = Field(10.0, gt=0, description="resrl: pi_f's planar step bound.")
    residual_bootstrap: Literal["sl_minus_prior", "zero"] = added_later(
        "sl_minus_prior",
        description="resrl with a bootstrap: the residual's head fitted so that pi_f + pi_phi starts at SL's action (sl_minus_prior), or pi_phi started at zero so that the prior acts alone; the model's record gives both choices' executed-action error on held-out glances.",
    )
    residual_sees_prior: bool = added_later(
        False,
        description="resrl: the residual's head is also fed pi_f's action on the glance, and the critics score the executed action clip(pi_f + pi_phi) rather than pi_phi's own (false: pi_phi sees the glance and a_{t-1} only, and the critics its own action, which the prior then shifts by what they cannot see).",
    )
    channels: int = Field(32, ge=4, le=1024, description="A fresh actor's TCN channels.")
    blocks: int = Field(3, ge=1, le=8, description="A fresh actor's TCN blocks.")
    seed: int = Field(0, ge=0, description="The agent's seed (added to the recipe's).")

    def required_models(self) -> list[str]:
        return [m for m in (self.bootstrap, self.prior if self.method == "resrl" else None) if m]
