"""Gymnasium environments. Importing this package registers them:

import gymnasium
env = gymnasium.make("insertctl.envs:insertctl/GlanceInsertion-v0", object_name="cuboid")
env = gymnasium.make("insertctl.envs:insertctl/ImpedanceInsertion-v0")
env = gymnasium.make("insertctl.envs:insertctl/TactileInsertion-v0")
"""

from __future__ import annotations

import gymnasium

from insertctl.envs.glance_insertion import GlanceInsertionEnv
from insertctl.envs.impedance_insertion import ImpedanceInsertionEnv
from insertctl.envs.tactile_insertion import TactileInsertionEnv

ENV_ID = "insertctl/GlanceInsertion-v0"
IMPEDANCE_ID = "insertctl/ImpedanceInsertion-v0"
TACTILE_ID = "insertctl/TactileInsertion-v0"

for _id, _entry in (
    (ENV_ID, "insertctl.envs.glance_insertion:GlanceInsertionEnv"),
    (IMPEDANCE_ID, "insertctl.envs.impedance_insertion:ImpedanceInsertionEnv"),
    (TACTILE_ID, "insertctl.envs.tactile_insertion:TactileInsertionEnv"),
):
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, entry_point=_entry)

__all__ = [
    "ENV_ID",
    "IMPEDANCE_ID",
    "TACTILE_ID",
    "GlanceInsertionEnv",
    "ImpedanceInsertionEnv",
    "TactileInsertionEnv",
]
