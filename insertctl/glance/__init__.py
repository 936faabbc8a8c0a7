"""Haptic glance primitives and their encoding."""
