"""Rerun recordings (.rrd): the layout, the reader and the writer."""
