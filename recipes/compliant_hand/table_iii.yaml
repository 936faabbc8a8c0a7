# Compliant-hand paper, Table III, all six rows: Random actions, DFC, SL, RL, ResRL and
# ResRL + CL (Sec. IV-A, IV-C, policy evaluation): 30 episodes per training object and
# controller with the Model-O-like hand and finger perturbations. As in the paper the insertion
# classifier ends the evaluation episodes (for every controller); ground truth is logged beside
# it, and ends the RL training episodes. The glances are Table II's finger-perturbation
# collection (collect.from_recipe: the same hand, physics, glance and objects, so one collection
# serves both tables). K_p of eq. (1) is fitted by least squares on them (the paper gives no
# value). RL, ResRL and
# ResRL + CL are TD3 + PER agents trained in the train stage through the glance environment
# (model td3, 320 episodes each). Reference values are printed beside the table, never used to fit.
name: compliant_hand_table_iii
description: >-
  Table III (Random actions, DFC, SL, RL, ResRL, ResRL + CL) with finger perturbations and
  the Model-O-like hand;
  x, y ~ U[-15, 15] mm, yaw ~ U[-12, 12] deg; 15 glances or 25 mm / 25 deg drift.
seed: 3

scene:
  robot: {name: floating}
  # 140 g finger links (mass scaling, a numerical device): they let the stiff servo-held
  # tendon run at the 1/360 s step below (omega * dt 0.64; 30 g links need 1/480 s and more)
  # the seated grasp (gap_mm at its default) on rigid-faced pads: table_ii.yaml says why (the
  # hand study, hand_study.yaml and README)
  hand:
    name: model_o
    # distal springs 0.4 N·m/rad at rest -30 deg keep the grasped distal joints off their
    # 110 deg limit (the default's soft springs curl them onto it: a grasp of rigid hooks); no
    # pad torsional or rolling friction: Bullet's Dantzig solver (physics below) leaves those
    # rows unsolved (the recipe check refuses them), and without them the hold bench's 100
    # episodes held 100 / 99 / 100 with finger perturbations, the vertical press and arm tilts
    # joint damping 0.002 N·m·s/rad: without it the grasped fingers ring in a 30 Hz limit
    # cycle (3-8 rad/s RMS at the joints with the object hanging still) that walks the object
    # through the pads' friction; with it the hold bench's 100 episodes held 100 / 100 / 100
    # at this 1/360 s step and at the 1/300 s below (README, hold table)
    params: {link_mass_g: 140, spring_nm_rad: [0.12, 0.4], rest_deg: [0, -30], joint_damping_nms_rad: 0.002}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  # Table II's objects (its collection has glances of the five novel ones too); the five
  # training objects are evaluated and train the RL methods
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid,
            gum_box, wire_roll, hollow_box, star_prism, flower_prism]
  hole: {board_size_mm: 120, thickness_mm: 30, depth_mm: 25}
  # the elliptical cylinder's hull of 32 sides, not 64: chords within 0.1 mm of the ellipse
  # (its hole, 40 sides from its 1.5 mm clearance, keeps within 0.15 mm), and its glances about
  # a quarter faster (the glances bench's realtime_factor_per_object, README Speed); Tables IV
  # and V, on these models, keep it (train.from_recipe checks)
  curve_segments: 32

# The grasp is as good as Bullet's solver converges: on the hold bench's 100 episodes
# (python -m insertctl.bench.hold) 50 solver iterations at 1/480 s with 70 g links held 95 %,
# 35 iterations 83 %, 25 iterations 56 %. 80 iterations hold all 100 with this recipe's finger
# perturbations, but with Table II's arm tilts and vertical press only 97 and 96; 120 hold all
# 100 with each primitive, for 18-22 % more wall time, so Tables II-V used 120 (until the
# Dantzig solver below).
# All these figures were measured while every lift began with a 185 N press that re-seated the
# object against the palm (fixed since); with lifts fixed the previous hand (the default springs,
# no pad friction) held 76 %, this one with the pads and 120 iterations (run through all 15
# glances of every episode) 99 % with
# finger perturbations, 100 % with Table II's vertical press and 100 % with its arm tilts of
# 2 deg (84 % with 4 deg; README).
# A 2 mm contact threshold (Bullet's default 20 mm keeps contact points of pieces 2 cm apart in
# the solver): 12 % faster steps of the hand, holds as well.
# Bullet's Dantzig solver (physics.solver) solves every step's normal, friction and joint rows
# at once instead of iterating towards them (friction as a box: each of two directions within
# mu N; torsional and rolling friction not at all), with a global CFM of 1e-8 so that a face's
# redundant contact points do not make its matrix singular (without it Bullet falls back to
# the 120 iterations on those steps). With the 120 iterations the grasp needed pad torsional and
# rolling friction (3 and 1 mm) as well as the distal springs to hold 99-100 % (README); with
# Dantzig and the springs alone the hold bench's 100 episodes held 100 / 99 / 100 with finger
# perturbations, Table II's vertical press and its arm tilts, 1 / 1 / 5 of them tipped past
# 20 deg (27 with finger perturbations before; code 58db9cd), and a glance runs about 3x
# faster. This recipe on another machine at c14c0c0: 99 with finger perturbations, the cuboid
# dropped once, none tipped (results/bench/hold.json).
# A 1/300 s step since the joint damping (code a95aeea): undamped it held 97 of the hold bench's
# 100 episodes with Table II's arm tilts (12 tipped past 20 deg), damped all 100 with each of
# Table II's three primitives, none tipped, the bench's glances in about 0.8x the wall time of
# 1/360 s (the tables' own collections at 54f7fa9 took about what they took at 1/360 s
# undamped: README); 1/240 s held all 100 too, but tipped one with the vertical press: not
# adopted.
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

# Table II's finger-perturbation collection (76 training episodes of 15 glances per object,
# 22 % of them drawn inside the hole, and 14 held-out ones; table_ii.yaml): its collect stage
# runs first where it has not finished with its current settings, and its data is linked in
collect: {from_recipe: table_ii.yaml, from_variant: finger_perturbations}

train:
  models:
    # SL and the classifier are trained on the glances of as many episodes as the RL methods
    # train for (IV-C: "SL was trained with the same amount of episodes", which is why Tables
    # II and III differ): each object's first 64, 320 in all, 15 glances each
    - name: tcn
      label: tcn
      params: {task: localisation, channels: 128, blocks: 3, max_episodes_per_object: 64, test_glances: 600}
    - name: tcn
      label: insertion_classifier
      # min_delta 1e-4: the early stop's least gain (table_ii.yaml says why)
      params: {task: classifier, channels: 128, blocks: 3, max_episodes_per_object: 64, test_glances: 300, min_delta: 1.0e-4}
    - {name: dfc_gain}
    # the RL actors start from an SL policy on 350 collected glances (IV-C: "350 samples
    # collected under a random policy"; here the resample policy's, which draws every glance
    # at a fresh error) and are frozen for their first 30 of 320 training episodes
    - name: tcn
      label: bootstrap_tcn
      params: {task: localisation, channels: 128, blocks: 3, max_glances_per_object: 70, test_glances: 600}
    - {name: td3, label: rl_policy, params: {method: rl, episodes: 320}}
    # ResRL's residual pi_phi is also fed pi_f's action, and its critics score the executed
    # pi_f + pi_phi (residual_sees_prior): pi_f reads the push-down force, which the frozen
    # trunk's 3-unit estimate does not carry, so a residual fed e~ alone could not start at SL
    # (its first action was 4.11 mm off SL's on held-out glances; 0.42 mm fed the prior, RL's
    # 0.38), and critics of pi_phi's own action scored a move they did not know
    - {name: td3, label: resrl_policy, params: {method: resrl, episodes: 320, residual_sees_prior: true}}
    - name: td3
      label: resrl_cl_policy
      params:
        method: resrl
        episodes: 320
        residual_sees_prior: true
        # seven levels, easy to hard (III-I, Fig. 4): a round peg is indifferent to yaw and a
        # square hole gives it room in the corners; then each object in its own hole in the
        # order of its rotational symmetry (round, 6-fold, 4-fold, 2-fold; the long cuboid
        # last), and finally all five pairs, the task evaluated
        curriculum:
          threshold: 0.6
          window: 10
          levels:
            - {pairs: [[cylinder, square_prism]], why: "round peg, square hole: no yaw to fix, room in the corners"}
            - {pairs: [[cylinder, cylinder]], why: "round peg in its own hole: position only"}
            - {pairs: [[hex_prism, hex_prism]], why: "6-fold symmetric: yaw within 30 deg"}
            - {pairs: [[square_prism, square_prism]], why: "4-fold symmetric: yaw within 45 deg"}
            - {pairs: [[elliptical_cylinder, elliptical_cylinder]], why: "2-fold symmetric"}
            - {pairs: [[cuboid, cuboid]], why: "2-fold symmetric and long: the least yaw tolerance"}
            - {pairs: [[cylinder, cylinder], [hex_prism, hex_prism], [elliptical_cylinder, elliptical_cylinder], [square_prism, square_prism], [cuboid, cuboid]], why: "all five training pairs, as evaluated"}

eval:
  episodes_per_object: 30
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid]
  baselines:
    - {name: dfc, params: {kp_source: trained, max_step_mm: 10, classifier: insertion_classifier}}
    - {name: random, params: {max_step_mm: 5, max_yaw_step_deg: 3, classifier: insertion_classifier}}
    - {name: rl, label: rl, params: {model: rl_policy}}
    - {name: rl, label: resrl, params: {model: resrl_policy}}
    - {name: rl, label: resrl_cl, params: {model: resrl_cl_policy}}
    # not in the paper, ceilings: each move by the true error; ground truth ends the episode
    # (what the hand, the contact and the hole allow), and the same aim off by noise at the
    # localisation TCN's own held-out mean error, judged by the classifier as SL is (the gap
    # between it and SL is the policy's share)
    - {name: oracle, label: oracle}
    - {name: oracle, label: oracle_tcn, params: {noise_from: tcn, classifier: insertion_classifier}}

report:
  reference: compliant_hand_table_iii
