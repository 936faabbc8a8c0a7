"""The glance loop of the compliant-hand paper (Sec. III): glance, decide, move, until the
object is in, has drifted away, or the glances are used up (`episodes.glance_episode.run_episode`)."""

from __future__ import annotations

from insertctl import parts
from insertctl.episodes.kind import EpisodeKind, build_controllers

GLANCE_COLUMNS = [
    "episode_id",
    "object_name",
    "controller",
    "glance",
    "split",
    "err_x_mm",
    "err_y_mm",
    "err_yaw_deg",
    "tilt_roll_deg",
    "tilt_pitch_deg",
    "grasp_x_mm",
    "grasp_y_mm",
    "grasp_z_mm",
    "grasp_roll_deg",
    "grasp_pitch_deg",
    "grasp_yaw_deg",
    "explore_tilt_deg",
    "contact",
    "inserted",
    "predicted_inserted",
    "action_dx_mm",
    "action_dy_mm",
    "action_dyaw_deg",
    "flange_yaw_rad",
    "f_x_n",
    "f_y_n",
    "obs",
    "obs_bins",
    "samples",
    "phases",
]


class GlanceWorker:
    def __init__(self, recipe, objects: dict, controllers: list, models: dict) -> None:
        # pybullet: not imported at validation
        from insertctl.scene.scene import InsertionScene

        self.recipe = recipe
        self.scene = InsertionScene(recipe, objects)
        try:
            self.glance = parts.GLANCES.get(recipe.glance.name).load()(recipe.glance.params)
            self.controllers = build_controllers(controllers, models)
            for _, controller in self.controllers:
                controller.bind(recipe)
        except BaseException:
            self.scene.close()
            raise

    def run(self, task) -> tuple[dict, list[dict]]:
        # pybullet: not imported at validation

        from insertctl.episodes.glance_episode import run_episode

        name, controller = self.controllers[task.controller_index]
        classifier = controller.classifier
        record, glances = run_episode(
            self.scene, task, self.glance, controller, self.recipe, classifier
        )
        record["controller"] = name
        for row in glances:
            row["controller"] = name
        return record, glances

    def close(self) -> None:
        self.scene.close()


class GlanceLoop(EpisodeKind):
    name = "glance_loop"
    sections = ("uncertainty", "episode", "glance")
    rows = "glances"
    columns = GLANCE_COLUMNS
    row_order = ("episode_id", "glance")
    worker_class = GlanceWorker
    report_target = "insertctl.report.insertion:report"
    blind_holes = True
    replayable = True
    unused = ("scene.tactile",)


GLANCE_LOOP = GlanceLoop()
