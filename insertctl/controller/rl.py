"""The trained RL policies of the compliant-hand paper at evaluation (Sec. III-G, III-H):
`rl`, a_t = pi_phi(o_t, a_{t-1}); `resrl`, eq. (4), a_t = pi_f(f_t) + pi_phi(o_t, a_{t-1}) on
position and pi_phi alone on orientation (pi_phi also fed pi_f's action where the model was
trained so, `residual_sees_prior`). Which one is the trained `td3` model's method; the
policy acts without exploration noise. a_{t-1} is the executed action, reset at each
episode's start (`begin`)."""

from __future__ import annotations

import numpy as np

from insertctl.controller.base import Controller, clip_planar
from insertctl.controller.dfc import direct_force_control
from insertctl.controller.params import RLParams
from insertctl.controller.sl import judge
from insertctl.glance.base import Glance
from insertctl.model.td3 import build_actor
from insertctl.units import deg_to_rad, mm_to_m


class RLController(Controller):
    def __init__(self, params: RLParams, models: dict | None = None) -> None:
        import torch

        rec = (models or {})[params.model]
        self.method = rec["method"]
        self.actor = build_actor(rec["arch"], tuple(rec["actor_hidden"]))
        arrays = rec["arrays"]
        self.actor.load_state_dict(
            {k[len("actor.") :]: torch.from_numpy(np.asarray(v)) for k, v in arrays.items() if k.startswith("actor.")}
        )  # fmt: skip
        self.actor.eval()
        self.mean = np.asarray(arrays["x_mean"], np.float32)
        self.std = np.asarray(arrays["x_std"], np.float32)
        mm, _, deg = rec["step_bounds"]
        self.bounds = np.array([mm_to_m(mm), mm_to_m(mm), deg_to_rad(deg)])
        prior = rec.get("prior")
        self.kp = np.array([mm_to_m(k) for k in prior["kp_mm_per_n"]]) if prior else None
        self.prior_step = mm_to_m(prior["max_step_mm"]) if prior else None
        self.classifier = judge(params, models)
        self.begin()

    def describe(self) -> str:
        return f"{self.method}: TD3 actor" + (", DFC prior" if self.kp is not None else "")

    def begin(self) -> None:
        self.prev = np.zeros(3, np.float32)

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        import torch

        obs = (np.asarray(glance.encoded, np.float32) - self.mean) / self.std
        prior = np.zeros(3)
        if self.kp is not None:  # eq. (4): pi_f on position, in the actor's scale
            dxy = direct_force_control(glance.pushdown_force_xy, self.kp, glance.flange_yaw)
            prior[:2] = clip_planar(np.array([dxy[0], dxy[1], 0.0]), self.prior_step)[:2]
            prior[:2] /= self.bounds[:2]
        seen = torch.from_numpy(prior.astype(np.float32))[None]  # (an actor that sees it)
        with torch.no_grad():
            a = self.actor(torch.from_numpy(obs)[None], torch.from_numpy(self.prev)[None], seen)
        a = a[0].numpy().astype(np.float64)
        if self.kp is not None:
            a[:2] += prior[:2]
        a = np.clip(a, -1.0, 1.0)
        self.prev = a.astype(np.float32)
        return a * self.bounds
