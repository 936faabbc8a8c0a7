"""Preparation for insertion, collaborative paper Sec. V-A: move down until a transient on the
wrist's z force (contact with the surface), then follow an expanding spiral while pushing
gently until a transient in the x-y force (some part of the peg has dropped into the hole), or
until the end face's lowest point has sunk below the surface it touched (it slid in without a
sideways jolt).

The spiral is Archimedean, r = pitch·θ/2π, followed at a constant path speed: the arc length
s(θ) ≈ pitch·θ²/4π, so θ(t) = √(4π·v·t / pitch). The x-y transient is a sideways force above
max(found_factor × baseline, baseline + found_margin_n), the baseline being the mean sideways
force over the spiral's first `baseline_s` (sliding friction on the surface).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from insertctl.later import added_later


class SpiralParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    approach_speed_mm_s: float = Field(10.0, gt=0, description="Descent speed until contact.")
    contact_force_n: float = Field(2.0, gt=0, description="z transient that means contact.")
    push_force_n: float = Field(2.0, gt=0, description="Downward push along the spiral.")
    pitch_mm: float = Field(1.2, gt=0, description="Distance between the spiral's turns.")
    speed_mm_s: float = Field(5.0, gt=0, description="Path speed along the spiral.")
    baseline_s: float = Field(0.5, gt=0, description="Start of the spiral that sets the baseline.")
    found_factor: float = Field(2.0, gt=1, description="Sideways force over baseline: found.")
    found_margin_n: float = Field(1.0, gt=0, description="... and at least this much above it.")
    drop_mm: float = Field(
        1.0,
        gt=0,
        description="Also found: the lowest point of the peg's end face (from the arm's kinematics and the peg's shape) has sunk this far below where it touched the surface (it slid into the hole without a sideways transient).",
    )
    confirm_mm: float | None = added_later(
        None,
        gt=0,
        description="A sideways transient finds the hole only once the end face's lowest point has then sunk this far below the surface it touched, within confirm_s, the spiral held where it felt it; otherwise the spiral goes on (a rim caught or crossed, not a hole), deaf to transients for confirm_s of its path. null: the transient alone finds it (the paper's rule).",
    )
    confirm_s: float = added_later(
        0.5, gt=0, description="How long a transient is held for its confirmation (confirm_mm)."
    )
    max_time_s: float = Field(30.0, gt=0, description="Give up after this long.")
    max_descent_mm: float = Field(
        30.0, gt=0, description="Give up the approach this far below its start (no contact)."
    )


def spiral_offset(t: float, pitch_m: float, speed_m_s: float) -> tuple[float, float]:
    """(dx, dy) from the spiral's centre after t seconds on it."""
    theta = math.sqrt(4 * math.pi * speed_m_s * t / pitch_m)
    r = pitch_m * theta / (2 * math.pi)
    return r * math.cos(theta), r * math.sin(theta)


class SpiralSearch:
    """A state machine fed with the time and the wrist force; gives the tip reference.

    phases: approach → spiral (→ confirm → spiral …) → found (or timeout)."""

    def __init__(self, params: SpiralParams, start_tip, stiffness_n_m: float) -> None:
        self.p = params
        self.start = np.asarray(start_tip, dtype=float)
        self.k = stiffness_n_m
        self.phase = "approach"
        self.free_fz: float | None = None
        self.contact_z = 0.0
        self.surface_z = 0.0  # the tip's height when it touched the surface
        self.t_phase = 0.0
        self.lateral: list[float] = []
        self.baseline = 0.0
        self.offset = (0.0, 0.0)  # the spiral's x-y offset from the start, held once found
        self.found_at: tuple[float, float] | None = None  # (time, sideways force)
        self.t_confirm = 0.0  # when the transient being confirmed was felt
        self.deaf_until = 0.0  # spiral time before which transients are not heeded
        self.rejected = 0  # transients that did not confirm

    def reference(self, t: float, force, tip_z: float | None = None) -> np.ndarray:
        """The tip reference at time t, from the wrist force (and the height of the lowest
        point of the peg's end face, `tip_z`, where known: one that sank below the surface is
        in the hole)."""
        p = self.p
        fz, f_xy = float(force[2]), math.hypot(force[0], force[1])
        if self.free_fz is None:
            self.free_fz = fz
        if self.phase == "approach":
            z = self.start[2] - p.approach_speed_mm_s * 1e-3 * t
            if abs(fz - self.free_fz) > p.contact_force_n:
                self.phase, self.t_phase, self.contact_z = "spiral", t, z
                self.surface_z = tip_z if tip_z is not None else z
            elif t > p.max_time_s or self.start[2] - z > p.max_descent_mm * 1e-3:
                self.phase = "no_contact"  # nothing under the peg, or it went into the hole
            return np.array([self.start[0], self.start[1], z])
        ts = t - self.t_phase
        if self.phase == "spiral":
            if ts <= p.baseline_s:
                self.lateral.append(f_xy)
                self.baseline = float(np.mean(self.lateral))
            elif ts > self.deaf_until and f_xy > max(
                p.found_factor * self.baseline, self.baseline + p.found_margin_n
            ):
                if p.confirm_mm is None or tip_z is None:
                    self.phase, self.found_at = "found", (t, f_xy)
                else:
                    self.phase, self.t_confirm, self.found_at = "confirm", t, (t, f_xy)
            elif tip_z is not None and self.surface_z - tip_z > p.drop_mm * 1e-3:
                self.phase, self.found_at = "found", (t, f_xy)
            elif t > p.max_time_s:
                self.phase = "timeout"
        elif self.phase == "confirm":  # the spiral held where the transient was felt
            if tip_z is not None and self.surface_z - tip_z > p.confirm_mm * 1e-3:
                self.phase = "found"
            elif t - self.t_confirm > p.confirm_s:  # not a hole: on along the spiral
                self.t_phase += t - self.t_confirm  # from where it paused
                self.deaf_until = t - self.t_phase + p.confirm_s
                self.phase, self.found_at = "spiral", None
                self.rejected += 1
            elif t > p.max_time_s:
                self.phase = "timeout"
        if self.phase == "spiral":
            self.offset = spiral_offset(ts, p.pitch_mm * 1e-3, p.speed_mm_s * 1e-3)
        dx, dy = self.offset
        push_z = self.contact_z - p.push_force_n / self.k
        return np.array([self.start[0] + dx, self.start[1] + dy, push_z])
