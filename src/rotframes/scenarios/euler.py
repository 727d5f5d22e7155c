"""Scenario family 'euler' (being written)."""
