# Quickstart: vertical-press glances with Direct Force Control vs random actions
# (compliant-hand paper, Sec. III-B/C/E and Table III), on two training objects.
name: quickstart
description: >-
  Vertical press + DFC (eq. 1, K_p fitted by the train stage) against random actions,
  rigid holder on a floating wrist, x, y ~ U[-15, 15] mm and yaw ~ U[-12, 12] deg.
seed: 0

scene:
  robot: {name: floating}
  hand: {name: rigid_holder, params: {mass_g: 300}}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [cylinder, cuboid]
  hole: {board_size_mm: 120, thickness_mm: 30}

physics: {timestep_s: 0.004166666666666667, solver_iterations: 50}

uncertainty: {x_range_mm: 15, y_range_mm: 15, yaw_deg: 12, roll_pitch_deg: 0}

episode: {max_glances: 15, max_drift_mm: 25, max_drift_deg: 25, insertion_depth_mm: 5}

glance:
  name: vertical_press
  params: {pushdown_force_n: 8, press_force_low_n: 6, press_force_high_n: 14, press_duration_s: 1.0, n_bins: 10}

controller:
  name: dfc
  params: {kp_source: trained, max_step_mm: 10}

collect:
  episodes_per_object: 3
  policy: {name: random, params: {max_step_mm: 5, max_yaw_step_deg: 3}}

train:
  models:
    - {name: dfc_gain}

eval:
  episodes_per_object: 4
  baselines:
    - {name: random, params: {max_step_mm: 5, max_yaw_step_deg: 3}}
    # not in the paper: the ceiling, each move by the true error
    - {name: oracle}

report:
  reference: compliant_hand_table_iii
