"""Console scripts: pursuit-solve, pursuit-robot-sim, pursuit-sweep, pursuit-compare (the only modules that print and exit)."""
