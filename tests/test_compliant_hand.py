"""Compliant-hand paper parts: the Model-O-like hand, the glance primitives, the TCN and the
SL controller."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from insertctl import parts
from insertctl.bench.tilt import MEASURABLE_DEG, edge_press
from insertctl.glance.base import PHASE_PRESS, PHASE_PUSHDOWN
from insertctl.recipe.loader import resolve, typed
from insertctl.recipe.schema import Recipe
from insertctl.scene.scene import InsertionScene
from insertctl.units import mm_to_m
from tests.conftest import ROOT, synthetic_glances


def make_recipe(obj="cylinder", hand="model_o", glance="finger_perturbations", **hand_params):
    return typed(
        Recipe.model_validate(
            {
                "name": "h",
                "scene": {"objects": [obj], "hand": {"name": hand, "params": hand_params}},
                "glance": {"name": glance, "params": {"n_bins": 12}},
                "controller": {"name": "random"},
                "physics": {"timestep_s": 1 / 480},
            }
        )
    )


def make_scene(recipe) -> InsertionScene:
    return InsertionScene(recipe, resolve(recipe, Path(".")))


def law_tension(p, servo: float, q, f: int) -> tuple[float, float]:
    """The servo-held tendon's T_f = k_t (s_f - e_f(q)) unclamped, and within [0, the servo's
    limit], from the hand's parameters (the thumb's k_t and limit scaled by its ratio)."""
    ratio = p.thumb_tension_ratio if f == 0 else 1.0
    e = sum(p.pulley_mm[i] * 1e-3 * (q[2 * f + i] - math.radians(p.rest_deg[i])) for i in (0, 1))
    raw = p.tendon_stiffness_n_m * ratio * (servo - e)
    return raw, min(max(raw, 0.0), p.max_tension_n * ratio)


def assert_law_torques(p, tension, q, tau) -> None:
    """tau_j = r_j T_f - k_j (q_j - q0_j) on the six finger joints (the thumb's springs scaled)."""
    for j in range(6):
        scale = p.thumb_tension_ratio if j < 2 else 1.0
        law = p.pulley_mm[j % 2] * 1e-3 * tension[j // 2] - p.spring_nm_rad[j % 2] * scale * (
            q[j] - math.radians(p.rest_deg[j % 2])
        )
        assert tau[j] == pytest.approx(law, rel=1e-9, abs=1e-12)


def test_tendon_torque_law_is_one_batched_call_per_step():
    """tau_j = r_j T_f - k_j (q_j - q0_j) on all six finger joints, written in one call, with
    the servo-held tendon's T_f = k_t (s_f - e_f(q)) within [0, the servo's limit]."""
    recipe = make_recipe()
    with make_scene(recipe) as scene:
        scene.reset("cylinder", np.zeros(5), np.random.default_rng(0))
        hand, c = scene.hand, scene.client
        calls = []
        real = c.setJointMotorControlArray

        def spy(body, joints, mode, **kw):
            calls.append((list(joints), mode, list(kw["forces"])))
            return real(body, joints, mode, **kw)

        c.setJointMotorControlArray = spy
        q = hand.joint_angles(c)
        hand.actuate(c)
        c.setJointMotorControlArray = real
        ((joints, mode, tau),) = calls
        assert joints == hand.finger_joints and mode == c.TORQUE_CONTROL
        p = hand.params
        for f in range(3):
            assert hand.tension[f] == pytest.approx(
                law_tension(p, hand.servo[f], q, f)[1], rel=1e-9
            )
        assert 0 < hand.tension[1] < p.max_tension_n  # holding, neither slack nor saturated
        assert_law_torques(p, hand.tension, q, tau)


def test_the_written_out_torque_law_holds_slack_saturated_and_in_force_mode():
    """actuate spells the three fingers out for speed: over random joint angles and servo
    set-points, slack (T = 0), saturated (T = the limit) and holding tendons, and in force
    mode, its torques are the law's tau_j = r_j T_f - k_j (q_j - q0_j)."""
    from insertctl.scene.model_o import ModelO, ModelOParams

    class Client:  # what actuate uses of a Bullet client
        TORQUE_CONTROL = 1

        def __init__(self, q):
            self.states, self.written = [(v, 0.0, None, 0.0) for v in q], None

        def getJointStates(self, body, joints):  # noqa: N802 (Bullet's name)
            return self.states

        def setJointMotorControlArray(self, body, joints, mode, forces):  # noqa: N802
            self.written = (body, list(joints), mode, list(forces))

    rng = np.random.default_rng(0)
    seen = set()
    for actuator in ("servo", "force"):
        p = ModelOParams(actuator=actuator, spring_nm_rad=(0.12, 0.4), rest_deg=(0, -30))
        hand = ModelO(p)
        hand.body = 7
        for _ in range(200):
            q = rng.uniform(-0.6, 2.0, 6)
            hand.servo = list(rng.uniform(-0.004, 0.012, 3))
            hand.tension = list(rng.uniform(0.0, 120.0, 3))
            set_tension = list(hand.tension)
            client = Client(q)
            hand.actuate(client)
            body, joints, mode, tau = client.written
            assert (body, joints, mode) == (7, hand.finger_joints, Client.TORQUE_CONTROL)
            for f in range(3):
                if actuator == "force":
                    t = set_tension[f]
                else:
                    raw, t = law_tension(p, hand.servo[f], q, f)
                    seen.add("slack" if raw <= 0 else "saturated" if t < raw else "holding")
                assert hand.tension[f] == pytest.approx(t, rel=1e-9, abs=1e-9)
            assert_law_torques(p, hand.tension, q, tau)
    assert seen == {"slack", "saturated", "holding"}


@pytest.mark.parametrize("obj", ["cylinder", "cuboid"])
def test_the_hand_holds_its_object_by_contact_alone(obj):
    """After the grasp no constraint links object and hand (only the wrist's), the fingers
    touch the object, and under gravity it is held for 2 s: not dropped, though it may creep
    (the cuboid slides about 7 mm in the grasp, the cylinder 3)."""
    with make_scene(make_recipe(obj)) as scene:
        scene.reset(obj, np.zeros(5), np.random.default_rng(0))
        c = scene.client
        constraints = [
            c.getConstraintInfo(c.getConstraintUniqueId(i)) for i in range(c.getNumConstraints())
        ]
        assert all(scene.obj not in (info[0], info[2]) for info in constraints)
        touching = [j for j, n in scene.hand.contacts(c).items() if n]
        assert len(touching) >= 3
        before = np.array(scene.in_grasp())
        for _ in range(200):
            scene.tick()
        after = np.array(scene.in_grasp())
        assert np.linalg.norm(after[:3] - before[:3]) < 10e-3
        assert scene.dropped() == ""


def test_the_hand_drops_an_object_without_tension_and_says_so():
    with make_scene(make_recipe("cylinder", tendon_force_n=0.0)) as scene:
        scene.reset(
            "cylinder", np.array([0.03, 0, 0, 0, 0]), np.random.default_rng(0)
        )  # off the hole
        pos, yaw = scene.flange()
        scene.move_to([pos[0], pos[1], pos[2] + 0.04], yaw)
        assert scene.dropped().startswith("dropped:")


def test_an_object_lost_between_glances_ends_the_episode_invalid_even_where_it_drifted():
    """The tables count lost objects: one that left the grasp during the lift and move is an
    invalid episode with its reason, not a drifted one, though it lies past the drift bound."""
    from insertctl.episodes.glance_episode import GlanceEpisode

    recipe = make_recipe("cylinder", glance="vertical_press")
    primitive = parts.GLANCES.get("vertical_press").load()(recipe.glance.params)
    with make_scene(recipe) as scene:
        episode = GlanceEpisode(scene, primitive, recipe)
        episode.begin("cylinder", np.array([0.024, 0, 0, 0, 0]), np.random.default_rng(0))
        assert not episode.done and scene.dropped() == ""
        # out of the fingers, 70 mm beside the hole (the grasp 24 mm): past the 25 mm bound
        _, orn = scene.client.getBasePositionAndOrientation(scene.obj)
        scene.client.resetBasePositionAndOrientation(scene.obj, [0.07, 0.0, 0.03], orn)
        assert episode.advance(np.zeros(3)) is None
        assert scene.evaluate()["drifted"]
        assert episode.outcome == "invalid" and episode.reason.startswith("dropped:")


def test_the_pads_grip_with_their_set_friction_only_once_closed():
    """Lateral, torsional and rolling pad friction are off while the fingers slide closed on
    the object in its jig, and as set (Bullet's spinning and rolling friction, m) once the
    grasp holds it."""
    recipe = make_recipe("cylinder", pad_spin_mm=3.0, pad_roll_mm=1.0, close_s=0.05)
    seen = []
    with make_scene(recipe) as scene:
        step_hand = scene.step_hand

        def spy():
            info = scene.client.getDynamicsInfo(scene.hand.body, scene.hand.finger_joints[1])
            seen.append((info[1], info[6], info[7]))  # lateral, rolling, spinning
            step_hand()

        scene.step_hand = spy
        scene.reset("cylinder", np.zeros(5), np.random.default_rng(0))
        n_close = round(0.05 / scene.dt)
        assert set(seen[:n_close]) == {(0.0, 0.0, 0.0)}
        assert seen[-1] == pytest.approx((2.0, 1e-3, 3e-3))


@pytest.mark.parametrize("glance", ["vertical_press", "arm_tilts", "finger_perturbations"])
def test_every_primitive_pushes_down_then_explores_with_a_fixed_length(glance):
    recipe = make_recipe("cuboid", glance=glance)
    primitive = parts.GLANCES.get(glance).load()(recipe.glance.params)
    p = recipe.glance.params
    lengths = []
    with make_scene(recipe) as scene:
        for x in (0.012, -0.010):
            scene.reset("cuboid", np.array([x, 0.004, 0.05, 0, 0]), np.random.default_rng(1))
            g = primitive.run(scene)
            assert g.contact and not g.inserted
            contact = g.samples[g.phases >= PHASE_PUSHDOWN]
            # the push-down reached the threshold's 80 % (the contact test), as Fz's drop
            assert -g.samples[g.phases == PHASE_PUSHDOWN][:, 2].mean() >= 0.8 * p.pushdown_force_n
            assert (g.phases == PHASE_PRESS).sum() > 0
            assert g.encoded.shape == (12, 6)
            assert g.error[0] == pytest.approx(x, abs=3e-3)
            lengths.append(len(contact))
        dt = scene.sample_dt
    # N samples after the last descent sample (N + 1 with it): the hold and the exploration
    n = round(p.pushdown_hold_s / dt) + round(_exploration_s(glance, p) / dt)
    assert lengths == [n, n]


def _exploration_s(glance: str, p) -> float:
    """How long a primitive explores after the push-down (three directions, three fingers)."""
    return {
        "vertical_press": lambda: p.press_duration_s,
        "arm_tilts": lambda: len(p.directions_deg) * p.tilt_period_s,
        "finger_perturbations": lambda: 3 * p.finger_period_s,
    }[glance]()


def test_the_tables_glances_record_n_plus_one_211_samples_at_100_hz():
    """Every primitive of Table II's recipe: the push-down's 0.3 s and 1.8 s of exploration at
    100 Hz, with the last descent sample N + 1 = 211 (III-C), as the README says."""
    from insertctl.recipe.loader import load_variant

    for variant in ("vertical_press", "arm_tilts", "finger_perturbations"):
        r = typed(load_variant("recipes/compliant_hand/table_ii.yaml", variant, []).recipe)
        p, rate = r.glance.params, r.scene.ft_sensor.rate_hz
        n = round(p.pushdown_hold_s * rate) + round(_exploration_s(r.glance.name, p) * rate)
        assert (rate, n + 1) == (100, 211)


def test_arm_tilts_turn_the_wrist_and_finger_perturbations_the_tendons():
    recipe = make_recipe("cuboid", glance="arm_tilts")
    primitive = parts.GLANCES.get("arm_tilts").load()(recipe.glance.params)
    with make_scene(recipe) as scene:
        scene.reset("cuboid", np.array([0.012, 0.0, 0.0, 0, 0]), np.random.default_rng(1))
        seen = []
        real = scene.command

        def spy(pos, yaw=None, max_force=None, orn=None):
            if orn is not None:
                seen.append(scene.client.getEulerFromQuaternion(orn))
            return real(pos, yaw, max_force, orn=orn)

        scene.command = spy
        primitive.run(scene)
        tilt = np.degrees(np.abs(np.array(seen)[:, :2])).max()
        assert tilt == pytest.approx(recipe.glance.params.tilt_deg, rel=0.05)
    recipe = make_recipe("cuboid", glance="finger_perturbations")
    primitive = parts.GLANCES.get("finger_perturbations").load()(recipe.glance.params)
    with make_scene(recipe) as scene:
        scene.reset("cuboid", np.array([0.012, 0.0, 0.0, 0, 0]), np.random.default_rng(1))
        peaks = []
        hand = scene.hand
        real = hand.perturb
        hand.perturb = lambda extra: (peaks.append(list(extra)), real(extra))
        held = list(hand.held)
        primitive.run(scene)
        peaks = np.array(peaks)
        gain = recipe.glance.params.tension_gain
        # each finger in turn reels in to (1 + gain) of its grasp tension at a still finger,
        # one at a time, and back
        for f in range(3):
            assert peaks[:, f].max() == pytest.approx(gain, rel=0.02)
        assert ((peaks > 1e-6).sum(axis=1) <= 1).all()
        assert peaks[-1] == pytest.approx([0, 0, 0])
        assert hand.servo == pytest.approx(held)


def test_the_exploration_turns_the_object_in_the_compliant_grasp_and_not_in_the_rigid_holder():
    """A glance's explore_tilt: the largest (roll, pitch) turn in the grasp during the
    exploration, from the pose under the push-down (the hand study reports it)."""
    turned = {}
    for hand, glance in (("model_o", "finger_perturbations"), ("rigid_holder", "vertical_press")):
        recipe = make_recipe("cuboid", hand=hand, glance=glance)
        primitive = parts.GLANCES.get(glance).load()(recipe.glance.params)
        with make_scene(recipe) as scene:
            scene.reset("cuboid", np.array([0.012, 0.004, 0.05, 0, 0]), np.random.default_rng(1))
            g = primitive.run(scene)
            assert g.contact
            turned[hand] = math.degrees(g.explore_tilt)
    assert turned["model_o"] > MEASURABLE_DEG and turned["rigid_holder"] < 0.2


def test_the_rigid_holder_keeps_its_object_where_the_grasp_put_it():
    with make_scene(make_recipe("cylinder", hand="rigid_holder", glance="vertical_press")) as scene:
        scene.reset("cylinder", np.array([0.01, 0, 0, 0, 0]), np.random.default_rng(0))
        primitive = parts.GLANCES.get("vertical_press").load()(scene.recipe.glance.params)
        g = primitive.run(scene)
        assert np.abs(np.array(g.in_grasp[:3]) - np.array([0, 0, -0.06])).max() < 5e-4
        assert scene.dropped() == ""


# ---- TCN and SL ----------------------------------------------------------------------------
def test_the_tcn_overfits_a_tiny_batch():
    from insertctl.model.params import TCNParams
    from insertctl.model.tcn import TCNEstimator, fit_tcn, observations

    rows = synthetic_glances(40, 8, np.random.default_rng(0))
    # each glance twice, in other episodes: the validation episodes hold copies of training
    # glances, so early stopping keeps the memorising network
    twin = rows.copy()
    twin["episode_id"] += 100
    rows = pd.concat([rows, twin], ignore_index=True)
    params = TCNParams(
        channels=32, epochs=400, patience=400, lr=3e-3, dropout=0.0, validation_fraction=0.1
    )
    model = fit_tcn(rows, params)
    est = TCNEstimator.from_model(model)
    train = rows[~rows["episode_id"].isin(model["validation_episodes"])]
    err = (
        est.predict(observations(train)) - train[["err_x_mm", "err_y_mm", "err_yaw_deg"]].to_numpy()
    )
    # the training glances (noise, no signal) are memorised: far below the targets' spread
    assert model["curve"][-1]["train_loss"] < 0.05 * model["curve"][0]["train_loss"]
    assert np.abs(err).mean() < 2.0 and np.abs(train["err_x_mm"]).mean() > 5.0
    assert model["arch"]["channels"] == 32 and model["arrays"]["x_mean"].shape == (6,)


def test_the_classifier_separates_two_synthetic_classes_and_the_sl_action_undoes_the_estimate():
    from insertctl.controller.params import SLParams
    from insertctl.controller.sl import SupervisedController
    from insertctl.glance.base import Glance
    from insertctl.model.params import TCNParams
    from insertctl.model.tcn import fit_tcn

    rng = np.random.default_rng(1)
    inside = rng.uniform(size=200) < 0.5
    rows = synthetic_glances(200, 8, rng, inserted=inside, signal="linear")
    obs = np.stack([np.asarray(o).reshape(8, 6) for o in rows["obs"]])
    obs[inside, :, 2] += 3.0  # inside the hole: no push-down force rise
    rows["obs"] = [o.ravel().tolist() for o in obs]
    test = rows.iloc[150:].copy()
    test["split"] = "test"
    rows = pd.concat([rows.iloc[:150], test])
    clf = fit_tcn(rows, TCNParams(task="classifier", channels=16, epochs=60, patience=20))
    assert clf["test"]["train_objects"]["accuracy"] >= 0.95
    loc = fit_tcn(rows, TCNParams(channels=16, epochs=150, patience=30))
    sl = SupervisedController(
        SLParams(max_step_mm=50, max_yaw_step_deg=50), {"tcn": loc, "insertion_classifier": clf}
    )
    g = Glance(obs[160], np.zeros(8), obs[160], np.zeros(2), 0.0, True, 1.0)
    a = sl.act(g, rng)
    est = sl.estimate(g)
    assert a == pytest.approx(-est)
    assert isinstance(sl.classifier.inserted(g), bool)


def test_the_early_stops_min_delta_ends_a_separable_classifiers_fit_sooner():
    """A loss falling towards zero falls on by more than the default 1e-9 for ever; with a
    min_delta the fit stops once an epoch gains less, keeping the best weights it had."""
    from insertctl.model.params import TCNParams
    from insertctl.model.tcn import fit_tcn

    rng = np.random.default_rng(1)
    inside = rng.uniform(size=160) < 0.5
    rows = synthetic_glances(160, 8, rng, inserted=inside, signal="linear")
    obs = np.stack([np.asarray(o).reshape(8, 6) for o in rows["obs"]])
    obs[inside, :, 2] += 3.0
    rows["obs"] = [o.ravel().tolist() for o in obs]
    base = {"task": "classifier", "channels": 16, "epochs": 80, "patience": 5}
    fine = fit_tcn(rows, TCNParams(**base))
    coarse = fit_tcn(rows, TCNParams(**base, min_delta=1e-2))
    assert coarse["epochs"] < fine["epochs"]
    # the kept epoch is the last that gained min_delta; none after it gained as much on it
    losses = [c["val_loss"] for c in coarse["curve"]]
    kept = losses.index(coarse["best_val_loss"])
    assert len(losses) - 1 - kept == 5  # patience
    assert all(v > losses[kept] - 1e-2 for v in losses[kept:])
    assert min(losses[:kept], default=np.inf) > losses[kept]


def test_the_classifiers_probability_of_a_far_off_glance_is_0_or_1_without_overflow():
    import warnings

    from insertctl.model.tcn import TCNEstimator

    est = TCNEstimator.__new__(TCNEstimator)
    est._forward = lambda x: np.array([[-1e4], [-50.0], [0.0], [1e4]], np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # float32's exp overflows past 88
        p = est.probability(np.zeros((4, 8, 6)))
    assert p[0] == pytest.approx(0.0, abs=1e-30) and p[3] == 1.0 and p[2] == 0.5
    assert 0.0 < p[1] < 1e-20


def test_the_classifiers_training_glances_are_capped_half_inside_and_even_over_objects():
    from insertctl.model.params import TCNParams
    from insertctl.model.tcn import classifier_glances, fit_tcn

    rng = np.random.default_rng(2)
    inside = rng.uniform(size=300) < 0.3  # about 90 inside, 210 on the surface
    rows = synthetic_glances(300, 8, rng, inserted=inside)
    rows["object_name"] = np.where(np.arange(300) < 200, "cylinder", "cuboid")
    params = TCNParams(task="classifier", channels=8, epochs=2, patience=2, train_glances=60)
    picked = classifier_glances(rows, params, np.random.default_rng(0))
    assert len(picked) == 60
    assert picked.groupby(["inserted", "object_name"]).size().to_dict() == {
        (False, "cuboid"): 15, (False, "cylinder"): 15, (True, "cuboid"): 15, (True, "cylinder"): 15,
    }  # fmt: skip
    uncapped = classifier_glances(
        rows, params.model_copy(update={"train_glances": None}), np.random.default_rng(0)
    )
    assert len(uncapped) == 2 * int(inside.sum()) and uncapped["inserted"].mean() == 0.5
    clf = fit_tcn(rows, params)  # what fit_tcn trains and validates on: the same 60
    assert clf["n_train"] + clf["n_val"] == 60
    with pytest.raises(ValueError, match="multiple of 2"):
        TCNParams(task="classifier", train_glances=61)


def test_a_tcn_trains_on_each_objects_first_episodes_where_capped():
    """max_episodes_per_object: the glances of each object's first n training episodes (by
    episode id), whatever their glances, then max_glances_per_object within them."""
    from insertctl.model.params import TCNParams
    from insertctl.model.tcn import fit_tcn

    rows = synthetic_glances(200, 8, np.random.default_rng(3))  # 5 glances per episode, 40 episodes
    rows["object_name"] = np.where(np.arange(200) < 120, "cylinder", "cuboid")  # 24 and 16
    rows.loc[rows["episode_id"] == 1, "contact"] = False  # none of episode 1's glances count
    params = TCNParams(channels=8, epochs=1, patience=1, max_episodes_per_object=3)
    fit = fit_tcn(rows, params)
    # cylinder: episodes 0-2 (episode 1's glances unused), cuboid: 24-26
    assert fit["n_train"] + fit["n_val"] == 2 * 5 + 3 * 5
    assert set(fit["validation_episodes"]) <= {0, 2, 24, 25, 26}
    capped = fit_tcn(rows, params.model_copy(update={"max_glances_per_object": 4}))
    assert capped["n_train"] + capped["n_val"] == 8
    assert fit_tcn(rows, TCNParams(channels=8, epochs=1, patience=1))["n_train"] > 25


def test_a_short_object_pushed_up_into_the_hand_still_reaches_the_surface():
    """The gum box (50 mm) is grasped below the palm; a hard press (60 N) pushes it up into
    the hand, as an underactuated finger curls under an upward load. The next glances' floor
    follows it, so each still meets the surface (with the floor where the grasp had put it,
    they stopped short and recorded a descent, like an insertion)."""
    recipe = make_recipe("gum_box", glance="vertical_press")
    params = recipe.glance.params.model_copy(update={"max_descent_mm": 10.0})  # the tables'
    glance = parts.GLANCES.get("vertical_press").load()(params)
    with make_scene(recipe) as scene:
        scene.reset("gum_box", np.array([0.009, 0.005, 0.05, 0, 0]), np.random.default_rng(0))
        start = scene.in_grasp()[2]
        pos, yaw = scene.flange()
        scene.command([pos[0], pos[1], pos[2] - scene.hover_z - 0.02], yaw, 60.0)
        for _ in range(40):
            scene.tick()
        scene.move_to(pos, yaw)
        climbed = scene.in_grasp()[2] - start
        assert climbed > mm_to_m(params.max_descent_mm)
        contacts = []
        for _ in range(2):
            contacts.append(glance.run(scene).contact)
            pos, yaw = scene.flange()
            scene.move_to([pos[0], pos[1], scene.hover_height()], yaw)
        assert scene.pushed_up() == pytest.approx(scene.in_grasp()[2] - start, abs=1e-4)
    assert contacts == [True, True]


def test_the_lift_after_a_glance_does_not_press():
    """A glance ends pressing, its target below the surface; the lift starts from where the
    wrist is, so the wrist never presses harder than the glance did (a lift from the target,
    with the free-space force limit, pressed about 185 N until the target had risen)."""
    recipe = make_recipe("cuboid", glance="finger_perturbations")
    glance = parts.GLANCES.get("finger_perturbations").load()(recipe.glance.params)
    with make_scene(recipe) as scene:
        scene.reset("cuboid", np.array([0.009, 0.005, 0.05, 0, 0]), np.random.default_rng(0))
        free = np.mean([scene.tick()[2] for _ in range(5)])  # in free space: the tare
        assert glance.run(scene).contact
        pos, yaw = scene.flange()
        assert pos[2] < scene.wrist()[2] - 1e-3  # the target is below where the wrist is held
        lift, tick = [], scene.tick

        def recorded():
            sample = tick()
            lift.append(sample[2])
            return sample

        scene.tick = recorded
        scene.move_to([pos[0], pos[1], scene.hover_height()], yaw)
    assert len(lift) > 5
    press = recipe.glance.params.pushdown_force_n
    assert min(lift) > free - 1.5 * press, (free, min(lift))


def test_a_capped_test_set_spreads_over_every_object_not_the_first_collected():
    """The test glances come object by object; a cap of 30 on the novel objects' 60 must
    score both (15 each), not the first one's 30."""
    from insertctl.model.params import TCNParams
    from insertctl.model.tcn import TCNEstimator, fit_tcn, observations
    from insertctl.stats import mean_interval

    rng = np.random.default_rng(2)
    inside = rng.uniform(size=150) < 0.5
    rows = synthetic_glances(150, 8, rng, inserted=inside)
    test = synthetic_glances(90, 8, rng, inserted=rng.uniform(size=90) < 0.3)
    test["split"] = "test"
    test["object_name"] = np.repeat(["cylinder", "gum_box", "wire_roll"], 30)
    test["episode_id"] += 1000
    rows = pd.concat([rows, test], ignore_index=True)
    params = TCNParams(task="classifier", channels=8, epochs=2, patience=2, test_glances=30)
    figures = fit_tcn(rows, params)["test"]
    novel = figures["test_objects"]
    assert figures["train_objects"]["n"] == 30  # the cap counts per group of objects
    assert novel["n"] == 30 and {k: v["n"] for k, v in novel["per_object"].items()} == {
        "gum_box": 15,
        "wire_roll": 15,
    }
    first = test[test["object_name"] != "cylinder"].groupby("object_name").head(15)
    assert novel["inside"] == int(first["inserted"].sum())
    assert novel["correct"] == sum(v["correct"] for v in novel["per_object"].values())
    model = fit_tcn(rows, TCNParams(channels=8, epochs=2, patience=2, test_glances=30))
    loc = model["test"]
    # localisation: its own objects' glances that met the surface
    cylinder = test[test["object_name"] == "cylinder"]
    assert loc["n"] == int((~cylinder["inserted"]).sum()) and set(loc["per_object"]) == {"cylinder"}
    # the mean error's interval is clustered by the episodes the glances came from
    scored = cylinder[~cylinder["inserted"]]
    err = TCNEstimator.from_model(model).predict(observations(scored))
    err = err - scored[["err_x_mm", "err_y_mm", "err_yaw_deg"]].to_numpy()
    pos = np.hypot(err[:, 0], err[:, 1])
    assert loc["episodes"] == scored["episode_id"].nunique() >= 2
    want = mean_interval(pos, scored["episode_id"].to_numpy())
    assert (loc["pos_err_mm"], loc["pos_err_lo_mm"], loc["pos_err_hi_mm"]) == pytest.approx(want)
    assert mean_interval(np.abs(err[:, 2]), scored["episode_id"].to_numpy())[1:] == pytest.approx(
        (loc["orn_err_lo_deg"], loc["orn_err_hi_deg"])
    )


PADS = {"pad_shear_n_m": 700, "pad_travel_mm": 6}  # soft pads on slides (pad_shear_n_m)


def test_the_pads_slide_on_sprung_joints_written_with_the_fingers():
    """pad_shear_n_m: each distal link carries a pad on a prismatic joint along it; actuate reads and writes the six finger joints and the three slides in one call
    each, the slides' force -k_p x - c_p dx/dt (the thumb's times its ratio)."""
    from insertctl.scene.model_o import ModelO, ModelOParams

    recipe = make_recipe(**PADS)
    with make_scene(recipe) as scene:
        scene.reset("cylinder", np.zeros(5), np.random.default_rng(0))
        hand, c = scene.hand, scene.client
        assert len(hand.pad_joints) == 3
        for j in hand.pad_joints:
            info = c.getJointInfo(hand.body, j)
            assert info[2] == c.JOINT_PRISMATIC and info[13] == (0.0, 0.0, 1.0)  # along the link
            assert c.getJointInfo(hand.body, info[16])[0] in hand.finger_joints[1::2]  # distal
            assert c.getDynamicsInfo(hand.body, j)[1] == pytest.approx(PADS_FRICTION)
    p = ModelOParams(**PADS, pad_damping_ns_m=3.0)
    hand = ModelO(p)
    hand.body = 7

    class Client:
        TORQUE_CONTROL = 1

        def __init__(self, states):
            self.states, self.calls = states, []

        def getJointStates(self, body, joints):  # noqa: N802 (Bullet's name)
            self.calls.append(("read", list(joints)))
            return self.states

        def setJointMotorControlArray(self, body, joints, mode, forces):  # noqa: N802
            self.calls.append(("write", list(joints), list(forces)))

    rng = np.random.default_rng(1)
    fingers = [(q, 0.0, None, 0.0) for q in rng.uniform(-0.5, 1.5, 6)]
    slides = [(x, v, None, 0.0) for x, v in rng.uniform(-0.005, 0.005, (3, 2))]
    client = Client(fingers + slides)
    hand.actuate(client)
    (_, read), (_, wrote, forces) = client.calls
    assert read == wrote == hand.finger_joints + hand.pad_joints
    plain = ModelO(ModelOParams())
    plain.body, plain.servo, plain.tension = 7, hand.servo, hand.tension
    alone = Client(fingers)
    plain.actuate(alone)
    assert forces[:6] == alone.calls[1][2]  # the fingers' law as without the pads
    for f, (x, v, *_) in enumerate(slides):
        ratio = p.thumb_tension_ratio if f == 0 else 1.0
        assert forces[6 + f] == pytest.approx(-ratio * (700 * x + 3.0 * v), rel=1e-12)


PADS_FRICTION = 2.0  # ModelOParams.friction's default, the pads' as the links'


def _tables_hand_edge_press(obj: str, offset_m: float, **hand):
    """Table III's hand and physics (the damped joints, Dantzig at 1/300 s), with `hand`'s
    settings on top, pressing `obj` beside the hole edge at 10 N, not seated first."""
    from insertctl.bench.tilt import RECIPE
    from insertctl.recipe.loader import load_recipe, standalone

    sets = [f"scene.hand.params.{k}={v}" for k, v in hand.items()]
    loaded = load_recipe(RECIPE, [*standalone(RECIPE), *sets])
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        return edge_press(scene, obj, offset_m, 10.0, seat=False)


@pytest.mark.parametrize("obj, offset_m", [("cuboid", 0.020), ("cylinder", 0.016)])
def test_on_soft_pads_the_tilted_object_comes_back_when_released(obj, offset_m):
    """The tables' hand on soft pads (pad_shear_n_m 700 N/m): pressed beside the hole edge the
    object tilts in the grasp by degrees, the pads shearing along the fingers, and released it
    comes back to within half of that; on the same hand without the pads it hardly tilts."""
    before, pressed, after = _tables_hand_edge_press(obj, offset_m, **PADS)
    tilt = np.hypot(*(pressed - before))
    assert tilt > 2 * MEASURABLE_DEG
    assert np.hypot(*(after - before)) < 0.5 * tilt
    before, pressed, _ = _tables_hand_edge_press(obj, offset_m)
    assert np.hypot(*(pressed - before)) < 0.5 * tilt


def _edge_press_cuboid():
    """The cuboid half over the hole (its centre 20 mm off, the hole 41.5 mm wide), pressed
    down at 10 N and lifted off, with the default hand (30 g links), not seated first."""
    recipe = make_recipe("cuboid", glance="vertical_press")
    with make_scene(recipe) as scene:
        return edge_press(scene, "cuboid", 0.020, 10.0, seat=False)


def test_pressed_beside_the_hole_edge_the_object_tilts_in_the_grasp():
    """The unsupported half dips and the object turns in the compliant grasp."""
    before, pressed, _ = _edge_press_cuboid()
    assert np.hypot(*(pressed - before)) > MEASURABLE_DEG  # 1°; the rigid holder under 0.2°


@pytest.mark.xfail(
    strict=True,
    reason="with the default hand, not seated first, the lifted cuboid stays about where the "
    "press left it (python -m insertctl.bench.tilt: none of that hand's unseated presses come "
    "back; the press slides the pads over the object, `slide_mm`). Undamped, the fingers ring "
    "and walk the object further; damped (joint_damping_nms_rad) the grasp is rigid below the "
    "pads' friction limit (0.1 N·m turns the cuboid under 0.01°) and slides beyond it, with no "
    "elastic range for the press to load (README, in-grasp tilt); it came back only while "
    "every lift began with a 185 N press that re-seated it. On soft pads (pad_shear_n_m) it "
    "comes back: test_on_soft_pads_the_tilted_object_comes_back_when_released",
)
def test_pressed_beside_the_hole_edge_the_tilted_object_comes_back_when_released():
    before, pressed, after = _edge_press_cuboid()
    assert np.hypot(*(after - before)) < 0.5 * np.hypot(*(pressed - before))


def test_undamped_fingers_ring_and_walk_the_object_down_joint_damping_stills_them():
    """Table III's hand (140 g links, the distal springs) hung out of contact for 2 s: without
    joint damping the fingers ring with the object in a sustained limit cycle (joint speeds
    of rad/s with nothing touching the object but the pads) and it sinks in the grasp; with
    0.002 N·m·s/rad the grasp is at rest and the object stays where the fingers put it."""
    from insertctl.bench.tilt import hang_creep

    hand = {"link_mass_g": 140, "spring_nm_rad": (0.12, 0.4), "rest_deg": (0, -30)}
    hung = {}
    for damping in (0.0, 0.002):
        recipe = make_recipe(
            "cuboid", glance="vertical_press", joint_damping_nms_rad=damping, **hand
        )
        with make_scene(recipe) as scene:
            hung[damping] = hang_creep(scene, "cuboid", 200)
    assert hung[0.0]["finger_speed_rms_rad_s"] > 1.0 and hung[0.0]["sink_mm"] > 0.3, hung
    assert hung[0.002]["finger_speed_rms_rad_s"] < 0.01 and abs(hung[0.002]["sink_mm"]) < 0.05


def test_the_rigid_holder_does_not_tilt_where_the_hand_does():
    recipe = make_recipe("cuboid", hand="rigid_holder", glance="vertical_press")
    with make_scene(recipe) as scene:
        before, pressed, _ = edge_press(scene, "cuboid", 0.020, 10.0, seat=False)
    assert np.hypot(*(pressed - before)) < 0.2


def test_the_board_is_what_it_claims_blind_hole_included():
    """Rays straight down over a grid: the board's top face everywhere but the hole outline
    (grown by half the clearance), the plug's face at the hole's depth inside it."""
    import shapely
    from shapely.geometry import Point

    recipe = typed(
        Recipe.model_validate(
            {
                "name": "b",
                "scene": {"objects": ["hex_prism"], "hole": {"depth_mm": 25}},
                "controller": {"name": "random"},
            }
        )
    )
    with make_scene(recipe) as scene:
        scene.reset("hex_prism", np.array([0.05, 0.05, 0, 0, 0]), np.random.default_rng(0))
        c = scene.client
        xs = np.linspace(-0.05, 0.05, 41)
        starts = [[x, y, 0.002] for x in xs for y in xs]
        # the hand and object are far off (0.05, 0.05) above; start just above the board
        ends = [[x, y, -0.06] for x, y, _ in starts]
        hits = c.rayTestBatch(starts, ends)
        hole = shapely.buffer(scene.hole.outline, 0)
        for (x, y, _), hit in zip(starts, hits, strict=True):
            z = 0.002 + hit[2] * (-0.062)
            inside = hole.contains(Point(x, y))
            edge = hole.exterior.distance(Point(x, y)) < 1e-3
            if edge or (abs(x - 0.05) < 0.03 and abs(y - 0.05) < 0.03):
                continue  # the rim itself, and the hand's and object's shadow
            if inside:
                assert hit[0] >= 0 and z == pytest.approx(-0.025, abs=1e-3), (x, y, z)
            else:
                assert hit[0] >= 0 and z == pytest.approx(0.0, abs=1e-3), (x, y, z)


def test_the_hold_bench_sorts_lost_episodes_by_cause_and_gives_the_same_rate_on_any_workers():
    """`python -m insertctl.bench.hold` on a tiny scale: one episode of two glances per
    training object, in this process and on two workers."""
    from insertctl.bench import hold

    assert hold.cause({"invalid": False}) is None
    assert hold.cause({"invalid": True, "invalid_reason": "dropped: the object moved"}) == "dropped"
    assert (
        hold.cause({"invalid": True, "invalid_reason": "object speed 2.5 m/s past x"}) == "exploded"
    )
    assert hold.cause({"invalid": True, "invalid_reason": "NaN state"}) == "nan"
    records = [
        {"episode_id": i, "invalid": i == 1, "init_roll_deg": r0, "init_pitch_deg": 0.0}
        for i, r0 in enumerate((0.0, 0.0, 5.0))
    ]
    rows = {
        0: [
            {"grasp_roll_deg": 3.0, "grasp_pitch_deg": 4.0},
            {"grasp_roll_deg": 21.0, "grasp_pitch_deg": 0.0},
        ],  # fmt: skip
        1: [{"grasp_roll_deg": 30.0, "grasp_pitch_deg": 0.0}],
        2: [{"grasp_roll_deg": 5.0, "grasp_pitch_deg": 0.0}],
    }
    # tilts 5, 21, 30 and 0 (episode 2 stays at its initial tilt); only episode 0 is held and
    # tipped past 20 deg, episode 1 is lost
    assert hold.tilt_stats(records, rows) == {
        "tilt_median_deg": 13.0, "tilt_p90_deg": 27.3, "tipped": 1
    }  # fmt: skip
    # a joint within 1 deg of a limit, or past it, rests on it
    assert hold.at_limit([-12.0, 110.1, -29.5, 108.2, 50.0, 109.5], -30.0, 110.0) == [
        "thumb_distal", "finger_a_proximal", "finger_b_distal"
    ]  # fmt: skip
    # a glance that began past 25 mm or 25 deg (the bench runs on; the collect stage stops)
    from insertctl.recipe.schema import EpisodeConfig

    bounds = EpisodeConfig()  # 25 mm, 25 deg
    row = {"err_x_mm": 20.0, "err_y_mm": 14.0, "err_yaw_deg": -24.0}  # 24.4 mm, 24 deg
    assert not hold.past_bounds([row], bounds) and not hold.past_bounds([], bounds)
    assert hold.past_bounds([row, row | {"err_y_mm": 16.0}], bounds)  # 25.6 mm
    assert hold.past_bounds([row | {"err_yaw_deg": -25.5}], bounds)
    one = hold.measure(1, 1, ["episode.max_glances=2"])
    # every episode runs its glances: the drift bounds are lifted
    assert one["glances_per_episode"] == 2 and one["drift_bounds"] == [25.0, 25.0]
    assert one["short_episodes"] == 0
    two = hold.measure(1, 2, ["episode.max_glances=2"])
    assert one["episodes"] == 5 and set(one["per_object"]) == {
        "cylinder", "hex_prism", "elliptical_cylinder", "square_prism", "cuboid"
    }  # fmt: skip
    assert one["drifted"] == sum(v["drifted"] for v in one["per_object"].values())
    posture = one["grasp_posture"]
    assert set(posture) == set(one["per_object"])
    assert all(len(p["joints_deg"]) == 6 for p in posture.values())
    lost = sum(one["lost"].values())
    assert one["held_%"] == round(100 * (5 - lost) / 5, 1)
    assert one["held_lo_%"] <= one["held_%"] <= one["held_hi_%"]
    timing = ("wall_s", "realtime_factor_per_worker", "workers")
    assert {k: v for k, v in one.items() if k not in timing} == {
        k: v for k, v in two.items() if k not in timing
    }


# 100 episodes of 15 glances per primitive: about 2 min each on 2 workers with Dantzig (about
# 4 with the iterations; up to 4x that on a machine 4x slower); CI's test-slow runs the
# tables' own primitive, make test-hold all three
@pytest.mark.slow
@pytest.mark.parametrize(
    "primitive",
    [
        pytest.param("vertical_press", marks=pytest.mark.hold),
        pytest.param("arm_tilts", marks=pytest.mark.hold),
        "finger_perturbations",
    ],
)
def test_the_tables_hand_holds_its_object_through_15_glances_in_99_of_100_episodes(primitive):
    """The hold bench on Table II's glances (each variant's overrides of its recipe): 20
    seeded collect episodes per training object, every one run through all 15 glances with
    the recipe's pressing forces; a drop or a blown-up state loses the episode."""
    import json

    import yaml

    from insertctl.bench import hold

    table_ii = yaml.safe_load((hold.RECIPE.parent / "table_ii.yaml").read_text())
    table_iii = yaml.safe_load(hold.RECIPE.read_text())
    # the bench runs Table III's recipe: since both moved to Bullet's Dantzig solver, the same
    # hand and physics as Table II's again
    assert table_ii["scene"]["hand"] == table_iii["scene"]["hand"]
    assert table_ii["physics"] == table_iii["physics"]
    overrides = [f"{k}={json.dumps(v)}" for k, v in table_ii["variants"][primitive].items()]
    if not overrides:  # the recipe's own glance: finger perturbations, as Table III's
        assert table_ii["glance"] == table_iii["glance"]
    out = hold.measure(20, 2, overrides)
    assert out["episodes"] == 100 and out["short_episodes"] == 0
    assert out["held_%"] >= 100 * hold.TARGET, out["lost"]


def test_a_grasp_that_never_held_its_object_is_lost_at_the_reset_with_its_reason():
    """Table V's hand on a hex prism tilted 6.3 and 8.3 deg: the fingers close but do not
    hold it, and the reset says so (it used to fall a second unseen, until the first
    sample found it metres down); the same object upright is held. Through the environment
    the episode ends invalid at once, with the reason."""
    from insertctl.envs.glance_insertion import GlanceInsertionEnv
    from insertctl.recipe.loader import load_recipe
    from insertctl.scene.scene import InvalidEpisode

    loaded = load_recipe(Path("recipes/compliant_hand/table_v.yaml"), ["scene.objects=[hex_prism]"])
    tilted = np.array([0.0, 0.0, 0.0, math.radians(6.3), math.radians(8.3)])
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        with pytest.raises(InvalidEpisode, match=r"^dropped: .* as the fingers closed on it"):
            scene.reset("hex_prism", tilted, np.random.default_rng(2))
        scene.reset("hex_prism", np.zeros(5), np.random.default_rng(2))
        assert scene.dropped() == ""
        primitive = parts.GLANCES.get(loaded.recipe.glance.name).load()(loaded.recipe.glance.params)
        env = GlanceInsertionEnv.around(scene, primitive, typed(loaded.recipe))
        _, info = env.reset(options={"object_name": "hex_prism", "error": tilted})
        assert info["outcome"] == "invalid" and "as the fingers closed" in info["reason"]
        assert info["n_glances"] == 0


@pytest.mark.parametrize("settle_mm", [None, 0.01])
def test_a_move_between_glances_changes_the_label_by_the_action_under_the_flanges_yaw(settle_mm):
    """Table II's finger perturbations on the cylinder from (6 mm, -4 mm, 8°) off the hole,
    the flange turned by the yaw error: after the first glance the wrist moves by (-4 mm,
    +4 mm, -5°), in the hole's frame as SL's action -ẽ is. The next glance's label is the
    first one plus the action, by hand (2, 0, 3°): the label and the action share their
    frame, and the glance leaves the object where it was in the grasp (the label before a
    glance stands for the object at the move after it). With the robot's settle the wrist
    arrives before the label is read; without it the move ends with its ramp and the wrist
    behind, 0.5 mm at 50 mm/s, so that the label misses the object by that much."""
    from insertctl.episodes.glance_episode import GlanceEpisode
    from insertctl.recipe.loader import load_variant

    overrides = [] if settle_mm is None else [f"scene.robot.params.settle_mm={settle_mm}"]
    recipe = typed(load_variant(ROOT / "recipes/compliant_hand/table_ii.yaml", "finger_perturbations", overrides).recipe)  # fmt: skip
    with InsertionScene(recipe, resolve(recipe, ROOT)) as scene:
        primitive = parts.GLANCES.get(recipe.glance.name).load()(recipe.glance.params)
        episode = GlanceEpisode(scene, primitive, recipe)
        error0 = np.array([mm_to_m(6.0), mm_to_m(-4.0), math.radians(8.0), 0.0, 0.0])
        episode.begin("cylinder", error0, np.random.default_rng(0))
        first = np.array(episode.before)
        assert first == pytest.approx([6.0, -4.0, 8.0], abs=0.05)  # the grasp holds the draw
        assert scene.flange()[1] == pytest.approx(math.radians(8.0), abs=1e-6)
        episode.advance(np.array([mm_to_m(-4.0), mm_to_m(4.0), math.radians(-5.0)]))
        off = np.array(episode.before) - np.array([2.0, 0.0, 3.0])
        if settle_mm is None:
            assert 0.3 < math.hypot(off[0], off[1]) < 0.7
        else:
            assert math.hypot(off[0], off[1]) < 0.05 and abs(off[2]) < 0.05
