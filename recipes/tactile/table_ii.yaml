# Tactile paper, Table II: task completion over 10 trials per peg, clearance, setting and
# method. One variant per setting and clearance; all of them share the pose data and model.
name: tactile_table_ii
description: >-
  Sec. V-C: the peg lying on the table is pivoted upright by the CITO plan, grasped at an
  AprilTag-like vision estimate, (Tilted) pushed in the grasp, and inserted under force
  control into a hole of 0.5, 1.0 or 2.0 mm total clearance: Vis at the vision estimate, Vis +
  Tac corrected by the tactile regression model, Regrasp placed and grasped again first.
seed: 0

kind:
  name: tactile_insertion
  params:
    data: {pairs_per_episode: 50, store_downsample: 4}
    setting: vertical
    # AprilTag-like vision: chosen, not measured: 1 mm per axis and 1.5 deg (a published
    # stereo tag detector gives 0.4 / 0.9 mm sideways / along the view at 0.3 m, 0.7 / 3.3 mm
    # at 1 m: Roboception rc_visard manual, Table 7.3.4; the paper gives no camera or distance)
    vision_pos_std_mm: 1.0
    vision_angle_std_deg: 1.5
    push_deg: [8, 20]

scene:
  robot: {name: floating}
  hand:
    name: parallel_gripper
    params: {stroke_mm: 34, grip_force_n: 20, finger_friction: 1.0}
  tactile:
    name: gelsight_mini
    params: {width_px: 320, height_px: 240}
  objects: [tactile_peg_s, tactile_peg_m, tactile_peg_l]
  hole: {clearance_mm: 1.0, board_size_mm: 120, thickness_mm: 30}

# 600 solver iterations, chosen by the carry bench (results/bench/carry.json,
# python -m insertctl.bench.carry): at 300 the peg creeps round the closing axis by up to 11°
# during the wrist's turn and carry, and the pose oracle inserts 13 of 36 at 0.5 mm; at 600 the
# turn stays within 4° and it inserts 24 (30 reading the pose at the hover); 1,000 adds nothing
physics: {timestep_s: 0.004166666666666667, solver_iterations: 600}

controller: {name: vis}

collect:
  objects: [tactile_peg_m]
  episodes_per_object: 180  # as Table I: 9,000 pairs of peg M, the last 20 episodes validate
  policy: {name: displacements}

train:
  models:
    - name: pose_vit
      label: vit_regression
      params: {head: regression, validation_episodes: 20}

eval:
  episodes_per_object: 10
  baselines:
    - {name: vis_tac, params: {model: vit_regression}}
    # not in the paper: Vis + Tac reading the pads again over the hole, just before the descent
    - {name: vis_tac, label: vis_tac_hover, params: {model: vit_regression, read_at: hover}}
    # not in the paper, ceilings: Vis + Tac from the true in-hand pose, read once or at the hover
    - {name: pose_oracle, label: oracle}
    - {name: pose_oracle, label: oracle_hover, params: {read_at: hover}}

report:
  reference: tactile_table_ii

variants:
  vertical_0.5: {scene.hole.clearance_mm: 0.5}
  vertical_1.0: {scene.hole.clearance_mm: 1.0}
  vertical_2.0: {scene.hole.clearance_mm: 2.0}
  tilted_0.5:
    kind.params.setting: tilted
    scene.hole.clearance_mm: 0.5
    eval.baselines: [{name: vis_tac, params: {model: vit_regression}}, {name: vis_tac, label: vis_tac_hover, params: {model: vit_regression, read_at: hover}}, {name: regrasp, params: {model: vit_regression}}, {name: pose_oracle, label: oracle}, {name: pose_oracle, label: oracle_hover, params: {read_at: hover}}]
  tilted_1.0:
    kind.params.setting: tilted
    scene.hole.clearance_mm: 1.0
    eval.baselines: [{name: vis_tac, params: {model: vit_regression}}, {name: vis_tac, label: vis_tac_hover, params: {model: vit_regression, read_at: hover}}, {name: regrasp, params: {model: vit_regression}}, {name: pose_oracle, label: oracle}, {name: pose_oracle, label: oracle_hover, params: {read_at: hover}}]
  tilted_2.0:
    kind.params.setting: tilted
    scene.hole.clearance_mm: 2.0
    eval.baselines: [{name: vis_tac, params: {model: vit_regression}}, {name: vis_tac, label: vis_tac_hover, params: {model: vit_regression, read_at: hover}}, {name: regrasp, params: {model: vit_regression}}, {name: pose_oracle, label: oracle}, {name: pose_oracle, label: oracle_hover, params: {read_at: hover}}]
