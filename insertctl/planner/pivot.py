"""Contact-implicit trajectory optimisation (CITO) of the tactile paper's pivoting (Sec. IV-A,
eqs. (1)–(6)): a peg lying on the table is rotated upright about its bottom edge by a finger
pushing on its far end face, in slipping contact, while table friction holds the pivot edge.

The problem lives in SE(2), the vertical plane through the peg's axis. Peg frame: origin at
the pivot edge, x along the peg's length L, y across its width W; the peg is turned by θ about
the pivot (θ = 0 lying, θ = π/2 standing on its end face). The pivot edge rests on the table,
whose reaction λ = (λx, λz) lies in its friction cone. Quasi-static, as the paper's planner: at every knot the forces
balance and the torques about the pivot cancel.

Per knot t (eqs. in brackets):

- bounds (1): 0 ≤ θ ≤ π/2, the finger on the face (s ∈ [s_min, W − s_min]), 0 ≤ f_n ≤ f_max,
  0 ≤ ω ≤ ω_max;
- distance complementarity (2): for the finger, its gap g ≥ 0 to the end face against its
  normal force f_n ≥ 0; for the far bottom edge (L, 0), its height L sin θ against its
  support λ2; for the top edge (0, W), its height W cos θ against λ3 (where the peg lands);
- friction (3): |f_t| ≤ μ_f f_n at the finger, |λx| ≤ μ_g λz at the pivot;
- control (4): the finger's force is what the wrist's stiffness can give, f_n ≤ f_max;
- balance (5): Σ F = 0 and Σ τ = 0 about the pivot, gravity at the peg's centre;
- dynamics (6d): θ_{t+1} = θ_t + dt ω_t and s_{t+1} = s_t + dt (v⁺_t − v⁻_t);
- slipping contact (6e): v⁺ ⊥ (μ_f f_n − f_t), v⁻ ⊥ (μ_f f_n + f_t): the finger slides
  along the face only where friction is at the cone's edge, against the sliding;
- boundary (6b): θ_0 = 0, θ_T = π/2.

Every complementarity a ⊥ b (a, b ≥ 0) is relaxed to a·b ≤ ε, with ε driven down over a few
IPOPT solves, each warm-started from the last (the relaxed complementarity of the paper's
refs. [18, 19]). Objective (6a): finger force, jerk of the rotation, sliding, and the residual
complementarity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from insertctl.units import GRAVITY


class PivotParams(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    knots: int = Field(40, ge=4, le=400, description="Knots T of the trajectory.")
    duration_s: float = Field(4.0, gt=0, le=60, description="Time from lying to upright.")
    finger_friction: float = Field(
        1.0, gt=0, le=3, description="μ_f between finger (rubber tip) and peg."
    )
    table_friction: float = Field(
        1.0, gt=0, le=3, description="μ_g between peg and table (a rubber mat)."
    )
    friction_margin: float = Field(
        0.7,
        gt=0,
        le=1,
        description="The plan uses this fraction of every friction coefficient, so that the executed contacts stay inside their real cones.",
    )
    max_force_n: float = Field(3.0, gt=0, le=100, description="f_max, the finger's push.")
    max_rate_deg_s: float = Field(60.0, gt=0, le=1000, description="ω_max.")
    face_margin_mm: float = Field(2.0, ge=0, description="The finger stays this far from the face's edges.")  # fmt: skip
    epsilons: tuple[float, ...] = Field(
        (1e-2, 1e-3, 1e-4, 1e-5),
        description="Complementarity relaxation ε of successive solves (N·m and N·m/s units).",
    )
    tolerance: float = Field(1e-6, gt=0, description="Check: largest residual accepted (balance, cones; N, N·m).")  # fmt: skip


@dataclass
class PivotPlan:
    """The solved trajectory, per knot (arrays of T + 1; v⁺, v⁻ and ω of T)."""

    t_s: np.ndarray
    theta: np.ndarray
    s_m: np.ndarray  # the finger's contact along the end face (peg y)
    gap_m: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    lam_x: np.ndarray
    lam_z: np.ndarray
    lam_2: np.ndarray
    lam_3: np.ndarray
    v_plus: np.ndarray
    v_minus: np.ndarray
    omega: np.ndarray
    length_m: float
    width_m: float
    mass_kg: float
    params: PivotParams
    solved: bool
    solve_s: float

    def finger_world(self) -> np.ndarray:
        """The finger's contact point (x, z) in the plane, pivot at the origin, per knot."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        bx, by = self.length_m + self.gap_m, self.s_m
        return np.stack([c * bx - s * by, s * bx + c * by], axis=1)

    def finger_force_world(self) -> np.ndarray:
        """The finger's force on the peg (x, z), per knot: −f_n along the face's normal,
        f_t along the face."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        return np.stack([-c * self.f_n - s * self.f_t, -s * self.f_n + c * self.f_t], axis=1)

    def residuals(self) -> dict[str, float]:
        """Largest violation of each constraint family (0 where satisfied)."""
        p, L, W, m = self.params, self.length_m, self.width_m, self.mass_kg
        c, s = np.cos(self.theta), np.sin(self.theta)
        F = self.finger_force_world()
        fx = F[:, 0] + self.lam_x
        fz = F[:, 1] + self.lam_z + self.lam_2 + self.lam_3 - m * GRAVITY
        tau = (L * self.f_t + self.s_m * self.f_n + L * c * self.lam_2
               - W * s * self.lam_3 - m * GRAVITY * (L / 2 * c - W / 2 * s))  # fmt: skip
        mu_f, mu_g = p.friction_margin * p.finger_friction, p.friction_margin * p.table_friction
        cone = np.concatenate([
            np.abs(self.f_t) - mu_f * self.f_n,
            np.abs(self.lam_x) - mu_g * self.lam_z,
            -np.minimum.reduce([self.f_n, self.lam_2, self.lam_3, self.gap_m]),
        ])  # fmt: skip
        comp = np.concatenate([
            self.gap_m * self.f_n, L * s * self.lam_2, W * c * self.lam_3,
            self.v_plus * (mu_f * self.f_n - self.f_t)[:-1],
            self.v_minus * (mu_f * self.f_n + self.f_t)[:-1],
        ])  # fmt: skip
        dt = p.duration_s / p.knots
        dyn = np.concatenate([
            self.theta[1:] - self.theta[:-1] - dt * self.omega,
            self.s_m[1:] - self.s_m[:-1] - dt * (self.v_plus - self.v_minus),
        ])  # fmt: skip
        return {
            "balance": float(np.abs(np.concatenate([fx, fz, tau])).max()),
            "cones": float(max(0.0, cone.max())),
            "complementarity": float(np.abs(comp).max()),
            "dynamics": float(np.abs(dyn).max()),
            "boundary": float(max(abs(self.theta[0]), abs(self.theta[-1] - math.pi / 2))),
        }


def plan_pivot(spec, params: PivotParams | None = None) -> PivotPlan:
    """The pivot of a box peg (`ObjectSpec`: its height is the length L, its width W), lying
    to upright, solved with IPOPT through casadi."""
    import time

    import casadi as ca

    p = params or PivotParams()
    L, W, m = spec.height_mm * 1e-3, spec.shape.width_mm * 1e-3, spec.mass_g * 1e-3
    T, dt, mg = p.knots, p.duration_s / p.knots, spec.mass_g * 1e-3 * GRAVITY
    mu_f, mu_g = p.friction_margin * p.finger_friction, p.friction_margin * p.table_friction
    margin = p.face_margin_mm * 1e-3
    opti = ca.Opti()
    theta, s, gap = opti.variable(T + 1), opti.variable(T + 1), opti.variable(T + 1)
    f_n, f_t = opti.variable(T + 1), opti.variable(T + 1)
    lx, lz, l2, l3 = (opti.variable(T + 1) for _ in range(4))
    vp, vm, omega = opti.variable(T), opti.variable(T), opti.variable(T)
    eps = opti.parameter()
    c, sn = ca.cos(theta), ca.sin(theta)
    # (1) bounds and (4) the finger's force limit
    opti.subject_to(opti.bounded(0, theta, math.pi / 2))
    opti.subject_to(opti.bounded(margin, s, W - margin))
    opti.subject_to(opti.bounded(0, f_n, p.max_force_n))
    opti.subject_to(opti.bounded(0, omega, math.radians(p.max_rate_deg_s)))
    for x in (gap, l2, l3, vp, vm):
        opti.subject_to(x >= 0)
    opti.subject_to(gap <= 0.01)
    # (6b) boundary, (6d) dynamics
    opti.subject_to(theta[0] == 0)
    opti.subject_to(theta[T] == math.pi / 2)
    opti.subject_to(theta[1:] == theta[:-1] + dt * omega)
    opti.subject_to(s[1:] == s[:-1] + dt * (vp - vm))
    # (5) quasi-static balance: forces, and torques about the pivot
    fx, fz = -c * f_n - sn * f_t, -sn * f_n + c * f_t
    opti.subject_to(fx + lx == 0)
    opti.subject_to(fz + lz + l2 + l3 - mg == 0)
    opti.subject_to(
        L * f_t + s * f_n + L * c * l2 - W * sn * l3 - mg * (L / 2 * c - W / 2 * sn) == 0
    )
    # (3) friction: the finger's cone and the pivot's
    opti.subject_to(opti.bounded(-mu_f * f_n, f_t, mu_f * f_n))
    opti.subject_to(opti.bounded(-mu_g * lz, lx, mu_g * lz))
    # (2) distance complementarity, (6e) slipping complementarity, relaxed to ≤ ε
    comps = [gap * f_n, L * sn * l2, W * c * l3,
             vp * (mu_f * f_n[:-1] - f_t[:-1]), vm * (mu_f * f_n[:-1] + f_t[:-1])]  # fmt: skip
    for comp in comps:
        opti.subject_to(comp <= eps)
    # (6a) objective: effort, smooth rotation, little sliding, exact complementarity
    jerk = omega[1:] - omega[:-1]
    cost = (ca.sumsqr(f_n) / T + 0.1 * ca.sumsqr(jerk) + ca.sum1(vp + vm) * dt
            + 1e2 * sum(ca.sum1(x) for x in comps))  # fmt: skip
    opti.minimize(cost)
    # initial guess: a steady turn, the finger mid-face, gravity's torque taken by f_n
    guess = np.linspace(0, math.pi / 2, T + 1)
    opti.set_initial(theta, guess)
    opti.set_initial(omega, np.full(T, (math.pi / 2) / p.duration_s))
    opti.set_initial(s, W / 2)
    opti.set_initial(f_n, np.clip(mg * L / W * np.cos(guess), 0.05, p.max_force_n))
    opti.set_initial(lz, mg)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_iter": 3000})
    started = time.perf_counter()
    solved = True
    sol = None
    for e in p.epsilons:
        opti.set_value(eps, e)
        try:
            sol = opti.solve()
        except RuntimeError:
            solved = False
            break
        opti.set_initial(sol.value_variables())
    value = (sol or opti.debug).value
    plan = PivotPlan(
        t_s=np.arange(T + 1) * dt,
        **{k: np.asarray(value(v), dtype=float).ravel() for k, v in dict(
            theta=theta, s_m=s, gap_m=gap, f_n=f_n, f_t=f_t, lam_x=lx, lam_z=lz, lam_2=l2,
            lam_3=l3, v_plus=vp, v_minus=vm, omega=omega).items()},
        length_m=L, width_m=W, mass_kg=m, params=p, solved=solved,
        solve_s=time.perf_counter() - started,
    )  # fmt: skip
    return plan
