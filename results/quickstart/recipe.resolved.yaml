name: quickstart
description: Vertical press + DFC (eq. 1, K_p fitted by the train stage) against random
  actions, rigid holder on a floating wrist, x, y ~ U[-15, 15] mm and yaw ~ U[-12,
  12] deg.
seed: 0
kind:
  name: glance_loop
  label: null
  params: {}
scene:
  robot:
    name: floating
    label: null
    params:
      free_space_force_n: 200.0
      move_speed_mm_s: 50.0
  hand:
    name: rigid_holder
    label: null
    params:
      mass_g: 300.0
      palm_size_mm: 60.0
      palm_height_mm: 20.0
  ft_sensor:
    rate_hz: 100.0
    force_noise_n: 0.05
    torque_noise_nm: 0.002
    force_bias_n:
    - 0.0
    - 0.0
    - 0.0
    torque_bias_nm:
    - 0.0
    - 0.0
    - 0.0
  objects:
  - cylinder
  - cuboid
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
physics:
  timestep_s: 0.004166666666666667
  solver_iterations: 50
  contact_threshold_mm: null
  contact_erp: null
  solver: sequential_impulse
  global_cfm: null
  cone_friction: true
  max_speed_m_s: 2.0
uncertainty:
  x_range_mm: 15.0
  y_range_mm: 15.0
  yaw_deg: 12.0
  roll_pitch_deg: 0.0
episode:
  max_glances: 15
  max_drift_mm: 25.0
  max_drift_deg: 25.0
  hover_height_mm: 5.0
  insertion_depth_mm: 5.0
  insertion_reward: 50.0
glance:
  name: vertical_press
  label: null
  params:
    descent_speed_mm_s: 20.0
    pushdown_force_n: 8.0
    pushdown_hold_s: 0.3
    press_depth_mm: 15.0
    max_descent_mm: 20.0
    n_bins: 10
    press_force_low_n: 6.0
    press_force_high_n: 14.0
    press_period_s: 0.5
    press_duration_s: 1.0
controller:
  name: dfc
  label: null
  params:
    classifier: null
    kp_mm_per_n:
    - 1.0
    - 1.0
    kp_source: trained
    max_step_mm: 10.0
collect:
  episodes_per_object: 3
  policy:
    name: random
    label: null
    params:
      classifier: null
      max_step_mm: 5.0
      max_yaw_step_deg: 3.0
  objects: null
  test_episodes_per_object: 0
  test_objects: []
  test_object_episodes: null
  from_recipe: null
  from_variant: null
train:
  models:
  - name: dfc_gain
    label: null
    params:
      min_kp_mm_per_n: 0.05
  from_recipe: null
eval:
  episodes_per_object: 4
  objects: null
  baselines:
  - name: random
    label: null
    params:
      classifier: null
      max_step_mm: 5.0
      max_yaw_step_deg: 3.0
  - name: oracle
    label: null
    params:
      classifier: null
      noise_mm: 0.0
      noise_deg: 0.0
      noise_from: null
report:
  reference: compliant_hand_table_iii
  figures: true
variants: {}
