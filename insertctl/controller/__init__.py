"""Controllers: map a glance to a planar action (dx, dy, dyaw)."""
