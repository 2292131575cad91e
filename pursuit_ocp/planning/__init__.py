"""Planning: initial guesses, the multi-start search, plan/certify, and the baseline planners."""
