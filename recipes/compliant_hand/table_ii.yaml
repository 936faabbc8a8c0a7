# Compliant-hand paper, Table II: localisation error of the TCN and SL insertion (eq. 2) per
# haptic glance primitive, and the insertion classifier (Sec. III-B..F, IV-A, IV-B).
# One variant per primitive, each with its own collection, TCN, classifier and eval.
# Choices (the paper gives no values for them): the hand is model_o with the settings below
# (insertctl/scene/model_o.py says how they were found; the hand study, hand_study.yaml,
# compares it with others); push
# forces, durations and K = 20 bins are chosen; the hole is blind (25 mm), and the push-down
# stops 10 mm below the surface so the fingertips stay off the board. Reference values are
# printed beside the table, never used to fit.
name: compliant_hand_table_ii
description: >-
  Table II: TCN localisation error on 600 held-out glances that met the surface and SL
  success over 30 episodes per training object, per primitive; the insertion classifier, trained on
  1,600 balanced glances, on 300 held-out glances of the training objects and 300 of the novel ones.
  Model-O-like hand, x, y ~ U[-15, 15] mm, yaw ~ U[-12, 12] deg.
seed: 2

scene:
  robot: {name: floating}
  # the hand and physics of Table III (table_iii.yaml says why: 140 g finger links, a 1/360 s
  # step, 120 solver iterations and a 2 mm contact threshold hold the objects through all 100
  # of the hold bench's episodes with each of this recipe's three primitives; 80 iterations
  # held 100 with finger perturbations, but 97 with arm tilts and 96 with the vertical press;
  # measured while every lift began with a 185 N press, fixed since: without it that hand
  # held 76 %; the redesigned hand below, run through all 15 glances of every episode, holds
  # 99 % with finger perturbations, 100 % with the vertical press and 100 % with this
  # recipe's arm tilts of 2 deg, 84 % with 4 deg, README; since then Bullet's Dantzig solver
  # in place of the iterations, without the pads' torsional and rolling friction, which it
  # does not solve: about 3x faster glances, and 100 / 99 / 100 held; Tables III-V have it
  # too since their re-run)
  # the seated grasp (gap_mm at its default): in the hand study (hand_study.yaml, README; this
  # damped hand at 1/300 s, code 0e18519a) its finger perturbations localise as well as those of
  # the fingertip grasp 15 mm below the palm (6.7 against 6.9 mm, 3.3 against 3.0 deg) and
  # insert as often (SL 9 % against 13 %), every interval overlapping, and neither grasp lost an
  # object; both match the rigid holder's press on position (6.7 mm) and beat it on yaw (4.7
  # deg, intervals apart); the seated grasp is the one these tables were made with
  hand:
    name: model_o
    # distal springs 0.4 N·m/rad at rest -30 deg keep the grasped distal joints off their
    # 110 deg limit (the default's soft springs curl them onto it: a grasp of rigid hooks); no
    # pad torsional or rolling friction: Bullet's Dantzig solver (physics below) leaves those
    # rows unsolved (the recipe check refuses them), and without them the hold bench's 100
    # episodes held 100 / 99 / 100 with finger perturbations, the vertical press and arm tilts
    # joint damping: see table_iii.yaml
    params: {link_mass_g: 140, spring_nm_rad: [0.12, 0.4], rest_deg: [0, -30], joint_damping_nms_rad: 0.002}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid,
            gum_box, wire_roll, hollow_box, star_prism, flower_prism]
  hole: {board_size_mm: 120, thickness_mm: 30, depth_mm: 25}
  # the elliptical cylinder's hull of 32 sides, not 64: chords within 0.1 mm of the ellipse
  # (its hole, 40 sides from its 1.5 mm clearance, keeps within 0.15 mm), and its glances about
  # a quarter faster (the glances bench's realtime_factor_per_object, README Speed)
  curve_segments: 32

# Table III's physics: see table_iii.yaml (the 1/300 s step with the damped joints)
physics: {timestep_s: 0.0033333333333333335, solver: dantzig, global_cfm: 1.0e-8, solver_iterations: 120, contact_threshold_mm: 2}

uncertainty: {x_range_mm: 15, y_range_mm: 15, yaw_deg: 12, roll_pitch_deg: 0}

# insertion_reward: eq. (3)'s lambda > 0, the reward on insertion (the paper gives no value;
# chosen so that one insertion outweighs the error penalties of a few glances)
episode: {max_glances: 15, max_drift_mm: 25, max_drift_deg: 25, insertion_depth_mm: 5,
          insertion_reward: 50}

glance:
  name: finger_perturbations
  params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, tension_gain: 0.5}

controller:
  name: sl
  params: {model: tcn, classifier: insertion_classifier, max_step_mm: 15, max_yaw_step_deg: 12}

collect:
  # 76 episodes of 15 glances per training object, 22 % of them drawn inside the hole, sized
  # for 600 localisation glances per object (those that met the surface and did not go in) and
  # 800 inside the hole (the classifier's 1,600 balanced): with 72, the run before (on the
  # iterated solver) reached 600 on every object but arm tilts' cylinder and elliptical
  # cylinder (575, 557) and finger perturbations' cylinder (585), as episodes end where the
  # object drifts in the grasp; 14 held-out episodes per object (seeded apart) give the 600
  # test glances, and 8 per novel object the classifier's test on novel objects
  episodes_per_object: 76
  test_episodes_per_object: 14
  test_object_episodes: 8
  test_objects: [gum_box, wire_roll, hollow_box, star_prism, flower_prism]
  policy: {name: resample, params: {inside_fraction: 0.22}}

train:
  models:
    - name: tcn
      label: tcn
      params: {task: localisation, channels: 128, blocks: 3, max_glances_per_object: 600, test_glances: 600}
    - name: tcn
      label: insertion_classifier
      # min_delta 1e-4: the early stop's least gain; with 1e-9 the classes that separate (arm
      # tilts, finger perturbations) drive the loss on towards zero for all 200 epochs
      params: {task: classifier, channels: 128, blocks: 3, train_glances: 1600, test_glances: 300, min_delta: 1.0e-4}

eval:
  episodes_per_object: 30
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid]
  baselines:
    # not in the paper, ceilings, as in Table III: each move by the true error (ground truth
    # ends the episode), and the same aim off by the primitive's own TCN's held-out mean error,
    # judged by its classifier as SL is (the gap to SL is the policy's share)
    - {name: oracle, label: oracle}
    - {name: oracle, label: oracle_tcn, params: {noise_from: tcn, classifier: insertion_classifier}}

report:
  reference: compliant_hand_table_ii

variants:
  vertical_press:
    glance.name: vertical_press
    glance.params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, press_force_low_n: 6, press_force_high_n: 14, press_duration_s: 1.8}
  # tilts of 2 deg: the hold bench's 100 episodes of 15 glances held 84 % with 4 deg (16
  # dropped: the pressed object stays flat while the wrist turns about it, so it turns in the
  # grasp at every tilt) and all 100 with 2 deg (README's hold table)
  arm_tilts:
    glance.name: arm_tilts
    glance.params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, tilt_deg: 2, tilt_period_s: 0.6}
  finger_perturbations: {}
