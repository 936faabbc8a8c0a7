# Collaborative paper, Table II: scheme D on the wooden peg / rubber hole, with the GMM
# learned on the steel pair (D1) and with one learned on the wooden pair (D2).
name: collaborative_table_ii
description: >-
  As Table I's recipe; 15 demonstrations on each pair, one GMM per pair; eval on the wooden
  pair only (1.5 mm clearance, higher friction): 25 trials of D with each model, tilts on a
  5 x 5 grid over [-20, 20] deg (the hole's own orientation among them; the paper ran 20, which
  no odd-sided grid gives).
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
    spiral: {confirm_mm: 0.15}
    # the wooden pair's 1.5 mm clearance lets a peg 20 mm in lean up to 4.4° (l sin θ + d cos θ
    # = D: l 20, d 16.5, D 18 mm), and Bullet's rounded edges (its 1 mm collision margin) about
    # 1° more: a peg in at 6° has gone through the wall, one at 5.2° has not (Table I keeps 5°,
    # its steel pair leans 0.1°)
    aligned_deg: 6

scene:
  robot:
    name: kuka_iiwa
    params: {stiffness_n_m: 400, stiffness_nm_rad: 2, damping_factor: 2}
  ft_sensor: {rate_hz: 100, force_noise_n: 0.05, torque_noise_nm: 0.002}
  objects: [steel_peg, wooden_peg]
  hole: {construction: box_ring, ring_boxes: 32, board_size_mm: 120, thickness_mm: 30}

# 200 Hz (twice the control rate), the pyramid friction cone and a contact ERP of 0.5: at
# Bullet's default ERP (0.2) a tilted peg sinks 0.5-0.8 mm into the walls of this 0.04 mm fit and
# wedges 6-10 mm deep; at 0.5 it wedges about 4 mm in (tests/test_impedance.py). 0.8 sinks least
# but flung more collapsed pegs off in trials (invalid), 0.5 the fewest of the three.
physics: {timestep_s: 0.005, solver_iterations: 50, contact_threshold_mm: 1, contact_erp: 0.5, cone_friction: false}

controller: {name: gmm_sample, label: D1, params: {model: gmm_steel}}

collect:
  # 25 attempts per pair: the GMM takes the first 15 completed (a failed one is replaced by
  # the next); the model record and the table note count both
  episodes_per_object: 25
  policy: {name: teacher}

train:
  models:
    - {name: gmm, label: gmm_steel, params: {objects: [steel_peg], demonstrations: 15}}
    - {name: gmm, label: gmm_wood, params: {objects: [wooden_peg], demonstrations: 15}}

eval:
  objects: [wooden_peg]
  episodes_per_object: 25
  baselines:
    - {name: gmm_sample, label: D2, params: {model: gmm_wood}}
    # not in the paper: the ceiling, the orientation corrected from the true pose
    - {name: axis_oracle, label: oracle, params: {gain_per_s: 1.0}}

report:
  reference: collaborative_table_ii
