"""The recipe's Bullet settings reach Bullet: the constraint solver and its regularisation."""

from __future__ import annotations

import pytest

from insertctl.recipe.schema import PhysicsConfig
from insertctl.scene.client import BulletClient
from insertctl.scene.scene import configure_physics

DT = 1 / 240
BOXES = 6  # a stack of 1 kg cubes of 10 cm on the ground


def stack_sag(client: BulletClient, physics: PhysicsConfig, seconds: float = 1.0) -> float:
    """How far a stack of cubes, dropped into place, has sunk below its resting height (m):
    each solver iteration passes a contact impulse one cube further down, so a solver that
    does not converge lets the stack sink into itself."""
    client.resetSimulation()
    configure_physics(client, physics, DT)
    ground = client.createCollisionShape(client.GEOM_PLANE)
    client.createMultiBody(0, ground)
    cube = client.createCollisionShape(client.GEOM_BOX, halfExtents=[0.05, 0.05, 0.05])
    top = None
    for i in range(BOXES):
        top = client.createMultiBody(1.0, cube, basePosition=[0, 0, 0.05 + 0.1 * i])
    for _ in range(round(seconds / DT)):
        client.stepSimulation()
    return 0.05 + 0.1 * (BOXES - 1) - client.getBasePositionAndOrientation(top)[0][2]


def test_the_dantzig_solver_solves_each_step_where_few_iterations_do_not_converge():
    with BulletClient() as client:
        few = stack_sag(client, PhysicsConfig(solver_iterations=2))
        many = stack_sag(client, PhysicsConfig(solver_iterations=200))
        dantzig = PhysicsConfig(solver_iterations=2, solver="dantzig", global_cfm=1e-8)
        direct = stack_sag(client, dantzig)
        # a cube's four contact points on the one below make the matrix singular: without
        # the regularisation Bullet's Dantzig solve fails and falls back to two iterations
        fallback = stack_sag(client, dantzig.model_copy(update={"global_cfm": None}))
    assert few > 1000 * many  # two iterations leave the stack sinking into itself
    assert direct == pytest.approx(many, abs=5e-5)  # the direct solve needs no iterations
    assert fallback > 100 * many


def test_a_later_recipe_in_the_same_client_gets_bullets_defaults_back():
    """resetSimulation puts Bullet back on sequential impulse and keeps the constraint force
    mixing: configure_physics sets both every time, so nothing carries over between recipes."""
    plain = PhysicsConfig(solver_iterations=2)
    with BulletClient() as fresh:
        expected = stack_sag(fresh, plain)
    with BulletClient() as client:
        stack_sag(client, PhysicsConfig(solver_iterations=2, solver="dantzig", global_cfm=1e-3))
        assert stack_sag(client, plain) == expected


def test_global_cfm_softens_the_contacts():
    with BulletClient() as client:
        stiff = stack_sag(client, PhysicsConfig(solver="dantzig"))
        soft = stack_sag(client, PhysicsConfig(solver="dantzig", global_cfm=1e-3))
    assert soft > stiff + 1e-3


def test_switching_the_solver_prints_nothing(capfd):
    with BulletClient() as client:
        stack_sag(client, PhysicsConfig(solver="dantzig"), seconds=0.05)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_the_solver_fields_at_their_defaults_leave_earlier_runs_fingerprints_as_they_were():
    """`physics.solver` and `physics.global_cfm` came after the quickstart was run: at their
    defaults its collect fingerprint is still the committed run's (so `--resume` goes on),
    and another value changes it."""
    import json

    from insertctl.recipe.loader import load_variant
    from insertctl.stages import Context
    from tests.conftest import ROOT

    run = ROOT / "results" / "quickstart" / "manifest.json"
    committed = json.loads(run.read_text())["stages"]["collect"]["fingerprint"]

    def collect(*overrides):
        loaded = load_variant(ROOT / "recipes" / "quickstart.yaml", None, list(overrides))
        return Context(loaded, ROOT / "unused", 1, False, True).fingerprint("collect")

    defaults = ("physics.solver=sequential_impulse", "physics.global_cfm=null")
    assert collect() == collect(*defaults) == committed
    assert collect("physics.solver=dantzig") != committed
    assert collect("physics.global_cfm=1e-8") != committed
