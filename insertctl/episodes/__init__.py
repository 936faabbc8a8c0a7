"""Episodes: glance → action, repeated until inserted, out of glances, or drifted."""
