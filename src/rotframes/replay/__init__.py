"""Replay: read .rrd / .mcap back into a Run, inspect, check, compare, plot."""
