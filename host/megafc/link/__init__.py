"""MAVLink links to the vehicle: serial, TCP, UDP; .tlog files; serial-line pacing."""
