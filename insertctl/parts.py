"""The registries of every part a recipe picks by name.

Entries name their implementation by import path, so validating a recipe stays light.
"""

from __future__ import annotations

from insertctl.controller.params import (
    DFCParams,
    NoCorrectionParams,
    PoseEstimateParams,
    RandomParams,
    ResampleParams,
    RLParams,
    SchemeParams,
    SLParams,
    TeacherParams,
)
from insertctl.episodes.params import (
    CollaborativeParams,
    TactileInsertionParams,
    TactilePoseParams,
)
from insertctl.glance.params import (
    ArmTiltsParams,
    FingerPerturbationsParams,
    VerticalPressParams,
)
from insertctl.model.params import DFCGainParams, GMMParams, PoseViTParams, TCNParams
from insertctl.model.rl_training import TD3ModelParams
from insertctl.registry import NoParams, Registry
from insertctl.scene.gripper import ParallelGripperParams
from insertctl.scene.hand import RigidHolderParams
from insertctl.scene.impedance_arm import ImpedanceParams
from insertctl.scene.model_o import ModelOParams
from insertctl.scene.robot import FloatingParams
from insertctl.scene.tactile import GelSightParams

GLANCE_LOOP, COLLABORATIVE = ("glance_loop",), ("collaborative",)
TACTILE = ("tactile_pose", "tactile_insertion")
TACTILE_INSERTION = ("tactile_insertion",)

# `kinds` (meta): the episode kinds a part fits; `stages`: where a controller may drive
EPISODE_KINDS = Registry("episode kind")
EPISODE_KINDS.add(
    "glance_loop",
    "insertctl.episodes.glance_loop:GLANCE_LOOP",
    NoParams,
    "compliant-hand paper III: glance, decide, move, until in or out of glances",
)
EPISODE_KINDS.add(
    "collaborative",
    "insertctl.episodes.collaborative:COLLABORATIVE",
    CollaborativeParams,
    "collaborative paper V: impedance control at 100 Hz, teacher demonstrations, schemes A-E",
)
EPISODE_KINDS.add(
    "tactile_pose",
    "insertctl.episodes.tactile_pose:TACTILE_POSE",
    TactilePoseParams,
    "tactile paper V-B: displaced grasps, two GelSight images each, in-hand pose estimation",
)
EPISODE_KINDS.add(
    "tactile_insertion",
    "insertctl.episodes.tactile_insertion:TACTILE_INSERTION",
    TactileInsertionParams,
    "tactile paper V-C: pivot, grasp at a vision estimate, push, tactile correction, insertion",
)

ROBOTS = Registry("robot")
ROBOTS.add(
    "floating",
    "insertctl.scene.robot:FloatingWrist",
    FloatingParams,
    "Cartesian wrist on a force-limited constraint",
    kinds=GLANCE_LOOP + TACTILE,
)
ROBOTS.add(
    "kuka_iiwa",
    "insertctl.scene.impedance_arm:ImpedanceArm",
    ImpedanceParams,
    "KUKA iiwa (bundled with pybullet) under Cartesian impedance, collaborative paper eqs. (5)-(6)",
    kinds=COLLABORATIVE,
)
ROBOTS.add(
    "franka_panda",
    "insertctl.scene.robot:load_arm",
    NoParams,
    "Franka Panda URDF bundled with pybullet (loads; no episode kind drives it yet)",
    kinds=(),
)

HANDS = Registry("hand")
HANDS.add(
    "rigid_holder",
    "insertctl.scene.hand:RigidHolder",
    RigidHolderParams,
    "object fixed to the palm",
    kinds=GLANCE_LOOP + COLLABORATIVE,
)
HANDS.add(
    "model_o",
    "insertctl.scene.model_o:ModelO",
    ModelOParams,
    "Model-O-like underactuated three-finger hand: tendon-driven spring-loaded fingers (compliant-hand paper)",
    kinds=GLANCE_LOOP,
)
HANDS.add(
    "parallel_gripper",
    "insertctl.scene.gripper:ParallelGripper",
    ParallelGripperParams,
    "WSG-32-like two-finger gripper, coupled prismatic fingers under a force limit (tactile paper)",
    kinds=TACTILE,
)

TACTILE_SENSORS = Registry("tactile sensor")
TACTILE_SENSORS.add(
    "gelsight_mini",
    "insertctl.scene.tactile:GelSight",
    GelSightParams,
    "GelSight-Mini-like gel pad, 18.6 x 14.3 mm, images from the contact (tactile paper III-B)",
    kinds=TACTILE,
)

GLANCES = Registry("glance primitive")
GLANCES.add(
    "vertical_press",
    "insertctl.glance.vertical_press:VerticalPress",
    VerticalPressParams,
    "compliant-hand paper III-B: push down, then press harder and softer",
    kinds=GLANCE_LOOP,
)
GLANCES.add(
    "arm_tilts",
    "insertctl.glance.arm_tilts:ArmTilts",
    ArmTiltsParams,
    "compliant-hand paper III-B: push down, then tilt the wrist about the contact, three ways",
    kinds=GLANCE_LOOP,
)
GLANCES.add(
    "finger_perturbations",
    "insertctl.glance.finger_perturbations:FingerPerturbations",
    FingerPerturbationsParams,
    "compliant-hand paper III-B: push down, then each finger in turn pulls harder and lets go",
    kinds=GLANCE_LOOP,
)

CONTROLLERS = Registry("controller")
CONTROLLERS.add(
    "random",
    "insertctl.controller.random:RandomController",
    RandomParams,
    "uniform random planar actions (baseline)",
    kinds=GLANCE_LOOP,
)
CONTROLLERS.add(
    "resample",
    "insertctl.controller.resample:ResampleController",
    ResampleParams,
    "compliant-hand paper IV-B: each glance at a fresh error from the recipe's ranges (data)",
    kinds=GLANCE_LOOP,
    stages=("collect",),
)
CONTROLLERS.add(
    "sl",
    "insertctl.controller.sl:SupervisedController",
    SLParams,
    "compliant-hand paper eq. (2): a = -f_sl(o), the TCN's error estimate; the classifier ends episodes",
    kinds=GLANCE_LOOP,
    stages=("eval",),
)
CONTROLLERS.add(
    "rl",
    "insertctl.controller.rl:RLController",
    RLParams,
    "compliant-hand paper III-G/H: a trained TD3 policy, alone (rl) or on the DFC prior (resrl, eq. 4)",
    kinds=GLANCE_LOOP,
    stages=("eval",),
)
CONTROLLERS.add(
    "dfc",
    "insertctl.controller.dfc:DirectForceController",
    DFCParams,
    "Direct Force Control, compliant-hand paper eq. (1)",
    kinds=GLANCE_LOOP,
)
CONTROLLERS.add(
    "teacher",
    "insertctl.controller.orientation:teacher",
    TeacherParams,
    "collaborative paper V-B: simulated teacher's corrective torque (demonstrations)",
    kinds=COLLABORATIVE,
    stages=("collect",),
)
for _name, _letter, _params, _what in (
    ("no_correction", "A", NoCorrectionParams, "no correction"),
    ("gaussian", "B", SchemeParams, "Gaussian noise with the demonstrations' covariance"),
    ("uniform", "C", SchemeParams, "uniform noise within the demonstrations' range"),
    ("gmm_sample", "D", SchemeParams, "a sample of the GMM's p(omega | wrench), eq. (4)"),
    ("gmr", "E", SchemeParams, "GMR, the conditional expectation"),
):
    CONTROLLERS.add(
        _name,
        f"insertctl.controller.orientation:{_name}",
        _params,
        f"collaborative paper V-C scheme {_letter}: {_what}",
        kinds=COLLABORATIVE,
        stages=("eval",),
    )

CONTROLLERS.add(
    "displacements",
    "insertctl.controller.tactile:displacements",
    NoParams,
    "tactile paper V-B: grasps at random SE(2) in-hand displacements (data collection)",
    kinds=TACTILE,
    stages=("collect",),
)
CONTROLLERS.add(
    "tactile_estimate",
    "insertctl.controller.tactile:tactile_estimate",
    PoseEstimateParams,
    "tactile paper V-B: in-hand pose (dx, dz, dtheta) from both pads' images, a pose_vit model",
    kinds=("tactile_pose",),
    stages=("eval",),
)
CONTROLLERS.add(
    "vis",
    "insertctl.controller.tactile:vis",
    NoParams,
    "tactile paper V-C Vis: insert at the vision estimate's grasp",
    kinds=TACTILE_INSERTION,
    stages=("eval",),
)
for _name, _what in (
    ("vis_tac", "Vis + Tac: correct the wrist by the in-hand pose from the pads' images"),
    ("regrasp", "Regrasp: place the peg, grasp it again, then correct as Vis + Tac"),
):
    CONTROLLERS.add(
        _name,
        f"insertctl.controller.tactile:{_name}",
        PoseEstimateParams,
        f"tactile paper V-C {_what}",
        kinds=TACTILE_INSERTION,
        stages=("eval",),
    )

MODELS = Registry("model")
MODELS.add(
    "dfc_gain",
    "insertctl.model.dfc_gain:fit_dfc_gain",
    DFCGainParams,
    "least-squares K_p of eq. (1) from collected glances",
    kinds=GLANCE_LOOP,
)
MODELS.add(
    "tcn",
    "insertctl.model.tcn:fit_tcn",
    TCNParams,
    "compliant-hand paper III-D/F: TCN over one encoded glance, f_sl (localisation) or the insertion classifier",
    kinds=GLANCE_LOOP,
)
MODELS.add(
    "td3",
    "insertctl.model.rl_training:fit_td3",
    TD3ModelParams,
    "compliant-hand paper III-G/H: TD3 + PER trained on the glance environment (rl, resrl; curriculum)",
    kinds=GLANCE_LOOP,
    session=True,
)
MODELS.add(
    "gmm",
    "insertctl.model.gmm:fit_gmm",
    GMMParams,
    "collaborative paper III-B: GMM over (wrench, omega), K by BIC, from demonstrations",
    kinds=COLLABORATIVE,
)
MODELS.add(
    "pose_vit",
    "insertctl.model.pose_vit:fit_pose_vit",
    PoseViTParams,
    "tactile paper V-B: Vision-Transformer on both pads' images, regression or contrastive",
    kinds=TACTILE,
)
