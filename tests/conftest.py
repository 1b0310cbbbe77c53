"""Settings for the whole test session."""

import os

# the compile notice (rotorlab._jit.compile_notice) goes to stderr, which tests assert to be
# empty or one line whether or not the kernel cache is warm; tests/test_jit.py tests it
os.environ.setdefault("ROTORLAB_QUIET", "1")
