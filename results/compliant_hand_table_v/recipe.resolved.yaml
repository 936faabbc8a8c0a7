name: compliant_hand_table_v
description: Table V (ResRL + CL and SL on the training objects with induced roll
  and pitch ~ U(-10, 10) deg) with finger perturbations and the Model-O-like hand,
  the policies of Table III; x, y ~ U[-15, 15] mm, yaw ~ U[-12, 12] deg; 15 glances
  or 25 mm / 25 deg drift.
seed: 5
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
      settle_mm: null
      settle_deg: 0.01
      settle_max_s: 1.0
  hand:
    name: model_o
    label: null
    params:
      mass_g: 300.0
      palm_size_mm: 90.0
      palm_height_mm: 20.0
      base_radius_mm: 30.0
      spacing_mm: 20.0
      spread_deg: 20.0
      proximal_mm: 32.0
      distal_mm: 26.0
      finger_width_mm: 14.0
      finger_thickness_mm: 8.0
      link_mass_g: 140.0
      spring_nm_rad:
      - 0.12
      - 0.4
      rest_deg:
      - 0.0
      - -30.0
      pulley_mm:
      - 8.0
      - 6.0
      joint_limits_deg:
      - -30.0
      - 110.0
      actuator: servo
      tendon_force_n: 50.0
      tendon_stiffness_n_m: 40000.0
      max_tension_n: 150.0
      servo_speed_mm_s: 60.0
      thumb_tension_ratio: 2.0
      friction: 2.0
      pad_spin_mm: 0.0
      pad_roll_mm: 0.0
      joint_damping_nms_rad: 0.002
      pad_shear_n_m: 0.0
      pad_travel_mm: 3.0
      pad_mass_g: 30.0
      pad_damping_ns_m: 2.0
      pad_thickness_mm: 2.0
      gap_mm: 0.0
      tip_clearance_mm: 10.0
      drop_mm: 25.0
      close_s: 0.5
      settle_s: 1.0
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
  - hex_prism
  - elliptical_cylinder
  - square_prism
  - cuboid
  objects_dir: null
  hole:
    clearance_mm: null
    board_size_mm: 120.0
    thickness_mm: 30.0
    depth_mm: 25.0
    friction: 1.0
    construction: trimesh
    ring_boxes: 96
  curve_segments: 32
physics:
  timestep_s: 0.0033333333333333335
  solver_iterations: 120
  contact_threshold_mm: 2.0
  contact_erp: null
  solver: dantzig
  global_cfm: 1.0e-08
  cone_friction: true
  max_speed_m_s: 2.0
uncertainty:
  x_range_mm: 15.0
  y_range_mm: 15.0
  yaw_deg: 12.0
  roll_pitch_deg: 10.0
episode:
  max_glances: 15
  max_drift_mm: 25.0
  max_drift_deg: 25.0
  hover_height_mm: 5.0
  insertion_depth_mm: 5.0
  insertion_reward: 50.0
glance:
  name: finger_perturbations
  label: null
  params:
    descent_speed_mm_s: 20.0
    pushdown_force_n: 8.0
    pushdown_hold_s: 0.3
    press_depth_mm: 15.0
    max_descent_mm: 10.0
    n_bins: 20
    tension_gain: 0.5
    finger_period_s: 0.6
controller:
  name: sl
  label: null
  params:
    classifier: insertion_classifier
    model: tcn
    max_step_mm: 15.0
    max_yaw_step_deg: 12.0
train:
  models: []
  from_recipe: ../../recipes/compliant_hand/table_iii.yaml
eval:
  episodes_per_object: 30
  objects: null
  baselines:
  - name: rl
    label: resrl_cl
    params:
      classifier: insertion_classifier
      model: resrl_cl_policy
  - name: oracle
    label: oracle
    params:
      classifier: null
      noise_mm: 0.0
      noise_deg: 0.0
      noise_from: null
  - name: oracle
    label: oracle_tcn
    params:
      classifier: insertion_classifier
      noise_mm: 0.0
      noise_deg: 0.0
      noise_from: tcn
report:
  reference: compliant_hand_table_v
  figures: true
variants: {}
