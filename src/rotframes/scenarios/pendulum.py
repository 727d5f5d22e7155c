"""Scenario family 'pendulum' (being written)."""
