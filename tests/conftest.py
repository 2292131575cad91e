"""Test-session settings."""

import os

# The Newton path's functions run in CasADi's virtual machine throughout the suite
# (what a fresh machine does), so no background compiler competes with the tests and
# nothing is written to the user's cache; tests/test_newton.py turns compilation on
# for its own checks of it, with a temporary cache.
os.environ.setdefault("PURSUIT_OCP_JIT", "0")
