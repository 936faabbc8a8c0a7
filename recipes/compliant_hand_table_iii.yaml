# Compliant-hand paper, Table III rows "Random actions" and "DFC": insertion of the five
# training objects, 30 test episodes per object and controller (Sec. IV-A, policy evaluation).
# Differences from the paper, on purpose and stated in the README: the hand is the rigid
# holder (the paper's Model-O hand is compliant; its hand comes in a later issue), and K_p
# of eq. (1) is fitted by least squares on glances collected with random actions (the paper
# gives no value). Reference values are printed beside the table, never used to fit.
name: compliant_hand_table_iii
description: >-
  Table III (Random actions, DFC) with vertical-press glances, rigid holder on a floating
  wrist; x, y ~ U[-15, 15] mm, yaw ~ U[-12, 12] deg; 15 glances or 25 mm / 25 deg drift.
seed: 1

scene:
  robot: {name: floating}
  hand: {name: rigid_holder, params: {mass_g: 300}}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid]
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
  episodes_per_object: 20
  policy: {name: random, params: {max_step_mm: 5, max_yaw_step_deg: 3}}

train:
  models:
    - {name: dfc_gain}

eval:
  episodes_per_object: 30
  baselines:
    - {name: random, params: {max_step_mm: 5, max_yaw_step_deg: 3}}

report:
  reference: compliant_hand_table_iii
