"""The unit of work every backend schedules: one whole episode of a stage, of any kind."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STAGE_CODES = {"collect": 1, "eval": 2, "show": 3}


@dataclass(frozen=True)
class EpisodeTask:
    """The unit of work: one whole episode. Its numbers depend only on these fields + the recipe."""

    stage: str
    episode_id: int  # unique within the stage; results are ordered by it
    object_name: str
    object_index: int
    trial: int  # index of the episode for this object; same trial → same initial error
    controller_index: int  # into the stage's controller list

    @property
    def key(self) -> str:
        return f"{self.episode_id:06d}"

    def record(self, controller: str) -> dict:
        """The fields every episode record starts with: which episode this was."""
        return {
            "stage": self.stage,
            "episode_id": self.episode_id,
            "object_name": self.object_name,
            "object_index": self.object_index,
            "trial": self.trial,
            "controller_index": self.controller_index,
            "controller": controller,
        }

    def rngs(self, seed: int) -> tuple[np.random.Generator, np.random.Generator]:
        """(initial-error generator, run generator). The initial error does not depend on the
        controller, so controllers are compared on the same starts."""
        base = [seed, STAGE_CODES[self.stage], self.object_index, self.trial]
        init = np.random.default_rng(np.random.SeedSequence(base))
        run = np.random.default_rng(np.random.SeedSequence([*base, self.controller_index + 1]))
        return init, run
