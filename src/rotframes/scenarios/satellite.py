"""Scenario family 'satellite' (being written)."""
