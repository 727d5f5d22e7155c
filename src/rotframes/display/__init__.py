"""The display layer: what the viewers show of a Run (arrows, plots, story tabs, layouts).

Declared once here and used by the writers (the Rerun blueprint of the .rrd, the Foxglove
scene and layout of the .mcap) and the live viewers.
"""
