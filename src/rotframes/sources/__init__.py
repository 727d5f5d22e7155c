"""Sources of motion besides the scenarios: simulators whose state is recorded as rotframes logs.

:mod:`rotframes.sources.mujoco` steps a MuJoCo model (the ``mujoco`` extra) and streams a
body's frame and a point's motion through :class:`rotframes.recorders.stream.Recorder`.
"""
