"""`insertctl show`: one eval episode, glance by glance, optionally rendered to a GIF with
the CPU renderer or watched in the pybullet window. Trial k of an object and controller is the
eval stage's episode with the same seeds, so a row of the table can be watched."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from insertctl import parts
from insertctl.atomic import write_atomic
from insertctl.envs.impedance_insertion import ImpedanceInsertionEnv, scheme_policy
from insertctl.episodes.glance_episode import run_episode
from insertctl.episodes.kind import build_controllers
from insertctl.recipe.loader import Loaded
from insertctl.scene.camera import pads_beside, rgb_frame
from insertctl.scene.scene import InsertionScene
from insertctl.stages import Context, load_models, stage_tasks

FRAME_EVERY_TICKS = 5  # 20 frames per simulated second at 100 Hz
WIDTH, HEIGHT = 320, 240


class _Recorder:
    """Wraps the scene's tick to grab a TinyRenderer frame every few samples."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self.frames = []
        self._tick = scene.tick
        self._count = 0
        scene.tick = self.tick

    def tick(self):
        sample = self._tick()
        self._count += 1
        if self._count % FRAME_EVERY_TICKS == 0:
            self.frames.append(self.grab())
        return sample

    def grab(self):
        from PIL import Image

        c = self.scene.client
        # colours tell the object (blue) from the hand (grey) and the board (wood)
        c.changeVisualShape(self.scene.obj, -1, rgbaColor=[0.25, 0.45, 0.85, 1])
        target = self.scene.object_pose()[0]
        return Image.fromarray(
            rgb_frame(c, [target[0], target[1], 0.0], width=WIDTH, height=HEIGHT)
        )


def _pace_to_real_time(scene) -> None:
    """In the pybullet window, run no faster than simulated time so the motion can be followed."""
    import time

    tick = scene.tick
    start = time.perf_counter()

    def paced():
        sample = tick()
        ahead = scene.time_s - (time.perf_counter() - start)
        if ahead > 0:
            time.sleep(ahead)
        return sample

    scene.tick = paced


def _controller(loaded: Loaded, controller_index: int, out: Path, variant: str | None):
    """(the eval stage's controller component, the controller built) with the models of the
    run folder, checked as the eval stage checks them: trained with the current settings."""
    comp = loaded.recipe.controllers()[controller_index]
    models = load_models(Context(loaded, out, 1, False, True, variant=variant), [comp])
    ((_, controller),) = build_controllers([comp], models)
    return comp, controller


def show_episode(
    loaded: Loaded,
    object_name: str,
    controller_index: int,
    trial: int,
    record: Path | None,
    gui: bool,
    out: Path,
    variant: str | None = None,
) -> dict:
    recipe = loaded.recipe
    comp, controller = _controller(loaded, controller_index, out, variant)
    glance = parts.GLANCES.get(recipe.glance.name).load()(recipe.glance.params)
    task = _eval_task(loaded, object_name, controller_index, trial)
    print(
        f"eval episode {task.episode_id}: {object_name}, trial {trial}, controller {comp.key}"
        + (f" ({controller.describe()})" if controller.describe() else "")
    )
    with InsertionScene(recipe, {object_name: loaded.objects[object_name]}, gui=gui) as scene:
        recorder = _Recorder(scene) if record else None
        if gui:
            _pace_to_real_time(scene)
        classifier = controller.classifier
        episode, glances = run_episode(scene, task, glance, controller, recipe, classifier)
    for g in glances:
        print(
            f"glance {g['glance'] + 1:2d}: error x {g['err_x_mm']:6.2f} mm  y {g['err_y_mm']:6.2f} mm  yaw {g['err_yaw_deg']:6.2f} deg  f_t ({g['f_x_n']:+.2f}, {g['f_y_n']:+.2f}) N  {'inserted' if g['inserted'] else ''}"
        )
    print(
        f"{object_name} with {comp.key}: {episode['outcome']} after {episode['n_glances']} glance(s), {episode['sim_time_s']:.1f} s simulated"
    )
    if recorder is not None:
        frames = recorder.frames or [recorder.grab()]
        write_atomic(
            record,
            lambda p: frames[0].save(
                p,
                format="GIF",
                save_all=True,
                append_images=frames[1:],
                duration=int(1000 * FRAME_EVERY_TICKS / recipe.scene.ft_sensor.rate_hz),
                loop=0,
            ),
        )
        print(f"wrote {record} ({len(frames)} frames rendered; the GIF merges identical ones)")
    return episode


def show_collaborative(
    loaded: Loaded, object_name: str, controller_index: int, trial: int, record: Path | None,
    out: Path, variant: str | None = None,
) -> dict:  # fmt: skip
    """A collaborative eval trial replayed through `ImpedanceInsertion-v0` with the eval
    stage's seeds and the scheme's model: the search, then a line every half second (tilt off
    the hole's axis, depth, contact force, ω̂), and the outcome; `record`: a GIF of the arm and
    the peg, 20 frames per simulated second."""
    comp, scheme = _controller(loaded, controller_index, out, variant)
    env = ImpedanceInsertionEnv(loaded, render_mode="rgb_array" if record else None)
    frames = []
    try:
        options = {"object_name": object_name, "trial": trial, "controller_index": controller_index}
        obs, info = env.reset(options=options)
        tilt = ", ".join(f"{t:+.1f}" for t in info["start_tilt_deg"])
        print(f"eval trial {trial}: {object_name}, scheme {comp.key}, reference tilted ({tilt})°; "
              f"search: {'found the hole' if info['found'] else info['outcome']}")  # fmt: skip
        act, every = scheme_policy(env, scheme), int(round(0.5 / env.rates.control_dt))
        frame_every = max(1, int(round(0.05 / env.rates.control_dt)))
        done, k = bool(info["outcome"]), 0
        while not done:
            if record and k % frame_every == 0:
                frames.append(env.render())
            action = act(obs, info)
            obs, _, term, trunc, info = env.step(action)
            done, k = term or trunc, k + 1
            if k % every == 0 or done:
                print(f"t {info['time_s']:5.2f} s  tilt {info['tilt_deg']:5.2f}°  depth "
                      f"{info['depth_mm']:6.2f} mm  |F| {float(np.linalg.norm(obs[:3])):5.2f} N  "
                      f"ω̂ ({', '.join(f'{w:+.3f}' for w in np.asarray(action, float))}) rad/s")  # fmt: skip
        if record:
            frames.append(env.render())
    finally:
        env.close()
    print(
        f"{object_name} with {comp.key}: {info['outcome'] or 'timeout'} after {info['time_s']:.2f} s"
    )
    if record:
        _write_gif(record, frames)
    return info


class _StepFrames:
    """Wraps a pybullet client's `stepSimulation` so that every physics step, whoever takes it
    (the pivot, the grasp, the carry, the descent), counts: `grab()` every `every` steps, and
    `tick(t_s)` too (a progress line's chance)."""

    def __init__(self, client, dt: float, grab, tick=None, fps: float = 20.0) -> None:
        self.client, self.grab, self.tick, self.dt = client, grab, tick, dt
        self.every = max(1, int(round(1.0 / (fps * dt))))
        self.frames: list = []
        self.steps = 0
        self._step = client.stepSimulation
        client.stepSimulation = self.step

    def step(self, *args, **kwargs):
        out = self._step(*args, **kwargs)
        self.steps += 1
        if self.steps % self.every == 0:
            if self.grab is not None:
                self.frames.append(self.grab())
            if self.tick is not None:
                self.tick(self.steps * self.dt)
        return out

    def close(self) -> None:
        self.client.stepSimulation = self._step


def _replay(worker, play, task, client, dt: float, grab, tick, fps: float):
    """`play(task)` (the kind's own trial) with every physics step of `client` counted:
    ((its record, its rows), the frames grabbed); the worker closed after."""
    frames = _StepFrames(client, dt, grab, tick, fps)
    try:
        return play(task), frames.frames
    finally:
        frames.close()
        worker.close()


def _eval_task(loaded: Loaded, object_name: str, controller_index: int, trial: int):
    """The eval stage's own task: the same id and seeds, so the same episode."""
    (task,) = [
        t
        for t in stage_tasks(loaded, "eval")[0]
        if (t.object_name, t.controller_index, t.trial) == (object_name, controller_index, trial)
    ]
    return task


def _pose(values) -> str:
    return f"dx {values[0]:+.2f} mm, dz {values[1]:+.2f} mm, dθ {values[2]:+.2f}°"


def show_tactile(
    loaded: Loaded, object_name: str, controller_index: int, trial: int, record: Path | None,
    out: Path, variant: str | None = None,
) -> dict:  # fmt: skip
    """A tactile Table II trial replayed by the kind's own trial (every method: Vis, Vis + Tac,
    the regrasp, the pose oracles, read after the grasp or over the hole) with the eval
    stage's task and the method's model: the start, a line every 0.5 s of simulated time (the
    peg's depth below the board's top and its tilt), each read of the in-hand pose (true, estimated), the outcome;
    `record`: a GIF of the gripper and the peg with both pads' images beside them."""
    from insertctl.episodes.tactile_insertion import TactileInsertionWorker

    comp, method = _controller(loaded, controller_index, out, variant)
    task = _eval_task(loaded, object_name, controller_index, trial)
    worker = TactileInsertionWorker(loaded.recipe, loaded.objects, [], {})
    worker.built = [(comp.key, method)] * (controller_index + 1)  # the task reads its own index
    rig = worker._rig(object_name)
    print(f"eval trial {trial}: {object_name}, method {comp.key} "
          f"({loaded.recipe.kind.params.setting}, clearance {loaded.recipe.scene.hole.clearance_for(loaded.objects[object_name]):g} mm)")  # fmt: skip

    def grab():
        scene = rgb_frame(rig.c, list(rig.peg_state().centre), distance=0.3)
        return pads_beside(scene, worker.images(rig, object_name, None)[0])

    def tick(t_s: float) -> None:
        if round(t_s / 0.5, 6) % 1 == 0:
            e, s = rig.evaluate(), rig.peg_state()
            print(f"t {t_s:6.2f} s  depth {e['depth_m'] * 1e3:+7.2f} mm  "
                  f"tilt {np.degrees(s.tilt):+6.2f}°")  # fmt: skip

    (record_, rows), frames = _replay(worker, worker.trial, task, rig.c, rig.dt, grab if record else None, tick, 20.0)  # fmt: skip
    for row in rows:
        true = [row[c] for c in ("true_dx_mm", "true_dz_mm", "true_dtheta_deg")]
        est = [row[c] for c in ("est_dx_mm", "est_dz_mm", "est_dtheta_deg")]
        print(f"read ({row['phase']}): the peg sits in the hand at {_pose(true)}; "
              f"estimate: {_pose(est)}")  # fmt: skip
    outcome = "inserted" if record_["success"] else (record_.get("failure") or "invalid")
    if record_.get("invalid_reason"):
        outcome += f" ({record_['invalid_reason']})"
    print(f"{object_name} with {comp.key}: {outcome} after {record_.get('insert_time_s', 0.0):.2f} s of descent")  # fmt: skip
    if record:
        _write_gif(record, frames)
    return record_


def show_tactile_pose(
    loaded: Loaded, object_name: str, controller_index: int, trial: int, record: Path | None,
    out: Path, variant: str | None = None,
) -> dict:  # fmt: skip
    """A tactile Table I eval trial replayed by the kind's own code: its displaced grasps, each
    line the commanded displacement, the in-hand pose pad 0 reports, the estimator's estimate
    and its error; `record`: a GIF of the gripper and the peg with both pads' images."""
    from insertctl.episodes.tactile_pose import TactilePoseWorker

    comp, estimator = _controller(loaded, controller_index, out, variant)
    task = _eval_task(loaded, object_name, controller_index, trial)
    worker = TactilePoseWorker(loaded.recipe, loaded.objects, [], {})
    worker.controllers = [(comp.key, estimator)] * (controller_index + 1)  # (as above)
    print(f"eval trial {trial}: {object_name}, estimator {comp.key}: "
          f"{worker.p.pairs_per_episode} displaced grasps")  # fmt: skip
    rig, dt = worker.rig, loaded.recipe.physics.timestep_s

    def grab():
        peg = rig.c.getBasePositionAndOrientation(rig.pegs[object_name][0])[0]
        scene = rgb_frame(rig.c, list(peg), distance=0.25)
        views = rig.gripper.pad_views(rig.pegs[object_name][0])
        return pads_beside(scene, worker.imager.pair(object_name, views, None))

    (record_, rows), frames = _replay(worker, worker.run, task, rig.c, dt, grab if record else None, None, 10.0)  # fmt: skip
    for row in rows:
        true = [row[c] for c in ("dx_mm", "dz_mm", "dtheta_deg")]
        est = [row[c] for c in ("est_dx_mm", "est_dz_mm", "est_dtheta_deg")]
        err = ", ".join(f"{abs(a - b):.2f}" for a, b in zip(est, true, strict=True))
        cmd = [row[c] for c in ("cmd_dx_mm", "cmd_dz_mm", "cmd_dtheta_deg")]
        print(f"grasp {row['pair']:2d}: commanded {_pose(cmd)}; in hand {_pose(true)}; "
              f"estimate {_pose(est)}; error {err}")  # fmt: skip
    mae = ", ".join(f"{record_[k]:.2f}" for k in ("mae_dx_mm", "mae_dz_mm", "mae_dtheta_deg"))
    print(f"{object_name} with {comp.key}: mean absolute error (dx mm, dz mm, dθ deg) {mae}")
    if record:
        _write_gif(record, frames)
    return record_


def _write_gif(record: Path, frames: list) -> None:
    """The frames (H × W × 3 uint8), 20 per second, as a GIF written atomically."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    write_atomic(record, lambda p: images[0].save(p, format="GIF", save_all=True,
                                                  append_images=images[1:], duration=50, loop=0))  # fmt: skip
    print(f"wrote {record} ({len(images)} frames)")
