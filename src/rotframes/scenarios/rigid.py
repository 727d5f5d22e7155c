"""Scenario family 'rigid' (being written)."""
