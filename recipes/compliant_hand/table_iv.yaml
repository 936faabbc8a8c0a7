# Compliant-hand paper, Table IV (Sec. IV-C): the SL and ResRL + CL policies of Table III on the
# five novel objects, each in a hole of its own clearance (gum box 1.0, wire roll 0.25, hollow
# box 1.5, star prism 2.5, flower prism 0.5 mm, in the objects' files), 30 episodes per object
# and policy; success, glances and the mean insertion time (simulated seconds). The models are
# those of recipes/compliant_hand/table_iii.yaml (train.from_recipe): its run folder under the
# same --out is used when it finished with its current settings, and its collect and train
# stages run first otherwise. No policy is trained on these objects. Reference values are
# printed beside the table, never used to fit.
name: compliant_hand_table_iv
description: >-
  Table IV (ResRL + CL and SL on the five novel objects at their clearances) with finger
  perturbations and the Model-O-like hand, the policies of Table III;
  x, y ~ U[-15, 15] mm, yaw ~ U[-12, 12] deg; 15 glances or 25 mm / 25 deg drift.
seed: 4

scene:
  robot: {name: floating}
  # Table III's hand and physics (train.from_recipe checks they match): see table_iii.yaml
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
  objects: [gum_box, wire_roll, hollow_box, star_prism, flower_prism]
  hole: {board_size_mm: 120, thickness_mm: 30, depth_mm: 25}
  # Table III's hull sides (train.from_recipe checks they match): see table_iii.yaml
  curve_segments: 32

# Table III's physics: see table_iii.yaml (the 1/300 s step with the damped joints)
physics: {timestep_s: 0.0033333333333333335, solver: dantzig, global_cfm: 1.0e-8, solver_iterations: 120, contact_threshold_mm: 2}

uncertainty: {x_range_mm: 15, y_range_mm: 15, yaw_deg: 12, roll_pitch_deg: 0}

episode: {max_glances: 15, max_drift_mm: 25, max_drift_deg: 25, insertion_depth_mm: 5}

glance:
  name: finger_perturbations
  params: {pushdown_force_n: 8, max_descent_mm: 10, n_bins: 20, tension_gain: 0.5}

controller:
  name: sl
  params: {model: tcn, classifier: insertion_classifier, max_step_mm: 15, max_yaw_step_deg: 12}

train:
  from_recipe: table_iii.yaml

eval:
  episodes_per_object: 30
  baselines:
    - {name: rl, label: resrl_cl, params: {model: resrl_cl_policy}}
    # not in the paper, ceilings: each move by the true error; ground truth ends the episode
    # (what the hand, the contact and the hole allow), and the same aim off by noise at the
    # localisation TCN's own held-out mean error, judged by the classifier as SL is (the gap
    # between it and SL is the policy's share)
    - {name: oracle, label: oracle}
    - {name: oracle, label: oracle_tcn, params: {noise_from: tcn, classifier: insertion_classifier}}

report:
  reference: compliant_hand_table_iv
