"""The plant and its simulation: the MTV3 drive level, the vision system, the loop.

The 512 Hz PI wheel loops on a DC-motor model behind a radio link with delay and frame
loss, exact arc integration of the kinematics, the 45 Hz vision pose with noise, latency
and drops, the offline multi-rate simulator that closes the loop around
a ``control.controller_types.Controller`` (the VFO law or a baseline). Imports only
``control`` and ``config``.
"""
