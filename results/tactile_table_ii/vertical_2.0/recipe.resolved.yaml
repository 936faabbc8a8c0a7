name: tactile_table_ii
description: 'Sec. V-C: the peg lying on the table is pivoted upright by the CITO
  plan, grasped at an AprilTag-like vision estimate, (Tilted) pushed in the grasp,
  and inserted under force control into a hole of 0.5, 1.0 or 2.0 mm total clearance:
  Vis at the vision estimate, Vis + Tac corrected by the tactile regression model,
  Regrasp placed and grasped again first.'
seed: 0
kind:
  name: tactile_insertion
  label: null
  params:
    data:
      pairs_per_episode: 50
      dx_range_mm: 5.0
      dz_range_mm: 5.0
      dtheta_range_deg: 45.0
      open_gap_mm: 0.5
      squeeze_steps: 40
      hold_steps: 24
      store_downsample: 4
    setting: vertical
    pivot:
      knots: 40
      duration_s: 4.0
      finger_friction: 1.0
      table_friction: 1.0
      friction_margin: 0.7
      max_force_n: 3.0
      max_rate_deg_s: 60.0
      face_margin_mm: 2.0
      epsilons:
      - 0.01
      - 0.001
      - 0.0001
      - 1.0e-05
      tolerance: 1.0e-06
    pivot_rig:
      finger_radius_mm: 4.0
      finger_mass_g: 20.0
      stiffness_n_m: 300.0
      damping_ratio: 1.0
      hold_s: 0.5
      hold_force_n: 0.3
      lift_s: 0.5
    vision_pos_std_mm: 1.0
    vision_angle_std_deg: 1.5
    push_deg:
    - 8.0
    - 20.0
    push_force_n: 8.0
    push_s: 1.5
    hole_x_mm: 250.0
    move_speed_mm_s: 100.0
    approach_speed_mm_s: 30.0
    squeeze_s: 0.4
    place_force_n: 10.0
    place_grip_force_n: 2.0
    hover_mm: 5.0
    insert_speed_mm_s: 10.0
    insert_force_n: 10.0
    full_depth_mm: 10.0
    trial_s: 6.0
scene:
  robot:
    name: floating
    label: null
    params:
      free_space_force_n: 200.0
      move_speed_mm_s: 50.0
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
    clearance_mm: 2.0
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
  solver_iterations: 600
  contact_threshold_mm: null
  contact_erp: null
  solver: sequential_impulse
  global_cfm: null
  cone_friction: true
  max_speed_m_s: 2.0
controller:
  name: vis
  label: null
  params: {}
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
  from_recipe: null
eval:
  episodes_per_object: 10
  objects: null
  baselines:
  - name: vis_tac
    label: null
    params:
      model: vit_regression
      read_at: grasp
  - name: vis_tac
    label: vis_tac_hover
    params:
      model: vit_regression
      read_at: hover
  - name: pose_oracle
    label: oracle
    params:
      noise_mm: 0.0
      noise_deg: 0.0
      read_at: grasp
  - name: pose_oracle
    label: oracle_hover
    params:
      noise_mm: 0.0
      noise_deg: 0.0
      read_at: hover
report:
  reference: tactile_table_ii
  figures: true
variants: {}
