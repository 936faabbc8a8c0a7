# When should ResRL + CL's curriculum advance? The paper (Sec. III-I) advances "once a success
# rate threshold is reached" and gives no threshold. Table III's agent (ResRL with the residual
# fed its prior, the trunk frozen, 320 episodes, Table III's seven levels) with the threshold
# over the last 10 training episodes at 0.3, 0.45 and 0.6; everything else as Table III. The
# training curves (the level reached, the episodes per level, the success over the last
# episodes on the whole task) choose Table III's default, never the paper's table. The rule,
# set before the runs finished: of the thresholds whose agent reaches the last level (all five pairs),
# the one with the highest training success over its last 30 episodes (all on the whole task);
# within 10 points of each other, the highest threshold (it advances on the most evidence).
# The evaluation (30 episodes per training object, ground truth ends them) is shown beside it.
name: compliant_hand_curriculum_study
description: >-
  ResRL + CL with the curriculum advancing at a success of 0.3, 0.45 and 0.6 over the last 10
  training episodes (Table III's agent, 320 episodes each); finger perturbations, the
  Model-O-like hand; ground truth ends the episodes.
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
  name: rl
  label: cl_0.3
  params: {model: cl_0.3, classifier: null}

# Table II's finger-perturbation collection, as Table III's
collect: {from_recipe: table_ii.yaml, from_variant: finger_perturbations}

train:
  models:
    - {name: dfc_gain}
    # Table III's bootstrap: an SL TCN on 350 collected glances, each training object an
    # equal share
    - name: tcn
      label: bootstrap_tcn
      params: {task: localisation, channels: 128, blocks: 3, max_glances_per_object: 70, test_glances: 600}
    # seven levels, easy to hard (III-I, Fig. 4): a round peg is indifferent to yaw and a
    # square hole gives it room in the corners; then each object in its own hole in the
    # order of its rotational symmetry (round, 6-fold, 4-fold, 2-fold; the long cuboid
    # last), and finally all five pairs, the task evaluated
    - name: td3
      label: cl_0.3
      params:
        method: resrl
        episodes: 320
        residual_sees_prior: true
        curriculum:
          threshold: 0.3
          window: 10
          levels: &levels  # (the same seven for each threshold)
            - {pairs: [[cylinder, square_prism]], why: "round peg, square hole: no yaw to fix, room in the corners"}
            - {pairs: [[cylinder, cylinder]], why: "round peg in its own hole: position only"}
            - {pairs: [[hex_prism, hex_prism]], why: "6-fold symmetric: yaw within 30 deg"}
            - {pairs: [[square_prism, square_prism]], why: "4-fold symmetric: yaw within 45 deg"}
            - {pairs: [[elliptical_cylinder, elliptical_cylinder]], why: "2-fold symmetric"}
            - {pairs: [[cuboid, cuboid]], why: "2-fold symmetric and long: the least yaw tolerance"}
            - {pairs: [[cylinder, cylinder], [hex_prism, hex_prism], [elliptical_cylinder, elliptical_cylinder], [square_prism, square_prism], [cuboid, cuboid]], why: "all five training pairs, as evaluated"}
    - name: td3
      label: cl_0.45
      params:
        method: resrl
        episodes: 320
        residual_sees_prior: true
        curriculum:
          threshold: 0.45
          window: 10
          levels: *levels
    - name: td3
      label: cl_0.6
      params:
        method: resrl
        episodes: 320
        residual_sees_prior: true
        curriculum:
          threshold: 0.6
          window: 10
          levels: *levels

eval:
  episodes_per_object: 30
  objects: [cylinder, hex_prism, elliptical_cylinder, square_prism, cuboid]
  baselines:
    - {name: rl, label: cl_0.45, params: {model: cl_0.45, classifier: null}}
    - {name: rl, label: cl_0.6, params: {model: cl_0.6, classifier: null}}

report:
  reference: compliant_hand_table_iii
