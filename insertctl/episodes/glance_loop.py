"""The glance loop of the compliant-hand paper (Sec. III): glance, decide, move, until the
object is in, has drifted away, or the glances are used up (`episodes.episode.run_episode`)."""

from __future__ import annotations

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
        from insertctl import parts
        from insertctl.scene.scene import InsertionScene

        self.recipe = recipe
        self.scene = InsertionScene(recipe, objects)
        try:
            self.glance = parts.GLANCES.get(recipe.glance.name).load()(recipe.glance.params)
            self.controllers = build_controllers(controllers, models)
            for _, controller in self.controllers:
                if hasattr(controller, "bind"):
                    controller.bind(recipe)
        except BaseException:
            self.scene.close()
            raise

    def run(self, task) -> tuple[dict, list[dict]]:
        from insertctl.episodes.episode import run_episode

        name, controller = self.controllers[task.controller_index]
        classifier = getattr(controller, "classifier", None)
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
    named_by_reference = False
    blind_holes = True

    # references whose main table is the paper's layout; the policy tables' (III-V) main table
    # stays the insertion table (their paper layout is written beside it, under its name)
    PAPER_LAYOUT = ("compliant_hand_table_ii", "compliant_hand_hand_study")

    def table_name(self, recipe) -> str:
        ref = recipe.report.reference
        return ref if ref in self.PAPER_LAYOUT else self.default_table

    def report(self, ctx, episodes, models):
        ref = ctx.recipe.report.reference
        if ref in self.PAPER_LAYOUT:
            from insertctl.report.compliant_hand import report

            return report(ctx, episodes, models)
        table = super().report(ctx, episodes, models)
        from insertctl.report.references import POLICY_TABLES

        if ref in POLICY_TABLES:
            from insertctl.report.compliant_hand import report

            report(ctx, episodes, models)
        return table

    def join(self, parent, variants):
        ref = parent.recipe.report.reference
        if ref == "compliant_hand_table_ii":
            from insertctl.report.compliant_hand import table_ii_join

            return table_ii_join(parent, variants)
        if ref == "compliant_hand_hand_study":
            from insertctl.report.compliant_hand import hand_study_join

            return hand_study_join(parent, variants)
        return super().join(parent, variants)

    def problems(self, recipe, objects: dict) -> list[str]:
        out = super().problems(recipe, objects)
        if recipe.glance.name == "finger_perturbations" and recipe.scene.hand.name != "model_o":
            out.append(
                f"glance.name: finger_perturbations needs a hand with tendons (model_o), not {recipe.scene.hand.name!r}"
            )
        if recipe.scene.hand.name == "model_o":
            from insertctl.scene.model_o import (
                DAMPING_DT_PER_INERTIA,
                max_damping,
                max_pad_shear,
                max_timestep,
                pad_damping_dt_per_mass,
            )

            hand = recipe.scene.hand.params
            if recipe.physics.solver == "dantzig":
                out += [
                    f"scene.hand.params.{key}: Bullet's Dantzig solver (physics.solver) leaves torsional and rolling friction unsolved, so {getattr(hand, key):g} mm would do nothing; set it to 0, or physics.solver to sequential_impulse"
                    for key in ("pad_spin_mm", "pad_roll_mm")
                    if getattr(hand, key) > 0
                ]
            longest = max_timestep(hand)
            if longest is not None and recipe.physics.timestep_s > longest:
                out.append(
                    f"physics.timestep_s: {recipe.physics.timestep_s:.4g} s is too long for model_o's servo-held tendon (at most {longest:.4g} s; or soften scene.hand.params.tendon_stiffness_n_m)"
                )
            most = max_damping(hand, recipe.physics.timestep_s)
            if hand.joint_damping_nms_rad > most:
                out.append(
                    f"scene.hand.params.joint_damping_nms_rad: {hand.joint_damping_nms_rad:g} is more than an explicit step of {recipe.physics.timestep_s:.4g} s keeps stable with {hand.link_mass_g:g} g links (at most {most:.3g}; or heavier links, or a shorter step)"
                )
            pad_c = pad_damping_dt_per_mass(hand, recipe.physics.timestep_s)
            if hand.pad_shear_n_m > 0 and pad_c > DAMPING_DT_PER_INERTIA:
                out.append(
                    f"scene.hand.params.pad_damping_ns_m: {hand.pad_damping_ns_m:g} is more than an explicit step of {recipe.physics.timestep_s:.4g} s keeps stable with {hand.pad_mass_g:g} g pads (c dt / m at most {DAMPING_DT_PER_INERTIA:g}; or heavier pads, or a shorter step)"
                )
            stiffest = max_pad_shear(hand, recipe.physics.timestep_s)
            if hand.pad_shear_n_m > stiffest:
                out.append(
                    f"scene.hand.params.pad_shear_n_m: {hand.pad_shear_n_m:g} N/m is stiffer than an explicit step of {recipe.physics.timestep_s:.4g} s resolves with {hand.pad_mass_g:g} g pads (at most {stiffest:.4g}; or heavier pads, or a shorter step)"
                )
        return out


GLANCE_LOOP = GlanceLoop()
