"""Train a Stable-Baselines3 SAC agent on `insertctl/ImpedanceInsertion-v0`, unchanged.

    pip install -e '.[sb3]'
    python examples/sb3_sac_impedance.py --steps 20000 --out sac_impedance.zip

The environment is the collaborative paper's autonomous phase: after the spiral search has
found the hole (in `reset`), each step is one 100 Hz control period; the action is the
corrective angular velocity of the arm's reference orientation (rad/s), the observation the
wrist's contact wrench. Any collaborative recipe works (`--recipe`, `--set key=value` as on the
command line). Progress goes to stdout every `--log-every` episodes: insertions and mean return.
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--recipe", default=None, help="a collaborative recipe (default: Table I's)")
    ap.add_argument("--set", action="append", default=[], help="a recipe override, key=value")
    ap.add_argument("--axis-error", action="store_true", help="observe the true axis error too")
    ap.add_argument("--log-every", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="sac_impedance.zip")
    args = ap.parse_args()

    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import BaseCallback

    import insertctl.envs  # noqa: F401  (registers the environments)

    kwargs = {"overrides": tuple(args.set), "observe_axis_error": args.axis_error}
    if args.recipe:
        kwargs["recipe"] = args.recipe
    env = gymnasium.make("insertctl/ImpedanceInsertion-v0", **kwargs)

    class Log(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.ret, self.returns, self.inserted = 0.0, [], []

        def _on_step(self) -> bool:
            self.ret += float(self.locals["rewards"][0])
            if self.locals["dones"][0]:
                info = self.locals["infos"][0]
                self.returns.append(self.ret)
                self.inserted.append(bool(info.get("inserted")))
                self.ret = 0.0
                if len(self.returns) % args.log_every == 0:
                    last = slice(-args.log_every, None)
                    print(
                        f"episodes {len(self.returns)}: inserted {sum(self.inserted[last])}/"
                        f"{args.log_every}, mean return {np.mean(self.returns[last]):.3f}"
                    )
            return True

    model = sb3.SAC("MlpPolicy", env, seed=args.seed, verbose=0)
    model.learn(total_timesteps=args.steps, callback=Log())
    model.save(args.out)
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
