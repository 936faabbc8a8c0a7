"""Paper values printed beside simulated ones. Never used to fit or tune anything.

Each paper table is a registered part (`insertctl.parts.PAPER_TABLES`) whose entry names its
title, its values here and its report; `REFERENCES` reads them from that one list.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

from insertctl.parts import PAPER_TABLES
from insertctl.registry import load_target
from insertctl.report.claims import AtLeast, Beats, Best


class _References(Mapping):
    """reference -> (title, the paper's values), for every registered paper table."""

    def __getitem__(self, name: str) -> tuple[str, dict]:
        if name not in PAPER_TABLES:
            raise KeyError(name)
        entry = PAPER_TABLES.get(name)
        return entry.summary, load_target(entry.meta["values"])

    def __iter__(self) -> Iterator[str]:
        return iter(PAPER_TABLES.names())

    def __len__(self) -> int:
        return len(PAPER_TABLES.names())


REFERENCES = _References()
# the compliant-hand paper's policy tables (Sec. IV-C): one row per controller and object, the
# claims checked on the rows pooled over the objects
POLICY_TABLES = tuple(n for n in PAPER_TABLES.names() if PAPER_TABLES.get(n).meta.get("policy"))

# compliant-hand paper, Table III (insertion over 30 real episodes per training object)
COMPLIANT_HAND_TABLE_III = {
    # object name -> controller -> (success %, mean glances)
    # (the RL rows: rl, resrl, resrl_cl = ResRL + CL)
    "cylinder": {"random": (16, 7.1), "dfc": (83, 4.7), "sl": (93, 4.5),
                 "rl": (80, 3.9), "resrl": (90, 4.3), "resrl_cl": (97, 3.4)},
    "hex_prism": {"random": (20, 5.3), "dfc": (73, 5.0), "sl": (63, 7.4),
                  "rl": (73, 4.9), "resrl": (93, 4.5), "resrl_cl": (93, 3.1)},
    "elliptical_cylinder": {"random": (13, 7.9), "dfc": (47, 4.5), "sl": (73, 3.8),
                            "rl": (73, 4.8), "resrl": (83, 3.7), "resrl_cl": (90, 2.9)},
    "square_prism": {"random": (10, 5.7), "dfc": (53, 6.3), "sl": (70, 6.9),
                     "rl": (53, 6.5), "resrl": (67, 4.6), "resrl_cl": (93, 3.3)},
    "cuboid": {"random": (3, 6.4), "dfc": (50, 5.2), "sl": (47, 7.1),
               "rl": (50, 5.8), "resrl": (63, 4.8), "resrl_cl": (90, 3.5)},
}  # fmt: skip

# compliant-hand paper, Table II (SL policies, 30 real episodes per object and primitive):
# primitive -> localisation error over the 600 test glances, mean and std (mm, deg), and per
# object (success %, mean glances)
_CH_OBJECTS = ("cylinder", "hex_prism", "elliptical_cylinder", "square_prism", "cuboid")
COMPLIANT_HAND_TABLE_II = {
    "vertical_press": {"pos_mm": (4.0, 0.6), "orn_deg": (3.8, 0.9),
                       "objects": dict(zip(_CH_OBJECTS, ((87, 4.1), (70, 4.0), (33, 2.8), (23, 2.2), (16, 2.6)), strict=True))},
    "arm_tilts": {"pos_mm": (3.1, 0.5), "orn_deg": (3.2, 0.6),
                  "objects": dict(zip(_CH_OBJECTS, ((80, 3.5), (87, 4.7), (90, 3.8), (77, 5.7), (63, 4.8)), strict=True))},
    "finger_perturbations": {"pos_mm": (2.7, 0.5), "orn_deg": (3.3, 0.5),
                             "objects": dict(zip(_CH_OBJECTS, ((93, 4.4), (93, 5.3), (93, 4.9), (83, 4.3), (67, 5.3)), strict=True))},
}  # fmt: skip
# compliant-hand paper, Table IV (ResRL + CL and SL on the five novel objects, 30 real episodes
# each, at their own clearances: gum box 1.0, wire roll 0.25, hollow box 1.5, star prism 2.5,
# flower prism 0.5 mm): object -> controller -> (success %, mean glances); and the mean
# insertion time per method (s, over the objects)
COMPLIANT_HAND_TABLE_IV = {
    "gum_box": {"resrl_cl": (93, 2.0), "sl": (77, 3.0)},
    "wire_roll": {"resrl_cl": (77, 3.3), "sl": (70, 4.5)},
    "hollow_box": {"resrl_cl": (83, 3.3), "sl": (77, 4.2)},
    "star_prism": {"resrl_cl": (87, 5.2), "sl": (50, 6.1)},
    "flower_prism": {"resrl_cl": (80, 6.0), "sl": (67, 5.9)},
}  # fmt: skip
COMPLIANT_HAND_TABLE_IV_TIME_S = {"resrl_cl": 40.6, "sl": 47.6}
# compliant-hand paper, Table V (the training objects with an induced in-grasp tilt,
# roll and pitch ~ U(-10, 10) deg, no further training): object -> controller -> (success %,
# mean glances)
COMPLIANT_HAND_TABLE_V = {
    "cylinder": {"resrl_cl": (93, 3.1), "sl": (87, 5.1)},
    "hex_prism": {"resrl_cl": (90, 4.0), "sl": (80, 5.9)},
    "elliptical_cylinder": {"resrl_cl": (90, 3.2), "sl": (73, 4.4)},
    "square_prism": {"resrl_cl": (77, 4.1), "sl": (53, 6.6)},
    "cuboid": {"resrl_cl": (83, 4.0), "sl": (70, 6.0)},
}  # fmt: skip
# the insertion classifier's accuracy (Sec. IV-B), on training and on novel test objects
COMPLIANT_HAND_CLASSIFIER = {"train_objects": 97, "test_objects": 96}

# collaborative paper, Table I (50 real trials per scheme, steel pair) and Table II (20 trials
# of scheme D on the wooden peg / rubber hole): label -> values; model_k: the K that BIC chose
# for the steel pair's GMM (Sec. V-B; not given for the wooden pair's)
COLLABORATIVE_TABLE_I = {
    # success %, avg completion time s, force norm N mean (std), torque norm N·m mean (std)
    "A": {"success_%": 8, "time_s": 17.3, "force_n": (1.4, 0.7), "torque_nm": (0.19, 0.15)},
    "B": {
        "model_k": 6,
        "success_%": 12,
        "time_s": 16.1,
        "force_n": (2.9, 1.4),
        "torque_nm": (0.35, 0.24),
    },
    "C": {
        "model_k": 6,
        "success_%": 22,
        "time_s": 15.5,
        "force_n": (2.7, 1.5),
        "torque_nm": (0.35, 0.21),
    },
    "D": {
        "model_k": 6,
        "success_%": 85,
        "time_s": 8.8,
        "force_n": (4.4, 2.6),
        "torque_nm": (0.55, 0.36),
    },
    "E": {
        "model_k": 6,
        "success_%": 36,
        "time_s": 14.8,
        "force_n": (4.2, 1.9),
        "torque_nm": (0.50, 0.23),
    },
}
COLLABORATIVE_TABLE_II = {
    # completion time mean (std) here
    "D1": {
        "model_k": 6,
        "success_%": 56,
        "time_s": 8.68,
        "force_n": (4.79, 3.03),
        "torque_nm": (0.46, 0.28),
    },
    "D2": {"success_%": 89, "time_s": 6.42, "force_n": (5.21, 4.56), "torque_nm": (0.59, 0.31)},
}


# tactile paper, Table I (1,000 real test image pairs per peg): peg -> coordinate -> mean
# absolute error (mm for dx, dz; deg for dθ) per estimator
TACTILE_TABLE_I = {
    "M": {"dx": {"regression": 0.01, "contrastive": 0.46},
          "dz": {"regression": 0.01, "contrastive": 0.27},
          "dθ": {"regression": 0.05, "contrastive": 1.38}},
    "S": {"dx": {"regression": 0.32, "contrastive": 3.21},
          "dz": {"regression": 0.15, "contrastive": 2.65},
          "dθ": {"regression": 0.73, "contrastive": 12.00}},
    "L": {"dx": {"regression": 0.10, "contrastive": 0.73},
          "dz": {"regression": 0.03, "contrastive": 2.24},
          "dθ": {"regression": 0.40, "contrastive": 2.87}},
}  # fmt: skip

# tactile paper, Table II: task completions out of 10 real trials, peg -> clearance (mm) ->
# "<setting> <method>"
_T2_COLUMNS = ("vertical vis", "vertical vis_tac", "tilted vis", "tilted vis_tac", "tilted regrasp")
_T2_ROWS = {
    "S": {0.5: (0, 10, 0, 8, 10), 1.0: (2, 10, 0, 9, 10), 2.0: (4, 10, 0, 10, 10)},
    "M": {0.5: (0, 10, 0, 9, 10), 1.0: (3, 10, 0, 10, 10), 2.0: (5, 10, 0, 10, 10)},
    "L": {0.5: (0, 9, 0, 7, 10), 1.0: (2, 10, 0, 8, 10), 2.0: (3, 10, 0, 10, 10)},
}
TACTILE_TABLE_II = {
    peg: {cl: dict(zip(_T2_COLUMNS, ks, strict=True)) for cl, ks in rows.items()}
    for peg, rows in _T2_ROWS.items()
}


_PRIMITIVES = ("vertical_press", "arm_tilts", "finger_perturbations")


def _claims():
    return {
        # Table II and the classifier (Sec. IV-B); rows are primitives, success pooled over
        # the training objects
        "compliant_hand_table_ii": [
            Best("pos_err_mm", "finger_perturbations", higher=False, among=_PRIMITIVES),
            Best("success_%", "finger_perturbations", among=_PRIMITIVES),
            AtLeast("accuracy_%", "train_objects", 95.0),
            AtLeast("accuracy_%", "test_objects", 95.0),
        ],
        # Table III, success pooled over the training objects
        "compliant_hand_table_iii": [
            Beats("success_%", "sl", "dfc"),
            Beats("success_%", "dfc", "random"),
            # the RL rows (where the recipe trains them)
            Best("success_%", "resrl_cl"),
            Best("glances", "resrl_cl", higher=False),
            Beats("success_%", "resrl", "rl"),
            Best("success_%", "random", higher=False),
        ],
        # Table IV (novel objects) and V (induced tilt), pooled over their objects
        "compliant_hand_table_iv": [
            Beats("success_%", "resrl_cl", "sl"),
            Beats("insertion_time_s", "resrl_cl", "sl", higher=False),
        ],
        "compliant_hand_table_v": [Beats("success_%", "resrl_cl", "sl")],
        "collaborative_table_i": [
            Best("success_%", "D", higher=True),
            Best("time_s", "D", higher=False),
            Beats("success_%", "C", "B"),
            Beats("success_%", "B", "A"),
            Beats("success_%", "D", "E"),
        ],
        "collaborative_table_ii": [Beats("success_%", "D2", "D1")],
        # regression beats contrastive on every peg and coordinate (lower error)
        "tactile_table_i": [
            Beats(f"{peg} {coord}", "regression", "contrastive", higher=False)
            for peg in ("S", "M", "L")
            for coord in ("dx", "dz", "dθ")
        ],
        # Vis + Tac beats Vis in every cell; Regrasp is at least Vis + Tac under Tilted; the
        # large peg is the hardest under Tilted (Vis + Tac, over the clearances)
        "tactile_table_ii": [
            Beats(f"{setting} {peg} {cl:g}", "vis_tac", "vis")
            for setting in ("vertical", "tilted")
            for peg in ("S", "M", "L")
            for cl in (0.5, 1.0, 2.0)
        ]
        + [
            Beats(f"tilted {peg} {cl:g}", "regrasp", "vis_tac", or_equal=True)
            for peg in ("S", "M", "L")
            for cl in (0.5, 1.0, 2.0)
        ]
        + [Best("tilted vis_tac", "L", higher=False, among=("S", "M", "L"))],
    }


def claims(reference: str) -> list:
    """The paper's claims that a table of `reference` can check."""
    return _claims().get(reference, [])
