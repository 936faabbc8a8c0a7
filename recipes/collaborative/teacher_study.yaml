# Collaborative paper, not a paper table: which part of the demonstrations moves scheme D?
# Where the teacher grasps (the flange above the wrist sensor, as in Fig. 1, or the holder
# below it, so that the sensor reads the teacher's own torque) x which demonstrations the GMM
# is fitted on (the completed ones only, as the paper's 15 were, or every attempt). Scheme D
# and the oracle (the ceiling the contact allows) on the steel pair, Table I's settings.
name: collaborative_teacher_study
description: >-
  Table I's scene and schemes, steel pair: 25 demonstration attempts per setting, a GMM on the
  first 15 completed (completed) or on all 25 attempts, the failed ones too (all), then scheme D
  and the axis oracle, 25 trials each on the 5 x 5 grid of tilts over [-20, 20] deg. Variants:
  teacher grip (flange, holder) x demonstrations (completed, all).
seed: 0

kind:
  name: collaborative
  params:
    control_hz: 100
    perturbation_deg: 20
    eval_grid: [5, 5]
    eval_range_deg: 20
    hole_offset_mm: 2
    demo_stiffness_n_m: 100
    demo_stiffness_nm_rad: 0.5
    push_force_n: 2
    # the point held after the search: 50 mm up the 100 mm peg's axis from its tip. Chosen by
    # the oracle's success over both pairs (Table I's 50 steel starts and Table II's 25), with
    # the confirmed find below: the tip 26, 25 mm 49, 40 mm 62, 50 mm 67, 60 mm 49, the flange
    # 50 of 75 (python -m insertctl.bench.preparation, results/bench/preparation.json)
    held_mm: 50
    settle_s: 8
    full_depth_mm: 20
    trial_s: 20
    # confirm_mm: a sideways transient finds the hole only once the end face has then sunk
    # 0.15 mm (within 0.5 s; else the spiral goes on). Without it the search stopped on a rim in
    # 6 of Table I's 50 starts, 3 of Table II's 25 and 12 of the 100 demonstration attempts;
    # with 0.15 mm in none, and the oracle inserts 67 of 75 (65 without, 60 with 0.3 mm):
    # results/bench/preparation.json (with it), preparation_unconfirmed.json (without) and
    # preparation_confirm_0.3.json (python -m insertctl.bench.preparation, their commands)
    spiral: {pitch_mm: 1.2, speed_mm_s: 5, contact_force_n: 2, push_force_n: 2, confirm_mm: 0.15}

scene:
  robot:
    name: kuka_iiwa
    params: {stiffness_n_m: 400, stiffness_nm_rad: 2, damping_factor: 2}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [steel_peg]
  hole: {construction: box_ring, ring_boxes: 32, board_size_mm: 120, thickness_mm: 30}

# as Table I's recipe (its comment says why)
physics: {timestep_s: 0.005, solver_iterations: 50, contact_threshold_mm: 1, contact_erp: 0.5, cone_friction: false}

controller: {name: gmm_sample, label: D, params: {model: gmm}}

collect:
  episodes_per_object: 25
  policy:
    name: teacher
    params: {gain_nm_rad: 6, integral_nm_rad_s: 6, delay_s: 0.2, noise_nm: 0.02, limit_nm: 1}

train:
  models:
    - {name: gmm, params: {k_max: 20, seed: 0, demonstrations: 15}}

eval:
  episodes_per_object: 25
  baselines:
    # not in the paper: the ceiling, the orientation corrected from the true pose
    - {name: axis_oracle, label: oracle, params: {gain_per_s: 1.0}}

report:
  reference: none

variants:
  flange_completed: {}
  flange_all:
    train.models: [{name: gmm, params: {k_max: 20, seed: 0, completed_only: false}}]
  holder_completed:
    kind.params.teacher_grip: holder
  holder_all:
    kind.params.teacher_grip: holder
    train.models: [{name: gmm, params: {k_max: 20, seed: 0, completed_only: false}}]
