name: collaborative_table_i
description: "KUKA iiwa under Cartesian impedance (K = 400 N/m, 2 N\xB7m/rad; D =\
  \ 2\u221AK), steel peg in a steel hole (0.04 mm total clearance) on a ring of box\
  \ primitives. Collect: 15 completed demonstrations, reference tilted ~ U[-20, 20]\
  \ deg about x and y, spiral search, then a simulated teacher at 100 N/m and 0.5\
  \ N\xB7m/rad. Train: GMM over (wrench, omega), K = 1\u202620 by BIC. Eval: 50 trials\
  \ per scheme, tilts on a 5 x 5 grid over [-20, 20] deg (each point twice, the hole's\
  \ own orientation among them), 20 s each."
seed: 0
kind:
  name: collaborative
  label: null
  params:
    control_hz: 100.0
    perturbation_deg: 20.0
    eval_grid:
    - 5
    - 5
    eval_range_deg: 20.0
    hole_offset_mm: 2.0
    demo_stiffness_n_m: 100.0
    demo_stiffness_nm_rad: 0.5
    tare_sensor: true
    teacher_grip: flange
    held_mm: 50.0
    push_force_n: 2.0
    settle_s: 8.0
    start_height_mm: 5.0
    collapse_deg: 60.0
    aligned_deg: 5.0
    full_depth_mm: 20.0
    trial_s: 20.0
    max_angular_speed_rad_s: 1.0
    spiral:
      approach_speed_mm_s: 10.0
      contact_force_n: 2.0
      push_force_n: 2.0
      pitch_mm: 1.2
      speed_mm_s: 5.0
      baseline_s: 0.5
      found_factor: 2.0
      found_margin_n: 1.0
      drop_mm: 1.0
      confirm_mm: 0.15
      confirm_s: 0.5
      max_time_s: 30.0
      max_descent_mm: 30.0
scene:
  robot:
    name: kuka_iiwa
    label: null
    params:
      stiffness_n_m: 400.0
      stiffness_nm_rad: 2.0
      damping_factor: 2.0
      null_space_gain_nm_rad: 2.0
      tool_roll_inertia_kgm2: 0.01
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
  - steel_peg
  objects_dir: null
  hole:
    clearance_mm: null
    board_size_mm: 120.0
    thickness_mm: 30.0
    depth_mm: null
    friction: 1.0
    construction: box_ring
    ring_boxes: 32
  curve_segments: 64
physics:
  timestep_s: 0.005
  solver_iterations: 50
  contact_threshold_mm: 1.0
  contact_erp: 0.5
  solver: sequential_impulse
  global_cfm: null
  cone_friction: false
  max_speed_m_s: 2.0
controller:
  name: gmm_sample
  label: D
  params:
    model: gmm
collect:
  episodes_per_object: 25
  policy:
    name: teacher
    label: null
    params:
      gain_nm_rad: 6.0
      integral_nm_rad_s: 6.0
      delay_s: 0.2
      noise_nm: 0.02
      limit_nm: 1.0
  objects: null
  test_episodes_per_object: 0
  test_objects: []
  test_object_episodes: null
  from_recipe: null
  from_variant: null
train:
  models:
  - name: gmm
    label: null
    params:
      k_max: 20
      seed: 0
      n_init: 1
      objects: []
      completed_only: true
      demonstrations: 15
      decimate: 10
  from_recipe: null
  seed: 0
  replicates: 1
eval:
  episodes_per_object: 50
  objects: null
  baselines:
  - name: no_correction
    label: A
    params: {}
  - name: gaussian
    label: B
    params:
      model: gmm
  - name: uniform
    label: C
    params:
      model: gmm
  - name: gmr
    label: E
    params:
      model: gmm
  - name: axis_oracle
    label: oracle
    params:
      gain_per_s: 1.0
report:
  reference: collaborative_table_i
  figures: true
variants: {}
