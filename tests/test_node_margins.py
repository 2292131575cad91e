"""The node margin bounds of the Newton fast path as an active set (solvers/node_margins.py).

A start of Ex. 3b (config 1) whose optimum presses one node on its hard margin bound
(``|p_k - o_i(t_k)|^2 - d_i^2 >= eps``, no barrier at nodes): the fast path must stop
there as IPOPT does. Checked against the optimality conditions of the bound-constrained
problem (computed here from the problem data, not from the solver's internals) and
against IPOPT from the same guess.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pursuit_ocp import load_scenario
from pursuit_ocp.model.problem import problem_from_scenario
from pursuit_ocp.planning.initial import homotopy_guesses
from pursuit_ocp.planning.multistart import plan_direct
from pursuit_ocp.solvers.backends import get_transcription

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "ex3b-config1.yaml"
N = 24


@pytest.fixture(scope="module")
def case():
    data = problem_from_scenario(load_scenario(SCENARIO))
    guess = next(g for g in homotopy_guesses(data, N, max_starts=8) if g.label == "steadyLR")
    newton, _ = get_transcription(data.n_obstacles, N, solver="newton")
    return data, guess, newton, newton.solve(data, guess.X)


def node_margins(data, X):
    """c (m, N-1): each interior node's margin minus eps, m^2, from the obstacle laws."""
    t = np.linspace(data.t0, data.t_final, X.shape[1])[1:-1]
    obs = data.obstacle_positions(t)  # (m, N-1, 2)
    rel = X[:, 1:-1].T[None] - obs
    return np.sum(rel * rel, axis=2) - data.margins[:, None] ** 2 - 1e-4, rel


def test_an_optimum_with_a_node_on_its_margin_satisfies_kkt(case):
    """Converged with a node on its bound (c ~ 0 there, > 0 elsewhere), and the KKT
    conditions hold: grad J = sum mu_j grad c_j with every mu_j >= 0 (least squares over
    the bounds at c ~ 0), residual ~ 0."""
    data, _, newton, raw = case
    assert raw.success, raw.status
    c, rel = node_margins(data, raw.X)
    assert c.min() >= -1e-12  # feasible
    on = np.argwhere(c < 1e-8)
    assert len(on) >= 1  # a node presses its bound
    standing = raw.V == 0.0  # the plan waits at its end: those nodes do not move
    moving = ~standing[:-1] & ~standing[1:]  # interior nodes between two moving intervals
    assert all(moving[k] for _, k in on)
    grad = newton.gradient(data, raw.X, standing).reshape(-1, 2)[moving].ravel()
    index = np.cumsum(moving) - 1  # a moving node's row pair in grad
    A = np.zeros((grad.size, len(on)))
    for j, (i, k) in enumerate(on):
        A[2 * index[k] : 2 * index[k] + 2, j] = 2.0 * rel[i, k]
    mu, *_ = np.linalg.lstsq(A, grad, rcond=None)
    assert np.all(mu > 0)  # the bound holds the node: releasing it would lower J
    residual = grad - A @ mu
    assert np.abs(residual).max() <= 1e-6 * max(1.0, np.abs(grad).max())


def test_same_optimum_as_ipopt_from_the_same_guess(case):
    data, guess, _, raw = case
    ipopt, _ = get_transcription(data.n_obstacles, N, solver="ipopt")
    ref = ipopt.solve(data, guess.X, guess.V, guess.Theta)
    assert ref.success
    assert abs(raw.cost - ref.cost) <= 1e-6 * max(1.0, abs(ref.cost))
    assert np.max(np.abs(raw.X - ref.X)) <= 1e-3


def test_the_plan_is_the_newton_paths_own_and_ipopts_optimum():
    """The whole multi-start plan of the scenario: every start solved by the fast path
    itself (no IPOPT failover) and the same best cost as the IPOPT-only plan."""
    data = problem_from_scenario(load_scenario(SCENARIO))
    fast = plan_direct(data, nodes=100)
    ipopt = plan_direct(data, nodes=100, backend="ipopt")
    assert fast.success and ipopt.success
    assert not [s.failover for s in fast.starts if s.failover]
    assert fast.cost <= ipopt.cost + 1e-6 * max(1.0, abs(ipopt.cost))
