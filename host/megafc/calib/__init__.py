"""Magnetometer calibration on the host: the fit (`fit`), sample files (`samples`)."""
