# What does the glance carry, and what limits how well it is read? (The compliant-hand paper's
# F/T sensor: 100 Hz, Sec. IV-A; its push-down and finger perturbations, Sec. III-D.) Table
# II's finger perturbations on Table II's hand and scene, with the F/T sensor's noise (none,
# the recipes' 0.05 N / 0.002 N·m, four times that) and rate (50 and 100 Hz), the push-down
# force (4, 8, 12 N) and the fingers' perturbation (0.25, 0.5, 1.0 of the grasp tension) varied
# one at a time. Each setting collects its own glances (the hand study's sizes: 180 collected
# and 60 held-out glances per object) and fits its own TCN, so the errors compare settings at
# one data size, not the tables' (which train on about 600 per object); SL runs 10 episodes
# per object, ground truth ending them. Measured, not tuned: a setting that lowers the error
# becomes the tables' default only by this table.
name: compliant_hand_sensing_study
description: >-
  Sensing study: the TCN's held-out localisation error with finger perturbations against the
  F/T sensor's noise and rate, the push-down force and the perturbation's amplitude, one at a
  time; 180 collected and 60 held-out glances per object, SL over 10 episodes per object.
seed: 4

scene:
  robot: {name: floating}
  # the hand of Tables II-V (table_iii.yaml says why)
  hand:
    name: model_o
    # distal springs 0.4 N·m/rad at rest -30 deg keep the grasped distal joints off their
    # 110 deg limit (the default's soft springs curl them onto it: a grasp of rigid hooks); no
    # pad torsional or rolling friction: Bullet's Dantzig solver (physics below) leaves those
    # rows unsolved (the recipe check refuses them), and without them the hold bench's 100
    # episodes held 100 / 99 / 100 with finger perturbations, the vertical press and arm tilts;
    # joint damping 0.002 N·m·s/rad stills the undamped joints' 30 Hz ringing (table_iii.yaml)
    params: {link_mass_g: 140, spring_nm_rad: [0.12, 0.4], rest_deg: [0, -30], joint_damping_nms_rad: 0.002}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid]
  hole: {board_size_mm: 120, thickness_mm: 30, depth_mm: 25}
  # the elliptical cylinder's hull of 32 sides, as in Tables II-V (table_ii.yaml)
  curve_segments: 32

# Tables II-V's physics (the study compares holders under one physics, the tables')
physics: {timestep_s: 0.0033333333333333335, solver: dantzig, global_cfm: 1.0e-8, solver_iterations: 120, contact_threshold_mm: 2}

uncertainty: {x_range_mm: 15, y_range_mm: 15, yaw_deg: 12, roll_pitch_deg: 0}

episode: {max_glances: 15, max_drift_mm: 25, max_drift_deg: 25, insertion_depth_mm: 5}

glance:
  name: finger_perturbations
  params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, tension_gain: 0.5}

# ground truth ends the episodes here (no classifier): a setting that never inserts during
# collection (the fingertip grasp, it turns out) leaves a classifier nothing to learn from
controller:
  name: sl
  params: {model: tcn, classifier: null, max_step_mm: 15, max_yaw_step_deg: 12}

collect:
  episodes_per_object: 12
  test_episodes_per_object: 4
  policy: {name: resample, params: {inside_fraction: 0.2}}

train:
  models:
    - name: tcn
      label: tcn
      params: {task: localisation, channels: 128, blocks: 3}

eval:
  episodes_per_object: 10

report:
  reference: compliant_hand_settings

variants:
  base: {}
  noise_none:
    scene.ft_sensor: {rate_hz: 100, force_noise_n: 0.0, torque_noise_nm: 0.0}
  noise_x4:
    scene.ft_sensor: {rate_hz: 100, force_noise_n: 0.2, torque_noise_nm: 0.008}
  rate_50:
    scene.ft_sensor: {rate_hz: 50, force_noise_n: 0.05, torque_noise_nm: 0.002}
  push_4:
    glance.params.pushdown_force_n: 4
  push_12:
    glance.params.pushdown_force_n: 12
  tension_0.25:
    glance.params.tension_gain: 0.25
  tension_1.0:
    glance.params.tension_gain: 1.0
