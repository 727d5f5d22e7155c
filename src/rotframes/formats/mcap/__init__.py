"""MCAP: the rotframes layout, its reader and writer, and the record walks of any MCAP."""
