"""The thesis lab: outer-loop trajectory controllers flown over MAVLink against the firmware.

A lab controller sees position and velocity feedback (motion capture, plant truth) and answers
with the attitude and thrust setpoint of a MAVLink SET_ATTITUDE_TARGET; the firmware's own
attitude loop, in SIL, does the rest. `megafc lab` runs one controller on one trajectory, or
compares them all (`--compare`).
"""
