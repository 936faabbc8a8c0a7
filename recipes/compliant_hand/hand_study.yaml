# Does compliance help? The compliant-hand paper's central hypothesis (Sec. III-B: the hand's
# compliance makes the wrist's F/T signal informative and lets the object slide and tilt into
# the hole), measured: the TCN's localisation error and SL success with the vertical press and
# finger perturbations, for the rigid holder and for model_o seated against the palm, in a
# fingertip grasp 15 mm below it and seated on soft pads, with the same data sizes and seeds. The in-grasp tilt each
# setting reaches under the push-down goes beside them.
name: compliant_hand_hand_study
description: >-
  Hand study: rigid holder against model_o (seated on the palm; fingertip grasp 15 mm below
  it; seated on soft pads), vertical press and finger perturbations; 180 collected glances and 60 held-out ones per
  object (about a sixth of Table II's collection, so that seven settings fit in one run), SL
  over 30 episodes per object as in Table II, beside the oracle from the true error and from
  the setting's TCN's error; the same for every setting.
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
  episodes_per_object: 30
  baselines:
    # not in the paper, ceilings, as in Tables II and III: each move by the true error, and the
    # same aim off by the setting's own TCN's held-out mean error; ground truth ends both, as
    # it ends SL here (the gap to SL is the policy's share, the gap to the oracle the
    # localisation's)
    - {name: oracle, label: oracle}
    - {name: oracle, label: oracle_tcn, params: {noise_from: tcn}}

report:
  reference: compliant_hand_hand_study

variants:
  rigid_vertical_press:
    scene.hand: {name: rigid_holder, params: {mass_g: 300}}
    glance.name: vertical_press
    glance.params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, press_force_low_n: 6, press_force_high_n: 14, press_duration_s: 1.8}
  seated_vertical_press:
    glance.name: vertical_press
    glance.params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, press_force_low_n: 6, press_force_high_n: 14, press_duration_s: 1.8}
  seated_finger_perturbations: {}
  fingertip_vertical_press:
    scene.hand.params.gap_mm: 15
    glance.name: vertical_press
    glance.params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, press_force_low_n: 6, press_force_high_n: 14, press_duration_s: 1.8}
  fingertip_finger_perturbations:
    scene.hand.params.gap_mm: 15
  # seated, on soft pads: each pad on a sprung slide along its finger (700 N/m, 6 mm of travel;
  # model_o.py, README "Soft pads"), so that the object turns in the grasp elastically
  soft_pads_vertical_press:
    scene.hand.params.pad_shear_n_m: 700
    scene.hand.params.pad_travel_mm: 6
    glance.name: vertical_press
    glance.params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, press_force_low_n: 6, press_force_high_n: 14, press_duration_s: 1.8}
  soft_pads_finger_perturbations:
    scene.hand.params.pad_shear_n_m: 700
    scene.hand.params.pad_travel_mm: 6
