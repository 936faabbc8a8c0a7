"""Train a Stable-Baselines3 PPO agent with a small CNN on `insertctl/TactileInsertion-v0`.

    pip install -e '.[sb3]'
    python examples/sb3_ppo_tactile.py --steps 20000 --object tactile_peg_m --out ppo_tactile.zip

The environment is the tactile paper's insertion after the grasp: the observation is the two
pads' tactile images (2 × 60 × 80 × 3 uint8 at Table II's stored resolution) and the wrist's
wrench; the action the in-hand pose the wrist corrects for (dx, dz mm, dθ deg) and a descent
step. `PadsCNN` reads both pads' images as one 6-channel image and the wrench beside them.
Any tactile_insertion recipe works (`--recipe`, `--variant`, `--set key=value`).
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np
import torch
from torch import nn

try:
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
except ImportError:  # the sb3 extra is not installed
    BaseFeaturesExtractor = nn.Module


class PadsCNN(BaseFeaturesExtractor):
    """Both pads' images stacked as 6 channels through a small CNN, the wrench through a
    linear layer, concatenated."""

    def __init__(self, observation_space: gymnasium.spaces.Dict, features_dim: int = 64) -> None:
        super().__init__(observation_space, features_dim)
        pads, h, w, ch = observation_space["tactile"].shape
        self.cnn = nn.Sequential(
            nn.Conv2d(pads * ch, 16, 5, stride=2), nn.ReLU(),
            nn.Conv2d(16, 32, 3, stride=2), nn.ReLU(),
            nn.AdaptiveAvgPool2d(4), nn.Flatten(),
        )  # fmt: skip
        self.wrench = nn.Linear(6, 16)
        self.out = nn.Sequential(nn.Linear(32 * 16 + 16, features_dim), nn.ReLU())

    def forward(self, obs: dict) -> torch.Tensor:
        x = obs["tactile"].float() / 255.0  # (B, 2, h, w, 3)
        b, pads, h, w, ch = x.shape
        x = x.permute(0, 1, 4, 2, 3).reshape(b, pads * ch, h, w)
        return self.out(torch.cat([self.cnn(x), torch.relu(self.wrench(obs["wrench"]))], dim=1))


def make_env(args) -> gymnasium.Env:
    import insertctl.envs  # noqa: F401  (registers the environments)

    kwargs = {"overrides": tuple(args.set)}
    for key in ("recipe", "variant"):
        if getattr(args, key):
            kwargs[key] = getattr(args, key)
    if args.object:
        kwargs["object_name"] = args.object
    return gymnasium.make("insertctl/TactileInsertion-v0", **kwargs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--recipe", default=None)
    ap.add_argument("--variant", default=None)
    ap.add_argument("--object", default=None)
    ap.add_argument("--set", action="append", default=[], help="a recipe override, key=value")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="ppo_tactile.zip")
    args = ap.parse_args()
    import stable_baselines3 as sb3

    env = make_env(args)
    model = sb3.PPO("MultiInputPolicy", env, n_steps=128, batch_size=32, seed=args.seed,
                    policy_kwargs={"features_extractor_class": PadsCNN}, verbose=1)  # fmt: skip
    model.learn(total_timesteps=args.steps)
    model.save(args.out)
    obs, _ = env.reset(seed=args.seed)
    print("a first action:", np.round(model.predict(obs, deterministic=True)[0], 3))
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
