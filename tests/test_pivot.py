"""The contact-implicit pivot plan (tactile paper IV-A, eqs. (1)–(6)) and its execution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from insertctl.objects.library import PACKAGE_OBJECTS, load_library
from insertctl.planner.pivot import PivotParams, plan_pivot

LIBRARY = load_library(PACKAGE_OBJECTS)


@pytest.fixture(scope="module")
def plan_m():
    return plan_pivot(LIBRARY["tactile_peg_m"], PivotParams())


def test_the_plan_satisfies_its_constraints_and_ends_upright(plan_m):
    assert plan_m.solved
    res = plan_m.residuals()
    assert res["balance"] < 1e-6  # N and N·m: forces and torques about the pivot cancel
    assert res["cones"] < 1e-6  # every friction cone, every force ≥ 0
    assert res["complementarity"] < 1e-4  # the last relaxation, ε = 1e-5
    assert res["dynamics"] < 1e-9 and res["boundary"] < 1e-9
    assert plan_m.theta[0] == pytest.approx(0, abs=1e-9)
    assert plan_m.theta[-1] == pytest.approx(math.pi / 2, abs=1e-9)
    # contact-implicit: the far edge's support carries the peg at the start and lets go,
    # the top edge lands at the end; the finger pushes in between
    assert plan_m.lam_2[0] > 0.05 and plan_m.lam_2[5:].max() < 1e-3
    assert plan_m.lam_3[-1] > 0.05 and plan_m.lam_3[:-5].max() < 1e-3
    assert plan_m.f_n[1:-5].min() > 1e-3


def test_the_check_catches_a_plan_outside_its_friction_cone(plan_m):
    import copy

    bad = copy.deepcopy(plan_m)
    bad.f_t = bad.f_t + 2.0 * bad.f_n  # beyond μ f_n
    assert bad.residuals()["cones"] > 0.01
    bad = copy.deepcopy(plan_m)
    bad.f_n = bad.f_n * 1.5  # no longer balanced
    assert bad.residuals()["balance"] > 0.01


@pytest.mark.parametrize("peg", ["tactile_peg_s", "tactile_peg_m", "tactile_peg_l"])
def test_the_executed_pivot_ends_upright_in_simulation(peg, tmp_path):
    from insertctl.scene.client import BulletClient
    from insertctl.scene.pivot_rig import PivotRig, PivotRigParams

    params = PivotParams()
    plan = plan_pivot(LIBRARY[peg], params)
    with BulletClient() as c:
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(1 / 240)
        c.setPhysicsEngineParameter(numSolverIterations=150)
        rig = PivotRig(c, LIBRARY[peg], PivotRigParams(), params)
        run = rig.run(plan, 1 / 240)
    assert run.upright and run.final_tilt_deg < 2.0
    # it follows the plan until gravity takes over past the tipping angle
    tipping = math.atan2(LIBRARY[peg].height_mm, LIBRARY[peg].shape.width_mm)
    before = run.theta_planned < tipping - math.radians(10)
    assert np.abs(run.theta[before] - run.theta_planned[before]).max() < math.radians(5)
    if peg == "tactile_peg_m":
        from insertctl.report.tactile import pivot_figure

        pivot_figure(plan, run, tmp_path / "pivot.png")
        assert (tmp_path / "pivot.png").stat().st_size > 10_000


def test_without_the_finger_the_peg_stays_lying():
    """The rig is not upright by itself: a plan with no force leaves the peg on the table."""
    from insertctl.scene.client import BulletClient
    from insertctl.scene.pivot_rig import PivotRig, PivotRigParams

    plan = plan_pivot(LIBRARY["tactile_peg_m"], PivotParams())
    plan.f_n[:] = 0.0
    plan.f_t[:] = 0.0
    plan.gap_m[:] = 0.03  # the finger moves along the plan 30 mm off the face
    with BulletClient() as c:
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(1 / 240)
        rig = PivotRig(
            c,
            LIBRARY["tactile_peg_m"],
            PivotRigParams(),
            PivotParams(table_friction=1.0, finger_friction=1.0),
        )
        run = rig.run(plan, 1 / 240)
    assert run.final_tilt_deg > 85.0
