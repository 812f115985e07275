"""megafc host toolchain: software-in-the-loop, HIL driver and MAVLink tools."""

__version__ = "0.1.0"
