"""setuptools hook for the cffi extension: `pip install -e host` compiles the native firmware."""

from setuptools import setup

setup(cffi_modules=["megafc/sil/build.py:ffibuilder"])
