"""Scenario family 'earth' (being written)."""
