"""`insertctl show`: one eval episode, glance by glance, optionally rendered to a GIF with
the CPU renderer or watched in the pybullet window. Trial k of an object and controller is the
eval stage's episode with the same seeds, so a row of the table can be watched."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from insertctl import parts
from insertctl.atomic import write_atomic
from insertctl.envs.impedance_insertion import ImpedanceInsertionEnv, scheme_policy
from insertctl.envs.tactile_insertion import TactileInsertionEnv, method_policy
from insertctl.episodes.glance_episode import run_episode
from insertctl.episodes.kind import build_controllers
from insertctl.recipe.loader import Loaded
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

        from insertctl.scene.camera import rgb_frame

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
    # the eval stage's own task: same id, same seeds, same episode
    (task,) = [
        t
        for t in stage_tasks(loaded, "eval")[0]
        if (t.object_name, t.controller_index, t.trial) == (object_name, controller_index, trial)
    ]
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


def show_tactile(
    loaded: Loaded, object_name: str, controller_index: int, trial: int, record: Path | None,
    out: Path, variant: str | None = None,
) -> dict:  # fmt: skip
    """A tactile Table II trial replayed through `TactileInsertion-v0` with the eval stage's
    seeds and the method's model: the grasp and the estimate, a line every 0.25 s of the
    descent (depth, the contact force, the true in-hand pose), the outcome; `record`: a GIF of
    the gripper and the peg with both pads' images beside them."""
    comp, method = _controller(loaded, controller_index, out, variant)
    env = TactileInsertionEnv(loaded, render_mode="rgb_array" if record else None)
    frames = []
    try:
        obs, info = env.reset(options={"object_name": object_name, "trial": trial})
        dx, dz, dth = info["in_hand"]
        print(f"eval trial {trial}: {object_name}, method {comp.key}; the peg sits in the hand "
              f"at dx {dx:+.2f} mm, dz {dz:+.2f} mm, dθ {dth:+.2f}° "
              f"{'(the grasp failed: ' + info['outcome'] + ')' if info['outcome'] else ''}")  # fmt: skip
        act, done, k = method_policy(env, method), bool(info["outcome"]), 0
        every = max(1, int(round(0.25 / (env.per_step * env.recipe.physics.timestep_s))))
        while not done:
            if record:
                frames.append(env.render())
            action = act(obs, info)
            if k == 0:
                print(f"estimate: dx {action[0]:+.2f} mm, dz {action[1]:+.2f} mm, dθ {action[2]:+.2f}°; carried over the hole")  # fmt: skip
            obs, _, term, trunc, info = env.step(action)
            done, k = term or trunc, k + 1
            if k % every == 0 or done:
                f = float(np.linalg.norm(obs["wrench"][:3]))
                print(f"t {info['time_s']:5.2f} s  depth {info['depth_mm']:6.2f} mm  |F| {f:5.2f} N  "
                      f"in hand ({', '.join(f'{x:+.2f}' for x in info['in_hand'])})")  # fmt: skip
        if record:
            frames.append(env.render())
    finally:
        env.close()
    print(f"{object_name} with {comp.key}: {info['outcome'] or 'timeout'} after {info['time_s']:.2f} s of descent")  # fmt: skip
    if record:
        _write_gif(record, frames)
    return info


def _write_gif(record: Path, frames: list) -> None:
    """The frames (H × W × 3 uint8), 20 per second, as a GIF written atomically."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    write_atomic(record, lambda p: images[0].save(p, format="GIF", save_all=True,
                                                  append_images=images[1:], duration=50, loop=0))  # fmt: skip
    print(f"wrote {record} ({len(images)} frames)")
