name: tactile_table_i
description: "Sec. V-B: 8,000 training and 1,000 validation image pairs of peg M grasped\
  \ at random SE(2) displacements (dx, dz ~ U(-5, 5) mm, d\u03B8 ~ U(-45, 45) deg),\
  \ 1,000 test pairs of each of the S, M and L pegs; both estimators share the backbone's\
  \ size and see the same test images."
seed: 0
kind:
  name: tactile_pose
  label: null
  params:
    pairs_per_episode: 50
    dx_range_mm: 5.0
    dz_range_mm: 5.0
    dtheta_range_deg: 45.0
    open_gap_mm: 0.5
    squeeze_steps: 40
    hold_steps: 24
    store_downsample: 4
scene:
  hand:
    name: parallel_gripper
    label: null
    params:
      stroke_mm: 34.0
      grip_force_n: 20.0
      finger_speed_mm_s: 40.0
      finger_mass_g: 60.0
      finger_friction: 1.0
      finger_length_mm: 50.0
      pad_width_mm: 18.6
      pad_height_mm: 14.3
      finger_thickness_mm: 8.0
  ft_sensor:
    rate_hz: 100.0
    force_noise_n: 0.0
    torque_noise_nm: 0.0
    force_bias_n:
    - 0.0
    - 0.0
    - 0.0
    torque_bias_nm:
    - 0.0
    - 0.0
    - 0.0
  objects:
  - tactile_peg_s
  - tactile_peg_m
  - tactile_peg_l
  objects_dir: null
  hole:
    clearance_mm: null
    board_size_mm: 120.0
    thickness_mm: 30.0
    depth_mm: null
    friction: 1.0
    construction: trimesh
    ring_boxes: 96
  curve_segments: 64
  tactile:
    name: gelsight_mini
    label: null
    params:
      pad_width_mm: 18.6
      pad_height_mm: 14.3
      width_px: 320
      height_px: 240
      gel_thickness_mm: 2.0
      indent_mm_per_n: 0.05
      max_indent_mm: 1.5
      blur_mm: 0.25
      light_elevation_deg: 30.0
      shading_gain: 400.0
      noise_std: 2.0
      background_seed: 0
physics:
  timestep_s: 0.004166666666666667
  solver_iterations: 150
  contact_threshold_mm: null
  contact_erp: null
  solver: sequential_impulse
  global_cfm: null
  cone_friction: true
  max_speed_m_s: 2.0
controller:
  name: tactile_estimate
  label: regression
  params:
    model: vit_regression
collect:
  episodes_per_object: 180
  policy:
    name: displacements
    label: null
    params: {}
  objects:
  - tactile_peg_m
  test_episodes_per_object: 0
  test_objects: []
  test_object_episodes: null
  from_recipe: null
  from_variant: null
train:
  models:
  - name: pose_vit
    label: vit_regression
    params:
      head: regression
      patch_px: 10
      dim: 64
      depth: 4
      heads: 4
      mlp_ratio: 2
      embedding_dim: 16
      temperature: 0.1
      neighbours: 4
      epochs: 40
      patience: 6
      batch_size: 64
      lr: 0.001
      weight_decay: 0.0001
      validation_episodes: 20
      seed: 0
      threads: 0
      objects: []
  - name: pose_vit
    label: vit_contrastive
    params:
      head: contrastive
      patch_px: 10
      dim: 64
      depth: 4
      heads: 4
      mlp_ratio: 2
      embedding_dim: 16
      temperature: 0.1
      neighbours: 4
      epochs: 40
      patience: 6
      batch_size: 64
      lr: 0.001
      weight_decay: 0.0001
      validation_episodes: 20
      seed: 0
      threads: 0
      objects: []
  from_recipe: null
eval:
  episodes_per_object: 20
  objects: null
  baselines:
  - name: tactile_estimate
    label: contrastive
    params:
      model: vit_contrastive
report:
  reference: tactile_table_i
  figures: true
variants: {}
