"""Scenario family 'custom' (being written)."""
