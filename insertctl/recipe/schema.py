"""Recipe schema (pydantic v2). Units are in the field names; every field is described.

Components picked by name (`{name: ..., params: {...}}`) are checked against their registry
by the loader, which then replaces `params` with the registered parameter model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from insertctl.later import added_later


class FTSensorConfig(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    rate_hz: float = Field(
        100.0,
        gt=0,
        le=2000,
        description="Sample rate (the compliant-hand paper's FT-300 streams at 100 Hz).",
    )
    force_noise_n: float = Field(
        0.0, ge=0, description="Std. dev. of Gaussian noise on each force axis."
    )
    torque_noise_nm: float = Field(
        0.0, ge=0, description="Std. dev. of Gaussian noise on each torque axis."
    )
    force_bias_n: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="Constant force offset."
    )
    torque_bias_nm: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="Constant torque offset."
    )


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_assignment=False)


LABEL = r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$"


class Component(Strict):
    name: str = Field(description="Registry name.")
    label: str | None = Field(
        None,
        pattern=LABEL,
        max_length=64,
        description="Name in tables and model files (default: the registry name); lets one part appear twice with other params.",
    )
    params: Any = Field(
        default_factory=dict, description="Parameters of the named part (see its registry entry)."
    )

    @property
    def key(self) -> str:
        """How tables, model files and `required_models` name this component."""
        return self.label or self.name


class HoleConfig(Strict):
    clearance_mm: float | None = Field(
        None,
        gt=0,
        le=20,
        description="Total clearance override (hole size minus object size); default: each object's own.",
    )
    board_size_mm: float = Field(
        120.0, gt=0, le=1000, description="Side of the square board the hole is cut through."
    )
    thickness_mm: float = Field(
        30.0, gt=0, le=200, description="Board thickness (the hole goes through)."
    )
    depth_mm: float | None = Field(
        None,
        gt=0,
        le=200,
        description="A blind hole this deep, its bottom a plug in the board (default: the hole goes through): an object that leaves the hand inside the hole rests on the bottom.",
    )
    friction: float = Field(
        1.0,
        gt=0,
        le=2,
        description="Board friction; Bullet multiplies it with the object's, so 1.0 leaves the object's pair value.",
    )
    construction: Literal["trimesh", "convex_pieces", "box_ring"] = Field(
        "trimesh",
        description="Board collision: one static triangle mesh (fast), static convex pieces, or (round holes) a ring of box primitives at the rim, where a tilted peg wedges.",
    )
    ring_boxes: int = Field(
        96,
        ge=12,
        le=256,
        description="box_ring: boxes around the hole (inner faces tangent to its circle); each one a peg inside touches costs contact points.",
    )

    @model_validator(mode="after")
    def _depth_within_board(self) -> HoleConfig:
        if self.depth_mm is not None and self.depth_mm >= self.thickness_mm:
            raise ValueError(
                "depth_mm: must be less than thickness_mm (the plug sits in the board)"
            )
        return self

    def clearance_for(self, spec) -> float:
        """Total clearance (mm) of the hole for an object: the override, else the object's own."""
        return self.clearance_mm if self.clearance_mm is not None else spec.sim_clearance_mm


class SceneConfig(Strict):
    robot: Component = Field(
        default_factory=lambda: Component(name="floating"), description="Robot carrying the hand."
    )
    hand: Component = Field(
        default_factory=lambda: Component(name="rigid_holder"),
        description="Hand holding the object.",
    )
    ft_sensor: FTSensorConfig = Field(
        default_factory=FTSensorConfig, description="Wrist F/T sensor."
    )
    objects: list[str] = Field(min_length=1, description="Object names (objects/ and objects_dir).")
    objects_dir: Path | None = Field(
        None, description="Extra folder of object YAML files, relative to the recipe file."
    )
    hole: HoleConfig = Field(default_factory=HoleConfig, description="Hole board.")
    curve_segments: int = added_later(
        64,
        ge=8,
        le=512,
        multiple_of=4,
        description="Sides of the polygon that stands for a curved outline in a grasped object's convex collision hull: an ellipse (round objects are Bullet cylinders; a hole takes its sides from its clearance). Bullet's collision queries on a hull cost about its vertex count (two per side): the elliptical cylinder's 64 sides make its glance about 2.6 of the cuboid's, 32 sides keep its chords within 0.1 mm of the ellipse.",
    )
    tactile: Component | None = Field(
        None,
        description="Tactile sensor on each finger (a registered sensor), where the hand has pads.",
    )


class PhysicsConfig(Strict):
    timestep_s: float = Field(1 / 240, gt=0, le=0.02, description="Physics step.")
    solver_iterations: int = Field(
        50,
        ge=1,
        le=1000,
        description="Bullet solver iterations per step (with the Dantzig solver: on the steps where it falls back to them).",
    )
    contact_threshold_mm: float | None = Field(
        None,
        gt=0,
        le=100,
        description="Bullet's contact breaking threshold (default 20 mm): pairs closer than this keep contact points for the solver. Lower it where a body sits among many near-touching pieces (a tight box_ring), each of which otherwise costs solver work.",
    )
    contact_erp: float | None = Field(
        None,
        gt=0,
        le=1,
        description="Share of a contact's penetration Bullet corrects per step (its contactERP; Bullet's default where unset). Raise it where a tight fit must not be entered by sinking into the walls.",
    )
    solver: Literal["sequential_impulse", "dantzig"] = added_later(
        "sequential_impulse",
        description="Bullet's constraint solver: its sequential-impulse iterations (`solver_iterations` of them per step) or the Dantzig pivoting solver of its MLCP solver, which solves each step's normal contact, lateral friction and joint rows at once (friction as a box, each of two directions within mu times the normal force; torsional and rolling friction not at all), falling back to the iterations on a step where it fails (a singular matrix: see global_cfm). Where a stiff grasp needs many iterations to converge, Dantzig reaches the solved step at a fraction of the cost.",
    )
    global_cfm: float | None = added_later(
        None,
        ge=0,
        le=1e-3,
        description="Bullet's global constraint force mixing (its globalCFM; 0 where unset): a regularisation added to every row's diagonal. A tiny one (1e-8) keeps the Dantzig solver's matrix from being singular where contacts are redundant (several points of one face), so that it does not fall back to sequential impulse on those steps.",
    )
    cone_friction: bool = Field(
        True,
        description="Bullet's implicit friction cone (true) or its pyramid approximation (false: two orthogonal friction directions per contact, as MuJoCo's default pyramidal cone; about 30 % less solver work where many contacts are active).",
    )
    max_speed_m_s: float = Field(
        2.0,
        gt=0,
        description="An object faster than this marks the episode invalid (exploding state).",
    )


class UncertaintyConfig(Strict):
    """Initial object error relative to the hole, each ~ U[-range, range] (compliant-hand paper IV-A)."""

    x_range_mm: float = Field(15.0, ge=0, le=100, description="Half-width of the x error.")
    y_range_mm: float = Field(15.0, ge=0, le=100, description="Half-width of the y error.")
    yaw_deg: float = Field(12.0, ge=0, le=90, description="Half-width of the yaw error.")
    roll_pitch_deg: float = Field(
        0.0, ge=0, le=30, description="Half-width of the in-grasp roll and pitch tilt."
    )


class EpisodeConfig(Strict):
    max_glances: int = Field(
        15, ge=1, le=200, description="An episode fails after this many glances."
    )
    max_drift_mm: float = Field(
        25.0, gt=0, description="An episode fails when the planar error exceeds this."
    )
    max_drift_deg: float = Field(
        25.0, gt=0, description="An episode fails when the yaw error exceeds this."
    )
    hover_height_mm: float = Field(
        5.0,
        gt=0,
        le=100,
        description="Object bottom above the board between glances; glances start here.",
    )
    insertion_depth_mm: float = Field(
        5.0,
        gt=0,
        description="Success: object bottom this far below the board surface, inside the hole outline.",
    )
    insertion_reward: float = added_later(
        50.0,
        gt=0,
        description="Eq. (3)'s lambda (compliant-hand paper): the reward on insertion in the glance environment and for its RL agents.",
    )


class CollectConfig(Strict):
    episodes_per_object: int = Field(
        10, ge=1, le=100000, description="Episodes recorded per object for training data."
    )
    policy: Component = Field(
        default_factory=lambda: Component(name="random"),
        description="Controller that drives data collection.",
    )
    objects: list[str] | None = Field(
        None,
        min_length=1,
        description="Objects collected on, a subset of scene.objects (default: all of them; the others are only evaluated).",
    )
    test_episodes_per_object: int = Field(
        0,
        ge=0,
        le=100000,
        description="Held-out episodes per object after the training ones (seeded by their own trial numbers; their rows say split: test): models report their test figures on them.",
    )
    test_objects: list[str] = Field(
        default_factory=list,
        description="Collected objects that get only the held-out episodes (novel objects, for test figures).",
    )
    test_object_episodes: int | None = added_later(
        None,
        ge=1,
        le=100000,
        description="Held-out episodes per object of test_objects (default: test_episodes_per_object), seeded by the same trial numbers as the first of those.",
    )
    from_recipe: Path | None = added_later(
        None,
        description="A recipe (path relative to this one's folder) whose collected data this recipe trains on, for tables that share one collection: its collect stage's output under the same --out is linked in where it finished with its current settings, and it runs first otherwise. The data's world (scene, physics and the sections the episodes read, all but the seed) must be this recipe's; its collect settings become this recipe's, which sets no others.",
    )
    from_variant: str | None = added_later(
        None,
        description="The variant of collect.from_recipe whose data is used (required where that recipe has variants).",
    )

    @model_validator(mode="after")
    def _own_or_borrowed(self) -> CollectConfig:
        own = self.model_fields_set - {"from_recipe", "from_variant"}
        if self.from_recipe is not None and own:
            raise ValueError(
                f"give collect.from_recipe or collect settings, not both ({', '.join(sorted(own))})"
            )
        if self.from_variant is not None and self.from_recipe is None:
            raise ValueError("collect.from_variant names a variant of collect.from_recipe; give it")
        return self


class TrainConfig(Strict):
    models: list[Component] = Field(
        default_factory=list, description="Models fitted on the collected glances."
    )
    from_recipe: Path | None = added_later(
        None,
        description="A recipe (path relative to this one's folder) whose collect and train stages give this recipe's models, for tables that evaluate models trained elsewhere: its run folder under the same --out is used where it finished with its current settings, and its stages run first otherwise. This recipe then has no collect or train settings of its own.",
    )

    seed: int = added_later(
        0,
        ge=0,
        description="Added to the seed of every model that has one (its params.seed): the same models trained again from other draws (initialisation, split, batch order, exploration), on the same data; what train.replicates sets per replicate.",
    )
    replicates: int = added_later(
        1,
        ge=1,
        le=100,
        description="Train and evaluate the models this many times, with train.seed s, s + 1, ... (s: the recipe's train.seed): variants named seed_0, seed_1, ... that share the collected data and the evaluation's starts; the report gives each row's mean over the replicates, their spread and the interval pooled over all their episodes, and checks the claims on the means (a recipe with variants has none).",
    )

    @model_validator(mode="after")
    def _models_or_recipe(self) -> TrainConfig:
        if self.from_recipe is not None and self.models:
            raise ValueError("give train.models or train.from_recipe, not both")
        if self.from_recipe is not None and self.replicates > 1:
            raise ValueError(
                "train.replicates: the models come from train.from_recipe; replicate them there"
            )
        return self


class EvalConfig(Strict):
    episodes_per_object: int = Field(
        10, ge=1, le=100000, description="Test episodes per object and controller."
    )
    objects: list[str] | None = Field(
        None,
        min_length=1,
        description="Objects evaluated, a subset of scene.objects (default: all of them; the others are only collected).",
    )
    baselines: list[Component] = Field(
        default_factory=list, description="Controllers evaluated beside the recipe's controller."
    )


class ReportConfig(Strict):
    reference: str = Field(
        "none",
        description="Paper table printed beside the simulated one, and its claims: a name of the paper-table registry (`insertctl parts`), or none.",
    )
    figures: bool = Field(True, description="Write PNG figures.")


class Recipe(Strict):
    name: str = Field(pattern=LABEL, description="Run name; results go to <out>/<name>/.")
    description: str = Field("", description="What the recipe reproduces.")
    seed: int = Field(0, ge=0, description="Root seed of every random draw.")
    kind: Component = Field(
        default_factory=lambda: Component(name="glance_loop"),
        description="Episode kind: what one episode is (a glance loop, continuous control, ...), its data columns and its report.",
    )
    scene: SceneConfig = Field(description="Robot, hand, F/T sensor, objects and hole board.")
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig, description="Bullet settings.")
    uncertainty: UncertaintyConfig = Field(
        default_factory=UncertaintyConfig, description="Initial pose error of the object."
    )
    episode: EpisodeConfig = Field(
        default_factory=EpisodeConfig, description="Episode limits and the success condition."
    )
    glance: Component = Field(
        default_factory=lambda: Component(name="vertical_press"), description="Glance primitive."
    )
    controller: Component = Field(description="Controller under study.")
    collect: CollectConfig = Field(
        default_factory=CollectConfig, description="Training-data stage."
    )
    train: TrainConfig = Field(default_factory=TrainConfig, description="Model-fitting stage.")
    eval: EvalConfig = Field(default_factory=EvalConfig, description="Test-episode stage.")
    report: ReportConfig = Field(
        default_factory=ReportConfig, description="Tables and figures stage."
    )
    variants: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="Named settings of one table, each a set of overrides written like --set (dotted.key: value). Each variant runs every stage under <out>/<name>/<variant>/, reusing an earlier variant's collected data and models where the settings they depend on are the same; report joins them.",
    )

    @model_validator(mode="after")
    def _replicates_or_variants(self) -> Recipe:
        if self.train.replicates > 1 and self.variants not in ({}, self.replicate_variants()):
            raise ValueError(
                "train.replicates: a recipe with variants has no replicates (give one or the other)"
            )
        return self

    def replicate_variants(self) -> dict[str, dict[str, Any]]:
        """train.replicates as variants: seed_<k> sets train.seed to the recipe's + k (and is
        one replicate)."""
        n, seed = self.train.replicates, self.train.seed
        return (
            {f"seed_{k}": {"train.seed": seed + k, "train.replicates": 1} for k in range(n)}
            if n > 1
            else {}
        )

    @model_validator(mode="after")
    def _sensor_slower_than_physics(self) -> Recipe:
        if self.scene.ft_sensor.rate_hz * self.physics.timestep_s > 1.0:
            raise ValueError(
                "scene.ft_sensor.rate_hz: exceeds the physics rate (1 / physics.timestep_s)"
            )
        return self

    def controllers(self) -> list[Component]:
        """The recipe's controller first, then the baselines (eval order)."""
        return [self.controller, *self.eval.baselines]

    def eval_objects(self) -> list[str]:
        return list(self.eval.objects or self.scene.objects)

    def collect_objects(self) -> list[str]:
        return list(self.collect.objects or self.scene.objects)
