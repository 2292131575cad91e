"""Evaluation: the metrics of a trajectory against the ground truth, and the result JSON."""
