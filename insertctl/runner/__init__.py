"""Execution backends: where episodes run. Local processes now; a distributed backend
(e.g. Ray) plugs in behind the same `Backend` interface."""
