# Compliant-hand paper, Table III rows Random actions, DFC and SL (Sec. IV-A, policy
# evaluation): 30 episodes per training object and controller with the Model-O-like hand and
# finger perturbations. As in the paper the insertion classifier ends the episodes (for all
# three controllers); ground truth is logged beside it. K_p of eq. (1) is fitted by least
# squares on this recipe's collected glances (the paper gives no value). The RL rows come with
# the residual-RL recipes. Reference values are printed beside the table, never used to fit.
name: compliant_hand_table_iii
description: >-
  Table III (Random actions, DFC, SL) with finger perturbations and the Model-O-like hand;
  x, y ~ U[-15, 15] mm, yaw ~ U[-12, 12] deg; 15 glances or 25 mm / 25 deg drift.
seed: 3

scene:
  robot: {name: floating}
  hand: {name: model_o}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid]
  hole: {board_size_mm: 120, thickness_mm: 30, depth_mm: 25}

physics: {timestep_s: 0.0020833333333333333, solver_iterations: 50}

uncertainty: {x_range_mm: 15, y_range_mm: 15, yaw_deg: 12, roll_pitch_deg: 0}

episode: {max_glances: 15, max_drift_mm: 25, max_drift_deg: 25, insertion_depth_mm: 5}

glance:
  name: finger_perturbations
  params: {pushdown_force_n: 8, max_descent_mm: 8, n_bins: 20, tension_gain: 0.5}

controller:
  name: sl
  params: {model: tcn, classifier: insertion_classifier, max_step_mm: 15, max_yaw_step_deg: 12}

collect:
  episodes_per_object: 40
  test_episodes_per_object: 8
  policy: {name: resample, params: {inside_fraction: 0.2}}

train:
  models:
    - name: tcn
      label: tcn
      params: {task: localisation, channels: 128, blocks: 3, max_glances_per_object: 600, test_glances: 600}
    - name: tcn
      label: insertion_classifier
      params: {task: classifier, channels: 128, blocks: 3, test_glances: 300}
    - {name: dfc_gain}

eval:
  episodes_per_object: 30
  baselines:
    - {name: dfc, params: {kp_source: trained, max_step_mm: 10, classifier: insertion_classifier}}
    - {name: random, params: {max_step_mm: 5, max_yaw_step_deg: 3, classifier: insertion_classifier}}

report:
  reference: compliant_hand_table_iii
