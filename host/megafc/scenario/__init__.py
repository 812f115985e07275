"""Scenarios: scripted pilots, the backend-agnostic runner, metrics, report and plot."""
