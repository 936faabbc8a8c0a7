"""The table of parts: every registry a recipe picks from by name, and the slots where a
recipe names them.

Entries name their implementation and their parameter model by import path, imported when
first used: this table imports nothing of the layers it names, so that every layer may read
it and validating a recipe stays light. A new part is one module and one line here.

Capabilities (meta `provides` of a part, `needs` of an episode kind, per slot) say what
fits what: a part that provides what a recipe's kind needs at a slot can be named there, and
one that does not is a validation error naming the slot and the missing capability.
"""

from __future__ import annotations

from dataclasses import dataclass

from insertctl.registry import NoParams, Registry

GLANCE_LOOP, COLLABORATIVE = ("glance_loop",), ("collaborative",)
TACTILE = ("tactile_pose", "tactile_insertion")
TACTILE_INSERTION = ("tactile_insertion",)

# Meta: `kinds`, the episode kinds a part fits (a scene part fits by its capabilities
# instead); `stages`, where a controller may drive; `provides`, a scene part's capabilities;
# `needs`, per slot, the capabilities a kind (or a part) needs of the part named there;
# `checks`, "module:function(params, recipe) -> problems" for a part's own stability rules.
EPISODE_KINDS = Registry("episode kind")
EPISODE_KINDS.add(
    "glance_loop",
    "insertctl.episodes.glance_loop:GLANCE_LOOP",
    NoParams,
    "compliant-hand paper III: glance, decide, move, until in or out of glances",
    needs={"scene.robot": ("cartesian_wrist",), "scene.hand": ("grasps",)},
)
EPISODE_KINDS.add(
    "collaborative",
    "insertctl.episodes.collaborative:COLLABORATIVE",
    "insertctl.episodes.params:CollaborativeParams",
    "collaborative paper V: impedance control at 100 Hz, teacher demonstrations, schemes A-E",
    needs={"scene.robot": ("torque_controlled",)},
)
EPISODE_KINDS.add(
    "tactile_pose",
    "insertctl.episodes.tactile_pose:TACTILE_POSE",
    "insertctl.episodes.params:TactilePoseParams",
    "tactile paper V-B: displaced grasps, two GelSight images each, in-hand pose estimation",
    needs={"scene.hand": ("parallel_jaw", "tactile_pads"), "scene.tactile": ("tactile_image",)},
)
EPISODE_KINDS.add(
    "tactile_insertion",
    "insertctl.episodes.tactile_insertion:TACTILE_INSERTION",
    "insertctl.episodes.params:TactileInsertionParams",
    "tactile paper V-C: pivot, grasp at a vision estimate, push, tactile correction, insertion",
    needs={
        "scene.robot": ("cartesian_wrist",),
        "scene.hand": ("parallel_jaw", "tactile_pads"),
        "scene.tactile": ("tactile_image",),
    },
)

ROBOTS = Registry("robot")
ROBOTS.add(
    "floating",
    "insertctl.scene.robot:FloatingWrist",
    "insertctl.scene.robot:FloatingParams",
    "Cartesian wrist on a force-limited constraint",
    provides=("cartesian_wrist",),
)
ROBOTS.add(
    "kuka_iiwa",
    "insertctl.scene.impedance_arm:ImpedanceArm",
    "insertctl.scene.impedance_arm:ImpedanceParams",
    "KUKA iiwa (bundled with pybullet) under Cartesian impedance, collaborative paper eqs. (5)-(6)",
    provides=("torque_controlled",),
)
ROBOTS.add(
    "franka_panda",
    "insertctl.scene.robot:load_arm",
    NoParams,
    "Franka Panda URDF bundled with pybullet (loads; no episode kind drives it yet)",
    provides=(),
)

HANDS = Registry("hand")
HANDS.add(
    "rigid_holder",
    "insertctl.scene.hand:RigidHolder",
    "insertctl.scene.hand:RigidHolderParams",
    "object fixed to the palm",
    provides=("grasps",),
)
HANDS.add(
    "model_o",
    "insertctl.scene.model_o:ModelO",
    "insertctl.scene.model_o:ModelOParams",
    "Model-O-like underactuated three-finger hand: tendon-driven spring-loaded fingers (compliant-hand paper)",
    provides=("grasps", "tendon"),
    checks="insertctl.scene.model_o:recipe_problems",
)
HANDS.add(
    "parallel_gripper",
    "insertctl.scene.gripper:ParallelGripper",
    "insertctl.scene.gripper:ParallelGripperParams",
    "WSG-32-like two-finger gripper, coupled prismatic fingers under a force limit (tactile paper)",
    provides=("parallel_jaw", "tactile_pads"),
)

TACTILE_SENSORS = Registry("tactile sensor")
TACTILE_SENSORS.add(
    "gelsight_mini",
    "insertctl.scene.tactile:GelSight",
    "insertctl.scene.tactile:GelSightParams",
    "GelSight-Mini-like gel pad, 18.6 x 14.3 mm, images from the contact (tactile paper III-B)",
    provides=("tactile_image",),
)

GLANCES = Registry("glance primitive")
GLANCES.add(
    "vertical_press",
    "insertctl.glance.vertical_press:VerticalPress",
    "insertctl.glance.params:VerticalPressParams",
    "compliant-hand paper III-B: push down, then press harder and softer",
    kinds=GLANCE_LOOP,
)
GLANCES.add(
    "arm_tilts",
    "insertctl.glance.arm_tilts:ArmTilts",
    "insertctl.glance.params:ArmTiltsParams",
    "compliant-hand paper III-B: push down, then tilt the wrist about the contact, three ways",
    kinds=GLANCE_LOOP,
)
GLANCES.add(
    "finger_perturbations",
    "insertctl.glance.finger_perturbations:FingerPerturbations",
    "insertctl.glance.params:FingerPerturbationsParams",
    "compliant-hand paper III-B: push down, then each finger in turn pulls harder and lets go",
    kinds=GLANCE_LOOP,
    needs={"scene.hand": ("tendon",)},
)

CONTROLLERS = Registry("controller")
CONTROLLERS.add(
    "random",
    "insertctl.controller.random:RandomController",
    "insertctl.controller.params:RandomParams",
    "uniform random planar actions (baseline)",
    kinds=GLANCE_LOOP,
)
CONTROLLERS.add(
    "resample",
    "insertctl.controller.resample:ResampleController",
    "insertctl.controller.params:ResampleParams",
    "compliant-hand paper IV-B: each glance at a fresh error from the recipe's ranges (data)",
    kinds=GLANCE_LOOP,
    stages=("collect",),
)
CONTROLLERS.add(
    "oracle",
    "insertctl.controller.oracle:OracleController",
    "insertctl.controller.params:OracleParams",
    "not in the paper, a ceiling: each move by the object's true error (optionally off by noise)",
    kinds=GLANCE_LOOP,
    stages=("eval",),
)
CONTROLLERS.add(
    "sl",
    "insertctl.controller.sl:SupervisedController",
    "insertctl.controller.params:SLParams",
    "compliant-hand paper eq. (2): a = -f_sl(o), the TCN's error estimate; the classifier ends episodes",
    kinds=GLANCE_LOOP,
    stages=("eval",),
)
CONTROLLERS.add(
    "rl",
    "insertctl.controller.rl:RLController",
    "insertctl.controller.params:RLParams",
    "compliant-hand paper III-G/H: a trained TD3 policy, alone (rl) or on the DFC prior (resrl, eq. 4)",
    kinds=GLANCE_LOOP,
    stages=("eval",),
)
CONTROLLERS.add(
    "dfc",
    "insertctl.controller.dfc:DirectForceController",
    "insertctl.controller.params:DFCParams",
    "Direct Force Control, compliant-hand paper eq. (1)",
    kinds=GLANCE_LOOP,
)
CONTROLLERS.add(
    "teacher",
    "insertctl.controller.orientation:teacher",
    "insertctl.controller.params:TeacherParams",
    "collaborative paper V-B: simulated teacher's corrective torque (demonstrations)",
    kinds=COLLABORATIVE,
    stages=("collect",),
)
for _name, _letter, _params, _what in (
    ("no_correction", "A", "insertctl.controller.params:NoCorrectionParams", "no correction"),
    (
        "gaussian",
        "B",
        "insertctl.controller.params:SchemeParams",
        "Gaussian noise with the demonstrations' covariance",
    ),
    (
        "uniform",
        "C",
        "insertctl.controller.params:SchemeParams",
        "uniform noise within the demonstrations' range",
    ),
    (
        "gmm_sample",
        "D",
        "insertctl.controller.params:SchemeParams",
        "a sample of the GMM's p(omega | wrench), eq. (4)",
    ),
    ("gmr", "E", "insertctl.controller.params:SchemeParams", "GMR, the conditional expectation"),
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
    "axis_oracle",
    "insertctl.controller.orientation:axis_oracle",
    "insertctl.controller.params:AxisOracleParams",
    "not in the paper, a ceiling: the reference turned towards the hole axis from the peg's true pose",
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
    "insertctl.controller.params:PoseEstimateParams",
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
        "insertctl.controller.params:InsertionEstimateParams",
        f"tactile paper V-C {_what}",
        kinds=TACTILE_INSERTION,
        stages=("eval",),
    )

CONTROLLERS.add(
    "pose_oracle",
    "insertctl.controller.tactile:pose_oracle",
    "insertctl.controller.params:PoseOracleParams",
    "not in the paper, a ceiling: Vis + Tac with the true in-hand pose (optionally off by noise)",
    kinds=TACTILE_INSERTION,
    stages=("eval",),
)

MODELS = Registry("model")
MODELS.add(
    "dfc_gain",
    "insertctl.model.dfc_gain:fit_dfc_gain",
    "insertctl.model.params:DFCGainParams",
    "least-squares K_p of eq. (1) from collected glances",
    kinds=GLANCE_LOOP,
)
MODELS.add(
    "tcn",
    "insertctl.model.tcn:fit_tcn",
    "insertctl.model.params:TCNParams",
    "compliant-hand paper III-D/F: TCN over one encoded glance, f_sl (localisation) or the insertion classifier",
    kinds=GLANCE_LOOP,
)
MODELS.add(
    "td3",
    "insertctl.training.rl:fit_td3",
    "insertctl.model.params:TD3ModelParams",
    "compliant-hand paper III-G/H: TD3 + PER trained on the glance environment (rl, resrl; curriculum)",
    kinds=GLANCE_LOOP,
    session=True,
)
MODELS.add(
    "gmm",
    "insertctl.model.gmm:fit_gmm",
    "insertctl.model.params:GMMParams",
    "collaborative paper III-B: GMM over (wrench, omega), K by BIC, from demonstrations",
    kinds=COLLABORATIVE,
)
MODELS.add(
    "pose_vit",
    "insertctl.model.pose_vit:fit_pose_vit",
    "insertctl.model.params:PoseViTParams",
    "tactile paper V-B: Vision-Transformer on both pads' images, regression or contrastive",
    kinds=TACTILE,
)

# The paper tables a recipe's `report.reference` names: the report that writes the table
# (ctx, episodes, models) -> main table; meta `values`: the paper's numbers; `main_table`: the
# main table's name where it is not the reference's; `join`: how the variants' tables join
# (default: one under another); `policy`: a compliant-hand policy table (Sec. IV-C);
# `claims`: (reference, table) -> the claims' verdicts on a table of the reference's layout,
# for the means over train.replicates.
PAPER_TABLES = Registry("paper table")
_REFS = "insertctl.report.references"
for _name, _title, _values in (
    ("compliant_hand_table_iii", "Table III", "COMPLIANT_HAND_TABLE_III"),
    ("compliant_hand_table_iv", "Table IV", "COMPLIANT_HAND_TABLE_IV"),
    ("compliant_hand_table_v", "Table V", "COMPLIANT_HAND_TABLE_V"),
):
    PAPER_TABLES.add(
        _name,
        "insertctl.report.compliant_hand:policy_report",
        summary=f"compliant-hand paper, {_title}",
        kinds=GLANCE_LOOP,
        values=f"{_REFS}:{_values}",
        main_table="insertion",
        policy=True,
        claims="insertctl.report.compliant_hand:policy_claims",
    )
PAPER_TABLES.add(
    "compliant_hand_table_ii",
    "insertctl.report.compliant_hand:report",
    summary="compliant-hand paper, Table II",
    kinds=GLANCE_LOOP,
    values=f"{_REFS}:COMPLIANT_HAND_TABLE_II",
    join="insertctl.report.compliant_hand:table_ii_join",
)
PAPER_TABLES.add(
    "compliant_hand_hand_study",
    "insertctl.report.compliant_hand:report",
    summary="compliant-hand paper, Table II (finger perturbations)",
    kinds=GLANCE_LOOP,
    values=f"{_REFS}:COMPLIANT_HAND_TABLE_II",
    join="insertctl.report.compliant_hand:hand_study_join",
    title="does compliance help?",
)
PAPER_TABLES.add(
    "compliant_hand_settings",
    "insertctl.report.compliant_hand:report",
    summary="compliant-hand paper, Table II's SL per setting (a study's variants, one row each)",
    kinds=GLANCE_LOOP,
    values=f"{_REFS}:COMPLIANT_HAND_TABLE_II",
    join="insertctl.report.compliant_hand:hand_study_join",
)
for _name, _title, _values in (
    ("collaborative_table_i", "Table I", "COLLABORATIVE_TABLE_I"),
    ("collaborative_table_ii", "Table II", "COLLABORATIVE_TABLE_II"),
):
    PAPER_TABLES.add(
        _name,
        "insertctl.report.collaborative:report",
        summary=f"collaborative paper, {_title}",
        kinds=COLLABORATIVE,
        values=f"{_REFS}:{_values}",
    )
PAPER_TABLES.add(
    "tactile_table_i",
    "insertctl.report.tactile:pose_report",
    summary="tactile paper, Table I",
    kinds=("tactile_pose",),
    values=f"{_REFS}:TACTILE_TABLE_I",
)
PAPER_TABLES.add(
    "tactile_table_ii",
    "insertctl.report.tactile:insertion_report",
    summary="tactile paper, Table II",
    kinds=TACTILE_INSERTION,
    values=f"{_REFS}:TACTILE_TABLE_II",
)


@dataclass(frozen=True)
class Slot:
    """A place where a recipe names a part: its keys, its registry, and whether it holds a
    list of parts."""

    keys: tuple[str, ...]
    registry: Registry
    many: bool = False

    @property
    def path(self) -> str:
        return ".".join(self.keys)

    @property
    def item_path(self) -> str:
        """The path of one part at this slot, as `--set` and `insertctl fields` write it."""
        return self.path + (".N" if self.many else "")


# The slots, read by the loader (validation), `insertctl fields` and the tests.
SLOTS = (
    Slot(("kind",), EPISODE_KINDS),
    Slot(("scene", "robot"), ROBOTS),
    Slot(("scene", "hand"), HANDS),
    Slot(("scene", "tactile"), TACTILE_SENSORS),
    Slot(("glance",), GLANCES),
    Slot(("controller",), CONTROLLERS),
    Slot(("collect", "policy"), CONTROLLERS),
    Slot(("eval", "baselines"), CONTROLLERS, many=True),
    Slot(("train", "models"), MODELS, many=True),
)
_BY_PATH = {s.path: s for s in SLOTS}


def slot(path: str) -> Slot:
    """The slot at a dotted path ("scene.hand")."""
    return _BY_PATH[path]
