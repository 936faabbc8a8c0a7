"""Curriculum over object-hole pairs (compliant-hand paper, Sec. III-I and Fig. 4).

Training starts at the first level and draws its episodes' (object, hole) pairs from the
current level only; once the success rate over the last `window` episodes at that level
reaches `threshold`, the next level begins (its window starts empty). The last level is kept
to the end. Without a curriculum the pairs of every level are drawn at random, as the paper's
"random object-hole pairs from episode to episode".
"""

from __future__ import annotations

from collections import deque

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator


class CurriculumLevel(BaseModel):
    model_config = ConfigDict(extra="forbid")
    pairs: list[tuple[str, str]] = Field(
        min_length=1, description="(object, hole shape) pairs of this level."
    )
    why: str = Field("", description="Why these pairs sit at this level.")


class CurriculumParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    levels: list[CurriculumLevel] = Field(min_length=1, description="Easy to hard.")
    threshold: float = Field(
        0.7, gt=0, le=1, description="Success rate over the window that advances a level."
    )
    window: int = Field(10, ge=1, le=1000, description="Episodes the success rate is taken over.")

    @field_validator("levels")
    @classmethod
    def _distinct(cls, levels):
        for i, level in enumerate(levels):
            if len(set(level.pairs)) != len(level.pairs):
                raise ValueError(f"level {i + 1} lists a pair twice")
        return levels


class Curriculum:
    """The current level, the window of outcomes at it, and where each level began."""

    def __init__(self, params: CurriculumParams) -> None:
        self.p = params
        self.level = 0
        self.recent: deque[bool] = deque(maxlen=params.window)
        self.started_at = [0]  # episode index at which each reached level began
        self.episodes = 0

    @property
    def pairs(self) -> list[tuple[str, str]]:
        return list(self.p.levels[self.level].pairs)

    def draw(self, rng: np.random.Generator) -> tuple[str, str]:
        pairs = self.pairs
        return pairs[int(rng.integers(len(pairs)))]

    def record(self, success: bool) -> bool:
        """Count one training episode at the current level; True when this advanced it."""
        self.episodes += 1
        self.recent.append(bool(success))
        full = len(self.recent) == self.p.window
        if full and self.level + 1 < len(self.p.levels):
            if sum(self.recent) / self.p.window >= self.p.threshold:
                self.level += 1
                self.recent.clear()
                self.started_at.append(self.episodes)
                return True
        return False

    def state_dict(self) -> dict:
        return {
            "level": self.level,
            "recent": list(self.recent),
            "started_at": list(self.started_at),
            "episodes": self.episodes,
        }

    def load_state_dict(self, state: dict) -> None:
        self.level = int(state["level"])
        self.recent = deque((bool(v) for v in state["recent"]), maxlen=self.p.window)
        self.started_at = [int(v) for v in state["started_at"]]
        self.episodes = int(state["episodes"])
