/* empty: cffi knows the standard types; see build.py */
