"""Software-in-the-loop: the native firmware build (cffi) and the lockstep session."""
