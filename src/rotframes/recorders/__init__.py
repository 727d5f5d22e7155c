"""Recorders: a Run to a Rerun recording (.rrd) or an MCAP log (.mcap)."""
