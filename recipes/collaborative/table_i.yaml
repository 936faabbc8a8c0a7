# Collaborative paper, Table I: schemes A-E on the steel pair (Sec. V-C), from a GMM learned
# on 15 simulated teacher demonstrations (V-B).
name: collaborative_table_i
description: >-
  KUKA iiwa under Cartesian impedance (K = 400 N/m, 2 N·m/rad; D = 2√K), steel peg in a
  steel hole (0.04 mm total clearance) on a ring of box primitives. Collect: 15
  completed demonstrations, reference tilted ~ U[-20, 20] deg about x and y, spiral search,
  then a simulated teacher at 100 N/m and 0.5 N·m/rad. Train: GMM over (wrench, omega), K =
  1…20 by BIC. Eval: 50 trials per scheme, tilts on a 5 x 5 grid over [-20, 20] deg (each
  point twice, the hole's own orientation among them), 20 s each.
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

# 200 Hz (twice the control rate), the pyramid friction cone and a contact ERP of 0.5: at
# Bullet's default ERP (0.2) a tilted peg sinks 0.5-0.8 mm into the walls of this 0.04 mm fit and
# wedges 6-10 mm deep; at 0.5 it wedges about 4 mm in (tests/test_impedance.py). 0.8 sinks least
# but flung more collapsed pegs off in trials (invalid), 0.5 the fewest of the three.
physics: {timestep_s: 0.005, solver_iterations: 50, contact_threshold_mm: 1, contact_erp: 0.5, cone_friction: false}

controller: {name: gmm_sample, label: D, params: {model: gmm}}

collect:
  # 25 attempts per pair: the GMM takes the first 15 completed (a failed one is replaced by
  # the next); the model record and the table note count both
  episodes_per_object: 25
  policy:
    name: teacher
    params: {gain_nm_rad: 6, integral_nm_rad_s: 6, delay_s: 0.2, noise_nm: 0.02, limit_nm: 1}

train:
  models:
    - {name: gmm, params: {k_max: 20, seed: 0, demonstrations: 15}}

eval:
  episodes_per_object: 50
  baselines:
    - {name: no_correction, label: A}
    - {name: gaussian, label: B, params: {model: gmm}}
    - {name: uniform, label: C, params: {model: gmm}}
    - {name: gmr, label: E, params: {model: gmm}}
    # not in the paper: the ceiling, the orientation corrected from the true pose
    - {name: axis_oracle, label: oracle, params: {gain_per_s: 1.0}}

report:
  reference: collaborative_table_i
