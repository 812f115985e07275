"""The MAVLink tools: telemetry, params, arm/disarm, plot."""
