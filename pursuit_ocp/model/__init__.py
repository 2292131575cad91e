"""The problem definition (PursuitProblem, ProblemData) and what solvers hand back
(Trajectory, SolverStats, PlanResult)."""
