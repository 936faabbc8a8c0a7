"""A controller maps a glance to a planar action a = (dx_m, dy_m, dyaw_rad) in the hole frame."""

from __future__ import annotations

import numpy as np

from insertctl.glance.base import Glance


class Controller:
    """A glance-loop controller: every hook the glance episode calls, with the defaults of a
    memoryless controller that the ground truth judges."""

    # the insertion classifier that ends its episodes (None: ground truth ends them)
    classifier = None
    # whether an insertion does not end its episodes (a data collector that moves on)
    continues_after_insertion = False
    # `aim(scene) -> move`: the move made once the object is lifted, in place of `act`'s
    # (None: the action as given)
    aim = None

    def bind(self, recipe) -> None:
        """Read what the controller needs of the recipe, once per worker."""

    def describe(self) -> str:
        """One line of what it does, for `insertctl show` ('' where there is nothing to add)."""
        return ""

    def begin(self) -> None:
        """A new episode starts (a controller with a memory, a_{t-1}, forgets it)."""

    def act(self, glance: Glance, rng: np.random.Generator) -> np.ndarray:
        raise NotImplementedError


def clip_planar(action: np.ndarray, max_step_m: float) -> np.ndarray:
    norm = float(np.hypot(action[0], action[1]))
    if norm > max_step_m:
        action = action.copy()
        action[:2] *= max_step_m / norm
    return action
