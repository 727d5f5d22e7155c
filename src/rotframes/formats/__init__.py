"""File formats: one home per format, its layout, reader and writer where it has them.

``rrd/`` and ``mcap/`` are rotframes' own logs (layout, reader, writer); ``ros/`` (ROS 1 and
ROS 2 bags, ROS 2 MCAP channels, CDR), ``foxglove/`` (Foxglove MCAP channels), ``tum`` and
``euroc`` are the robot logs read into the foreign stream model (:mod:`.streams`).  Formats
sit above :mod:`rotframes.run` and below the scenarios, recorders and replay: they import no
checks, no scenarios, no recorders and no replay (docs/architecture.md).
"""
