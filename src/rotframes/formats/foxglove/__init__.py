"""Foxglove: MCAP channels of Foxglove's protobuf (and JSON) schemas.

An encoding plugged into the MCAP container (:data:`.reader.FOXGLOVE`), not a format of its
own: it declares no ``FORMATS``.
"""
