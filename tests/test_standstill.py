"""The standstill active set: node merging against dense algebra, the release test
against finite differences of the cost."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from pursuit_ocp import problem_from_scenario
from pursuit_ocp.planning.budget import Budget
from pursuit_ocp.solvers.active_set import HELD
from pursuit_ocp.solvers.backends import get_transcription
from pursuit_ocp.testing import random_scenario
from pursuit_ocp.scenario.motion import Linear, Static
from pursuit_ocp.planning.multistart import plan_direct
from pursuit_ocp.model.problem import ProblemData
from pursuit_ocp.solvers.standstill import Grouping, headings, releases, split


def dense_band(H: np.ndarray) -> np.ndarray:
    n = H.shape[0]
    band = np.zeros((4, n))
    for j in range(n):
        for i in range(j, min(n, j + 4)):
            band[i - j, j] = H[i, j]
    return band


@settings(max_examples=300, deadline=None)
@given(standing=st.lists(st.booleans(), min_size=2, max_size=14), seed=st.integers(0, 2**31))
def test_grouping_is_the_dense_reduction(standing, seed):
    """E^T H E, E^T v and E z of the explicit merge matrix E, for block-tridiagonal H."""
    rng = np.random.default_rng(seed)
    N = len(standing)
    n = 2 * (N - 1)
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            if abs(i // 2 - j // 2) <= 1:  # 2x2 blocks on and next to the diagonal
                H[i, j] = H[j, i] = rng.normal()
    G = Grouping(standing)
    E = np.zeros((n, 2 * G.n_groups))
    # Independent construction of E: walk the nodes, tie runs to the ends, group the rest.
    node_run = np.cumsum([0] + [0 if s else 1 for s in standing])  # nodes 0..N
    free_runs = sorted({r for r in node_run[1:-1] if r not in (node_run[0], node_run[-1])})
    for i, r in enumerate(node_run[1:-1]):
        if r in free_runs:
            g = free_runs.index(r)
            E[2 * i : 2 * i + 2, 2 * g : 2 * g + 2] = np.eye(2)
    assert G.n_groups == len(free_runs)
    reduced = G.reduce_band(dense_band(H))
    R = E.T @ H @ E
    np.testing.assert_allclose(reduced, dense_band(R), atol=1e-12)
    v, z = rng.normal(size=n), rng.normal(size=2 * G.n_groups)
    np.testing.assert_allclose(G.reduce(v), E.T @ v, atol=1e-12)
    np.testing.assert_allclose(G.expand(z), E @ z, atol=1e-12)


def waiting_case() -> ProblemData:
    return ProblemData(
        start=np.array([0.0, 0.0]),
        t0=0.0,
        t_final=6.0,
        target=Static(start=(4.0, 0.0)).position,
        obstacles=(Linear(start=(2.0, -2.5), velocity=(0.0, 1.0)).position,),
        margins=np.array([0.5]),
        w_b=np.array([2.0]),
        w_d=0.5,
        w_v=1.0,
        v_max=1.5,
    )


def test_release_threshold_is_the_one_sided_derivative_of_the_cost():
    """Splitting a standing interval by δ changes J by G.δ + w_v |δ| / v_max to first
    order (finite differences of the solver's own cost); at the optimum no split pays."""
    data = waiting_case()
    plan = plan_direct(data, nodes=50)
    raw = plan.raw
    standing = raw.V == 0.0
    assert raw.solver == "newton" and standing.sum() >= 5
    solver, _ = get_transcription(1, 50, solver="newton")
    grad = solver.gradient(data, raw.X, standing)
    threshold = data.w_v / data.v_max
    assert releases(grad, standing, threshold) == []  # KKT: nothing would rather move
    # Split the first run at its first interval k: nodes k+1..last+1 move by δ.
    k = int(np.flatnonzero(standing)[0])
    last = k
    while last + 1 < standing.size and standing[last + 1]:
        last += 1
    assert last < standing.size - 1  # a wait, not the arrival
    moving = standing.copy()
    moving[k] = False
    g = np.vstack([np.zeros(2), grad.reshape(-1, 2), np.zeros(2)])  # nodes 0..N
    G = g[k + 1 : last + 2].sum(axis=0)
    delta = 1e-7
    for angle in np.linspace(0, 2 * np.pi, 7)[:-1]:
        u = np.array([np.cos(angle), np.sin(angle)])
        Y = raw.X.copy()
        Y[:, k + 1 : last + 2] += delta * u[:, None]
        slope = (solver.objective(data, Y, moving)[0] - raw.cost) / delta
        assert slope == pytest.approx(float(G @ u) + threshold, rel=1e-4, abs=1e-5)
        assert slope > 0  # every split costs more


def test_standing_intervals_face_the_next_motion():
    dX = np.array([[1.0, 0.0, 0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 0.0, 0.0]])
    standing = np.array([False, True, True, True, False])
    theta = headings(dX, standing)
    np.testing.assert_allclose(theta[1:4], theta[4])
    assert abs(theta[4] - np.pi) < 1e-12 or abs(theta[4] + np.pi) < 1e-12


@pytest.mark.parametrize("tied_to_end", [False, True])
def test_several_releases_of_one_run_open_each_interval_by_its_own_step(tied_to_end):
    """Releases k1 < k2 < k3 of one run, applied in turn with the round's standing set:
    each released interval's length is its own δ, the others stay shut."""
    N = 10
    standing = np.zeros(N, dtype=bool)
    first, last = (5, N - 1) if tied_to_end else (3, 7)
    standing[first : last + 1] = True
    X = np.vstack([np.linspace(0, 9, N + 1), np.zeros(N + 1)])
    X[:, first : last + 2] = X[:, [first]] if not tied_to_end else X[:, [N]]
    before = standing.copy()
    released = {
        first + 1: np.array([0.05, 0.0]),
        first + 2: np.array([0.0, 0.05]),
        last: np.array([0.03, 0.04]),
    }
    for k, delta in released.items():
        X = split(X, before, k, delta)
    steps = np.diff(X, axis=1)
    for k in range(first, last + 1):
        expected = released.get(k, np.zeros(2))
        np.testing.assert_allclose(steps[:, k], expected, atol=1e-15)
    assert np.allclose(X[:, 0], 0.0) and np.allclose(X[:, -1], [9.0, 0.0])  # ends fixed


@pytest.mark.parametrize("seed", [23, 89])
def test_a_cycling_standing_set_ends_at_the_optimum_ipopt_finds(seed):
    """Random scenarios 23 and 89: a refined start's standing set cycles (a crawl made
    to stand, released, driven back to a standstill), which used to run the solve to
    "active set did not settle" and an IPOPT failover. Now the cycle's best minimum is
    a success (HELD): under a budget the plan is that Newton solve itself, and its cost
    is IPOPT's optimum (the IPOPT-only search of the same scenario) to 1e-6."""
    data = problem_from_scenario(random_scenario(np.random.default_rng(seed)))
    ref = plan_direct(data, nodes=40, backend="ipopt", max_starts=12)
    fast = plan_direct(data, nodes=40, backend="newton", max_starts=12)
    held = plan_direct(data, nodes=40, backend="newton", max_starts=12, budget=Budget(10.0))
    assert ref.success and fast.success and held.success
    assert any(HELD in (s.status, s.failover.removeprefix("newton: ")) for s in fast.starts)
    assert held.raw.solver == "newton" and held.raw.status == HELD
    for plan in (fast, held):
        assert plan.cost == pytest.approx(ref.cost, rel=1e-6)
