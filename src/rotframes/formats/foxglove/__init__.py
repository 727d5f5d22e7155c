"""Foxglove: MCAP channels of Foxglove's protobuf schemas."""
