"""Training that plays episodes: the loops that learn from an environment (TD3 on the glance
environment) and their rollout workers. Above the runner, whose process helpers they use;
the networks and their maths stay in `insertctl.model`."""
