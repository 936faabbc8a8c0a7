"""Objects (pegs) and the geometry of their cross-sections."""
