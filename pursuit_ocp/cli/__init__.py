"""Console scripts: pursuit-solve, pursuit-robot-sim, pursuit-sweep, pursuit-compare.

The only modules that print and exit (contract section 3).
"""
