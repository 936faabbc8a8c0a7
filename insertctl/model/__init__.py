"""Models fitted by the train stage."""
