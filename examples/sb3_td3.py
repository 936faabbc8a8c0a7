"""Train a Stable-Baselines3 TD3 agent on `insertctl/GlanceInsertion-v0`, unchanged.

    pip install -e '.[sb3]'
    python examples/sb3_td3.py --steps 2000 --object cuboid --out sb3_td3.zip

The environment is the compliant-hand paper's insertion task (one step = one haptic glance,
the action (dx, dy, dtheta) in [-1, 1]^3, reward eq. (3)); any recipe with a glance loop works
(`--recipe`, `--variant`, `--set key=value` as on the command line). Progress goes to stdout
every `--log-every` episodes: success rate and mean return over them.
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np


def make_env(args) -> gymnasium.Env:
    import insertctl.envs  # noqa: F401  (registers the environment)

    kwargs = {"overrides": tuple(args.set), "insertion_reward": args.insertion_reward}
    if args.recipe:
        kwargs["recipe"] = args.recipe
    if args.variant:
        kwargs["variant"] = args.variant
    if args.object:
        kwargs["object_name"] = args.object
    return gymnasium.make("insertctl/GlanceInsertion-v0", **kwargs)


def main(argv: list[str] | None = None) -> int:
    from stable_baselines3 import TD3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="Glances to train for.")
    ap.add_argument("--recipe", default=None, help="Recipe (default: Table II's).")
    ap.add_argument(
        "--variant", default=None, help="Recipe variant (default: finger perturbations)."
    )
    ap.add_argument("--object", default=None, help="One object (default: all eval objects).")
    ap.add_argument("--set", action="append", default=[], help="Recipe override key=value.")
    ap.add_argument("--insertion-reward", type=float, default=50.0, help="lambda of eq. (3).")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--log-every", type=int, default=10, help="Episodes per progress line.")
    ap.add_argument("--out", default=None, help="Where to save the trained agent (.zip).")
    args = ap.parse_args(argv)

    env = make_env(args)

    class Progress(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.returns, self.successes, self.ret = [], [], 0.0

        def _on_step(self) -> bool:
            self.ret += float(self.locals["rewards"][0])
            if self.locals["dones"][0]:
                info = self.locals["infos"][0]
                self.returns.append(self.ret)
                self.successes.append(info.get("outcome") == "success")
                self.ret = 0.0
                if len(self.returns) % args.log_every == 0:
                    recent = slice(-args.log_every, None)
                    print(
                        f"episode {len(self.returns)}: success "
                        f"{100 * np.mean(self.successes[recent]):.0f} %, return "
                        f"{np.mean(self.returns[recent]):.1f}, glances {self.num_timesteps}"
                    )
            return True

    model = TD3(
        "MlpPolicy",
        env,
        learning_starts=min(100, args.steps // 2),
        action_noise=NormalActionNoise(np.zeros(3), np.full(3, 0.1)),
        seed=args.seed,
        verbose=0,
    )
    model.learn(total_timesteps=args.steps, callback=Progress())
    if args.out:
        model.save(args.out)
        print(f"saved {args.out}")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
