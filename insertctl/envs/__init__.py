"""Gymnasium environments. Importing this package registers them:

import gymnasium
env = gymnasium.make("insertctl.envs:insertctl/GlanceInsertion-v0", object_name="cuboid")
"""

from __future__ import annotations

import gymnasium

from insertctl.envs.glance_insertion import GlanceInsertionEnv

ENV_ID = "insertctl/GlanceInsertion-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="insertctl.envs.glance_insertion:GlanceInsertionEnv")

__all__ = ["ENV_ID", "GlanceInsertionEnv"]
