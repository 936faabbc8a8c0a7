# Tactile paper, Table I: in-hand pose (dx, dz, dθ) from the two GelSight images, regression
# against contrastive on one Vision-Transformer backbone; trained on peg M, tested on S, M, L.
name: tactile_table_i
description: >-
  Sec. V-B: 8,000 training and 1,000 validation image pairs of peg M grasped at random SE(2)
  displacements (dx, dz ~ U(-5, 5) mm, dθ ~ U(-45, 45) deg), 1,000 test pairs of each of the
  S, M and L pegs; both estimators share the backbone's size and see the same test images.
seed: 0

kind:
  name: tactile_pose
  params:
    pairs_per_episode: 50
    dx_range_mm: 5
    dz_range_mm: 5
    dtheta_range_deg: 45
    store_downsample: 4     # 320 x 240 sensor images, stored and learned at 80 x 60

scene:
  hand:
    name: parallel_gripper
    params: {stroke_mm: 34, grip_force_n: 20, finger_friction: 1.0}
  tactile:
    name: gelsight_mini
    params: {width_px: 320, height_px: 240}
  objects: [tactile_peg_s, tactile_peg_m, tactile_peg_l]

# 150 solver iterations: at 50 a 20 N squeeze ejects the peg from box fingers
physics: {timestep_s: 0.004166666666666667, solver_iterations: 150}

controller: {name: tactile_estimate, label: regression, params: {model: vit_regression}}

collect:
  objects: [tactile_peg_m]
  episodes_per_object: 180  # 180 x 50 = 9,000 pairs: the last 20 episodes validate
  policy: {name: displacements}

train:
  models:
    - name: pose_vit
      label: vit_regression
      params: {head: regression, validation_episodes: 20}
    - name: pose_vit
      label: vit_contrastive
      params: {head: contrastive, validation_episodes: 20}

eval:
  episodes_per_object: 20   # 20 x 50 = 1,000 test pairs per peg
  baselines:
    - {name: tactile_estimate, label: contrastive, params: {model: vit_contrastive}}

report:
  reference: tactile_table_i
