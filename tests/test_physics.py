"""The recipe's Bullet settings reach Bullet: the constraint solver and its regularisation."""

from __future__ import annotations

import pytest

from insertctl.recipe.schema import PhysicsConfig
from insertctl.scene.client import BulletClient
from insertctl.scene.scene import configure_physics

DT = 1 / 240
BOXES = 6  # a stack of 1 kg cubes of 10 cm on the ground


def stack_sag(
    client: BulletClient, physics: PhysicsConfig, seconds: float = 1.0, before=None
) -> float:
    """How far a stack of cubes, dropped into place, has sunk below its resting height (m):
    each solver iteration passes a contact impulse one cube further down, so a solver that
    does not converge lets the stack sink into itself. `before`: a recipe's physics that
    configured the same world first."""
    client.resetSimulation()
    if before is not None:
        configure_physics(client, before, DT)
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


def test_a_later_recipe_gets_bullets_defaults_back():
    """configure_physics sets the solver and the constraint force mixing every time, so
    nothing carries over: neither to a world configured again nor across resetSimulation."""
    plain = PhysicsConfig(solver_iterations=2)
    other = PhysicsConfig(solver_iterations=2, solver="dantzig", global_cfm=1e-3)
    with BulletClient() as fresh:
        expected = stack_sag(fresh, plain)
    with BulletClient() as client:
        assert stack_sag(client, plain, before=other) == expected  # the same world
        stack_sag(client, other)
        assert stack_sag(client, plain) == expected  # after a reset


def test_the_dantzig_solver_leaves_torsional_friction_unsolved():
    """Why the recipe check refuses the hand's pad torsional and rolling friction with it: a
    ball (one contact point, so lateral friction cannot resist a turn about the normal) with
    spinning friction, under a yaw torque below that friction's limit, stays put with
    sequential impulse and turns with Dantzig."""

    def turned(physics: PhysicsConfig) -> float:
        with BulletClient() as c:
            configure_physics(c, physics, DT)
            ground = c.createMultiBody(0, c.createCollisionShape(c.GEOM_PLANE))
            ball = c.createMultiBody(
                1.0, c.createCollisionShape(c.GEOM_SPHERE, radius=0.05), basePosition=[0, 0, 0.05]
            )
            # Bullet multiplies the two bodies' values: up to 0.05 m * 9.81 N about the normal
            c.changeDynamics(ground, -1, spinningFriction=1.0)
            c.changeDynamics(ball, -1, lateralFriction=1.0, spinningFriction=0.05)
            for _ in range(120):
                c.applyExternalTorque(ball, -1, [0, 0, 0.3], c.WORLD_FRAME)
                c.stepSimulation()
            return abs(c.getBaseVelocity(ball)[1][2])

    held = turned(PhysicsConfig(solver_iterations=50))
    spun = turned(PhysicsConfig(solver="dantzig", global_cfm=1e-8))
    assert held < 0.01 and spun > 1.0  # yaw rate (rad/s) after half a second


def test_global_cfm_softens_the_contacts():
    with BulletClient() as client:
        stiff = stack_sag(client, PhysicsConfig(solver="dantzig"))
        soft = stack_sag(client, PhysicsConfig(solver="dantzig", global_cfm=1e-3))
    assert soft > stiff + 1e-3


def test_switching_the_solver_prints_nothing():
    """Bullet prints a banner at a switch, one line of it without flushing: C's stdio holds
    that back where stdout is a pipe (a worker's, CI's log) until the process ends, unless
    the block flushes it. Run in a process of its own, stdout piped."""
    import os
    import subprocess
    import sys
    import textwrap

    from tests.conftest import ROOT

    script = textwrap.dedent(
        """
        from insertctl.recipe.schema import PhysicsConfig
        from insertctl.scene.client import BulletClient
        from insertctl.scene.scene import configure_physics
        with BulletClient() as c:
            for _ in range(2):
                c.resetSimulation()
                configure_physics(c, PhysicsConfig(solver="dantzig"), 1 / 240)
                print("configured", flush=True)
        """
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout == "configured\nconfigured\n" and out.stderr == ""


# the compliant-hand recipes under Dantzig: the solver with its regularisation, and the pads'
# torsional and rolling friction off (it leaves them unsolved); and under the iterations with
# the pads of 3 and 1 mm. The tests set every field themselves, so they hold whichever of the
# two the recipes use.
DANTZIG = [
    "physics.solver=dantzig",
    "physics.global_cfm=1e-8",
    "scene.hand.params.pad_spin_mm=0",
    "scene.hand.params.pad_roll_mm=0",
]
ITERATED = [
    "physics.solver=sequential_impulse",
    "physics.global_cfm=null",
    "scene.hand.params.pad_spin_mm=3",
    "scene.hand.params.pad_roll_mm=1",
]


def test_the_recipe_check_refuses_pad_friction_the_dantzig_solver_would_ignore():
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe, standalone
    from tests.conftest import ROOT

    recipe = ROOT / "recipes" / "compliant_hand" / "table_iii.yaml"
    own = standalone(recipe)  # (its glances are Table II's: a world of its own to change)
    dantzig, pads = DANTZIG[:2], ITERATED[2:]
    with pytest.raises(InvalidInput) as err:  # pads of 3 and 1 mm under Dantzig
        load_recipe(recipe, [*own, *pads, *dantzig])
    for key in ("pad_spin_mm", "pad_roll_mm"):
        assert str(err.value).count(f"scene.hand.params.{key}: Bullet's Dantzig solver") == 1
    with pytest.raises(InvalidInput) as err:
        load_recipe(recipe, [*own, *pads, *dantzig, "scene.hand.params.pad_roll_mm=0"])
    assert "pad_spin_mm" in str(err.value) and "pad_roll_mm" not in str(err.value)
    # without the pads' friction Dantzig is accepted, and with the iterations the pads are solved
    load_recipe(recipe, [*own, *DANTZIG])
    load_recipe(recipe, [*own, *ITERATED])


def test_the_recipe_check_refuses_joint_damping_an_explicit_step_would_blow_up():
    """c dt / I <= 0.4: Table III's 140 g links at 1/360 s take up to 0.0045 N·m·s/rad, the
    default 30 g links at the same step a fifth of that."""
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe, standalone
    from tests.conftest import ROOT

    recipe = ROOT / "recipes" / "compliant_hand" / "table_iii.yaml"
    at_360 = [
        *standalone(recipe),  # (its glances are Table II's: a world of its own to change)
        "physics.timestep_s=0.002777777777777778",
        "scene.hand.params.link_mass_g=140",
    ]
    load_recipe(recipe, [*at_360, "scene.hand.params.joint_damping_nms_rad=0.0045"])
    with pytest.raises(InvalidInput) as err:
        load_recipe(recipe, [*at_360, "scene.hand.params.joint_damping_nms_rad=0.0046"])
    assert "scene.hand.params.joint_damping_nms_rad: 0.0046 is more than" in str(err.value)
    assert "at most 0.00454" in str(err.value)
    with pytest.raises(InvalidInput) as err:  # lighter links, the same damping
        load_recipe(
            recipe,
            [
                *standalone(recipe),
                "scene.hand.params.joint_damping_nms_rad=0.002",
                "scene.hand.params.link_mass_g=30",
                "physics.timestep_s=0.0020833333333333333",
            ],
        )
    assert "with 30 g links (at most 0.0013" in str(err.value)


def test_the_recipe_check_refuses_pad_slides_too_stiff_for_the_step():
    """The pads' explicit springs: k <= m (1 / dt)^2 (omega * dt <= 1), 30 g pads at 1/300 s
    up to 2,700 N/m; heavier pads or a shorter step take more."""
    from insertctl.errors import InvalidInput
    from insertctl.recipe.loader import load_recipe, standalone
    from tests.conftest import ROOT

    recipe = ROOT / "recipes" / "compliant_hand" / "table_iii.yaml"
    own = standalone(recipe)
    load_recipe(recipe, [*own, "scene.hand.params.pad_shear_n_m=2700"])
    with pytest.raises(InvalidInput) as err:
        load_recipe(recipe, [*own, "scene.hand.params.pad_shear_n_m=2800"])
    assert "scene.hand.params.pad_shear_n_m: 2800 N/m is stiffer than" in str(err.value)
    assert "with 30 g pads (at most 2700" in str(err.value)
    load_recipe(
        recipe, [*own, "scene.hand.params.pad_shear_n_m=2800", "scene.hand.params.pad_mass_g=32"]
    )
    # and their damping, explicit too: c dt / m <= 0.4 (30 g at 1/300 s: up to 3.6 N·s/m)
    load_recipe(
        recipe,
        [*own, "scene.hand.params.pad_shear_n_m=700", "scene.hand.params.pad_damping_ns_m=3.6"],
    )
    with pytest.raises(InvalidInput) as err:
        load_recipe(
            recipe,
            [*own, "scene.hand.params.pad_shear_n_m=700", "scene.hand.params.pad_damping_ns_m=3.7"],
        )
    assert "scene.hand.params.pad_damping_ns_m: 3.7 is more than" in str(err.value)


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


def test_the_core_bench_refuses_physics_its_bare_build_would_not_make():
    """Its bare pybullet world sets the step and the solver iterations only: a recipe setting
    more would be compared against other physics."""
    from insertctl.bench.glance_loop import _unreplayed_physics

    assert _unreplayed_physics(PhysicsConfig(timestep_s=0.005, solver_iterations=80)) == []
    assert _unreplayed_physics(PhysicsConfig(solver="dantzig", global_cfm=1e-8)) == [
        "solver",
        "global_cfm",
    ]
    assert _unreplayed_physics(PhysicsConfig(cone_friction=False)) == ["cone_friction"]


def test_the_glances_bench_compares_solvers_by_override():
    """`python -m insertctl.bench.glances --set ...` builds its scenes with the overrides after
    the variant's own: Table II's recipe under the iterations with pads, and under Dantzig
    without them."""
    from insertctl.bench import glances

    for overrides, solver, pad in (
        (ITERATED, "sequential_impulse", 3.0),
        (DANTZIG, "dantzig", 0.0),
    ):
        scene, glance = glances._scene("arm_tilts", overrides)
        try:
            assert scene.recipe.physics.solver == solver
            assert scene.recipe.scene.hand.params.pad_spin_mm == pad
            assert type(glance).__name__ == "ArmTilts"
        finally:
            scene.close()


def test_two_clients_in_one_process_keep_their_worlds_apart_and_a_closed_one_fails():
    """The first client calls pybullet unbound (its id is the default 0), any other through
    its id; a closed client's calls fail, even once a new client has taken its id."""
    import pybullet

    with BulletClient() as a, BulletClient() as b:
        assert a.id != b.id
        shape = b.createCollisionShape(b.GEOM_SPHERE, radius=0.1)
        b.createMultiBody(1.0, shape)
        assert (a.getNumBodies(), b.getNumBodies()) == (0, 1)
        first = min((a, b), key=lambda c: c.id)
        first.getNumBodies()  # cached
        first.close()
        with BulletClient() as c:  # takes the freed id
            c.createMultiBody(1.0, c.createCollisionShape(c.GEOM_SPHERE, radius=0.1))
            c.createMultiBody(1.0, c.createCollisionShape(c.GEOM_SPHERE, radius=0.1))
            with pytest.raises(pybullet.error):
                first.getNumBodies()
            assert c.getNumBodies() == 2
