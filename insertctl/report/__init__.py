"""Tables and figures from evaluation episodes, beside the papers' own numbers."""
