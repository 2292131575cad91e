"""The indirect (PMP) method: symbolic optimality system vs the paper, and agreement with
the direct transcription on Ex. 2a, random scenarios and a scenario where waiting is optimal."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from pursuit_ocp.planning.certify import cross_check
from pursuit_ocp.solvers.bvp import solve_indirect
from pursuit_ocp.solvers.seeds import seed_from_plan
from pursuit_ocp.solvers.pmp import BvpInstance, pmp_system
from pathlib import Path

from pursuit_ocp import load_scenario
from pursuit_ocp.planning.initial import guess_from_path
from pursuit_ocp.scenario.motion import Linear, Static
from pursuit_ocp.planning.multistart import plan_direct
from pursuit_ocp.model.problem import ProblemData, problem_from_scenario

from pursuit_ocp.testing import random_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

FINE_N = 240
RANDOM_SEEDS = (0, 1, 2, 3, 4)


# ----------------------------------------------------------------------------- problems


def ex2a() -> ProblemData:
    """Paper Ex. 2a, the shipped scenario."""
    return problem_from_scenario(load_scenario(SCENARIOS / "ex2a-transverse.yaml"))


def waiting_case() -> ProblemData:
    """Static target 4 m ahead, an obstacle crossing the route at x = 2 (t = 2.5 s),
    strong barrier: the optimal pursuer stops for part of the horizon."""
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
        names=("crosser",),
    )


def random_problem(seed: int) -> ProblemData:
    return problem_from_scenario(random_scenario(np.random.default_rng(seed)))


CASES = {
    "ex2a": ex2a,
    "waiting": waiting_case,
    **{f"random{s}": (lambda s=s: random_problem(s)) for s in RANDOM_SEEDS},
}


def fine_direct(data: ProblemData, nodes: int = FINE_N):
    """The multi-start direct plan at N = 50, refined at ``nodes`` from its best optimum.

    IPOPT is named explicitly: what is compared is the transcription, and the reference
    back end keeps this file independent of the faster ones' quirks (fatrop hung on the
    waiting case's coarse multi-start when this was written)."""
    coarse = plan_direct(data, nodes=50, backend="ipopt")
    assert coarse.success, coarse.message
    tc = coarse.trajectory.t
    tf = np.linspace(data.t0, data.t_final, nodes + 1)
    X = np.vstack([np.interp(tf, tc, coarse.trajectory.x), np.interp(tf, tc, coarse.trajectory.y)])
    fine = plan_direct(
        data,
        nodes=nodes,
        backend="ipopt",
        initial_guesses=(guess_from_path(X, tf[1] - tf[0], "refine"),),
    )
    assert fine.success, fine.message
    return fine


_SOLVED: dict = {}


def solved(name: str):
    """(data, fine direct plan, indirect plan seeded from it), computed once per case."""
    if name not in _SOLVED:
        data = CASES[name]()
        direct = fine_direct(data)
        _SOLVED[name] = (data, direct, solve_indirect(data, seed=direct))
    return _SOLVED[name]


def paper_speed(lam: np.ndarray, data: ProblemData) -> np.ndarray:
    """Eq. (8) projected on v >= 0, typed out: max(0, v_max - w_v / |lam|); lam (n, 2)."""
    return np.maximum(0.0, data.v_max - data.w_v / np.hypot(lam[:, 0], lam[:, 1]))


# ----------------------------------------------------------------------------- symbolic system


def _random_point(rng, m):
    p = rng.normal(0, 2, 2)
    d = rng.uniform(0.2, 0.6, m)
    phi = rng.uniform(-np.pi, np.pi, m)  # obstacles outside their margins
    P = p[:, None] + (d + rng.uniform(0.05, 3.0, m)) * np.vstack([np.cos(phi), np.sin(phi)])
    w_d, w_v, v_max = rng.uniform(0.1, 1.0), rng.uniform(0.5, 1.5), rng.uniform(1.2, 2.0)
    w_b = rng.uniform(0.2, 1.5, m)  # per-obstacle steering weights
    w = np.concatenate([[w_d, w_v, v_max], w_b])
    # |lam| on both sides of w_v / v_max, where the projected law switches to waiting.
    phi = rng.uniform(-np.pi, np.pi)
    lam = w_v / v_max * rng.uniform(0.1, 3.0) * np.array([np.cos(phi), np.sin(phi)])
    return p, lam, P, d, w


def _eq9(p, lam, p_tar, P, d, w):
    """The paper's eq. (9), typed out (costates in the paper's convention)."""
    w_d, w_v, v_max, w_b = w[0], w[1], w[2], w[3:]
    x, y = p
    l1, l2 = lam
    n2 = l1 * l1 + l2 * l2
    xdot = v_max * l1 / np.sqrt(n2) - w_v * l1 / n2
    ydot = v_max * l2 / np.sqrt(n2) - w_v * l2 / n2
    g = (x - P[0]) ** 2 + (y - P[1]) ** 2 - d**2
    l1dot = 2 * w_d * (x - p_tar[0]) - np.sum(2 * w_b * (x - P[0]) / g)
    l2dot = 2 * w_d * (y - p_tar[1]) - np.sum(2 * w_b * (y - P[1]) / g)
    return np.array([xdot, ydot, l1dot, l2dot])


@pytest.mark.parametrize("m", [1, 2, 3])
def test_costate_equations_are_the_papers_eq9(m):
    sysm, _ = pmp_system(m)
    rng = np.random.default_rng(100 + m)
    n_moving = n_waiting = 0
    for _ in range(40):
        p, lam, P, d, w = _random_point(rng, m)
        p_tar = rng.normal(0, 3, 2)
        ref = _eq9(p, lam, p_tar, P, d, w)
        # Costate equations at an arbitrary control: the control does not enter them.
        u = np.array([rng.uniform(0, w[2]), rng.uniform(-np.pi, np.pi)])
        lam_dot = np.asarray(sysm.costate_rhs(p, lam, u, p_tar, P, d, w)).ravel()
        np.testing.assert_allclose(lam_dot, ref[2:], rtol=1e-10, atol=1e-12)
        assert not np.allclose(lam_dot, -ref[2:], rtol=1e-3)  # a sign slip is caught
        # The augmented right-hand side used by the BVP solver.
        z_dot = np.asarray(sysm.rhs(np.concatenate([p, lam]), p_tar, P, d, w)).ravel()
        np.testing.assert_allclose(z_dot[2:], ref[2:], rtol=1e-10, atol=1e-12)
        if np.hypot(*lam) > w[1] / w[2]:  # v > 0: eq. (9) holds as typed
            n_moving += 1
            np.testing.assert_allclose(z_dot[:2], ref[:2], rtol=1e-10, atol=1e-12)
        else:  # eq. (9) would drive backwards: the pursuer waits
            n_waiting += 1
            np.testing.assert_array_equal(z_dot[:2], 0.0)
    assert n_moving >= 5 and n_waiting >= 5


def test_control_law_is_eq8_and_maximises_the_hamiltonian():
    m = 2
    sysm, _ = pmp_system(m)
    rng = np.random.default_rng(7)
    vv, tt = np.meshgrid(np.linspace(0, 0.999, 60), np.linspace(-np.pi, np.pi, 121))
    for _ in range(30):
        p, lam, P, d, w = _random_point(rng, m)
        p_tar = rng.normal(0, 3, 2)
        v_max, w_v = w[2], w[1]
        v, theta = (float(np.asarray(o).item()) for o in sysm.controls(lam, w))
        mag = np.hypot(*lam)
        assert theta == pytest.approx(np.arctan2(lam[1], lam[0]), abs=1e-12)
        v_u = float(np.asarray(sysm.speed_unprojected(lam, w)).item())
        assert v_u == pytest.approx(v_max - w_v / mag, rel=1e-12, abs=1e-12)
        assert v == pytest.approx(max(0.0, v_max - w_v / mag), abs=1e-12)
        # The law maximises the paper's H over the admissible set [0, v_max) x (-pi, pi].
        H = sysm.hamiltonian.map(vv.size)
        grid = np.vstack([vv.ravel() * v_max, tt.ravel()])
        H_grid = np.asarray(H(p, lam, grid, p_tar, P, d, w)).ravel()
        H_star = float(np.asarray(sysm.hamiltonian(p, lam, [v, theta], p_tar, P, d, w)).item())
        assert H_star >= H_grid.max() - 1e-12


def test_fun_jac_layout_matches_finite_differences():
    data = ex2a()
    sysm, _ = pmp_system(1)
    rng = np.random.default_rng(3)
    t = np.linspace(0, 5, 7)
    z = np.vstack([3 + rng.normal(0, 1, (2, 7)), rng.normal(0, 1.5, (2, 7))])
    for eps in (0.0, 0.1):
        prob = BvpInstance(data, sysm, data.weights.astype(float), eps)
        J = prob.fun_jac(t, z)
        assert J.shape == (4, 4, 7)
        h = 1e-6
        for c in range(4):
            dz = np.zeros_like(z)
            dz[c] = h
            fd = (prob.fun(t, z + dz) - prob.fun(t, z - dz)) / (2 * h)
            np.testing.assert_allclose(J[:, c, :], fd, rtol=1e-5, atol=1e-6)
        za, zb = z[:, 0], z[:, -1]
        A, B = prob.bc_jac(za, zb)
        np.testing.assert_array_equal(A[:2, :2], np.eye(2))
        np.testing.assert_array_equal(B[2:, :2], np.eye(2))
        np.testing.assert_allclose(prob.bc(za, zb)[2:], zb[:2] - data.target_end())


def test_built_functions_are_cached():
    _, first = pmp_system(4)
    sysm, again = pmp_system(4)
    assert first > 0 and again == 0.0
    assert sysm is pmp_system(4)[0]


# ----------------------------------------------------------------------------- agreement


@pytest.mark.parametrize("name", list(CASES))
def test_indirect_agrees_with_direct(name):
    data, direct, indirect = solved(name)
    assert indirect.success, indirect.message
    assert indirect.status == "converged" and indirect.method == "indirect"
    assert indirect.eps == 0.0  # the exact law, not a smoothed one
    cc = cross_check(direct, indirect)
    assert cc["indirect_status"] == "converged"
    assert cc["max_position_diff"] <= 1e-3
    assert cc["cost_rel_diff"] <= 1e-3
    tr = indirect.trajectory
    # Reported speed is the projected eq. (8) of the reported costates.
    np.testing.assert_allclose(tr.v, paper_speed(indirect.costates, data), atol=1e-3)
    heading = np.arctan2(indirect.costates[:, 1], indirect.costates[:, 0])
    assert np.max(np.abs(np.angle(np.exp(1j * (tr.theta - heading))))) <= 1e-9
    # Interception and margins.
    np.testing.assert_allclose([tr.x[-1], tr.y[-1]], data.target_end(), atol=1e-6)
    np.testing.assert_allclose([tr.x[0], tr.y[0]], data.start, atol=1e-6)
    # Speeds agree with the direct plan's piecewise-constant ones away from switches.
    td = direct.trajectory.t
    mid = 0.5 * (td[1:] + td[:-1])
    v_i = np.asarray(indirect.bvp.sol(mid))[2:4].T
    dv = np.abs(paper_speed(v_i, data) - direct.trajectory.v[:-1])
    assert np.quantile(dv, 0.9) <= 1e-3


def test_waiting_is_optimal_in_the_constructed_case():
    data, direct, indirect = solved("waiting")
    tr = indirect.trajectory
    waiting = tr.v == 0.0
    span = data.t_final - data.t0
    assert np.sum(np.diff(tr.t)[waiting[:-1]]) >= 0.1 * span  # stops for >= 10 % of T
    sysm, _ = pmp_system(data.n_obstacles)
    v_u = np.asarray(
        sysm.speed_unprojected.map(tr.t.size)(indirect.costates.T, data.weights)
    ).ravel()
    assert np.all(v_u[waiting] < 0)  # the paper's unprojected eq. (8) would go negative
    assert v_u.min() < -0.5
    # The direct plan stops there too.
    inner = np.flatnonzero(waiting)[5:-5]
    assert np.max(direct.sample(tr.t[inner])["v"]) <= 1e-3


def test_seed_costates_from_nlp_multipliers():
    """lam(t_{k+1}) ~ lam_dyn[:, k] (paper sign, no 1/h): checked against the BVP solution."""
    data, direct, indirect = solved("ex2a")
    t, z = seed_from_plan(data, direct)
    lam_bvp = np.asarray(indirect.bvp.sol(t))[2:4]
    err = np.max(np.abs(z[2:4] - lam_bvp)[:, 1:])
    assert err <= 2e-3 * np.max(np.abs(lam_bvp))
    # The other candidates are clearly worse: midpoint assignment (O(h)) and the opposite sign.
    t_mid = 0.5 * (t[1:] + t[:-1])
    lam_mid = np.asarray(indirect.bvp.sol(t_mid))[2:4]
    assert np.max(np.abs(z[2:4, 1:] - lam_mid)) > 3 * err
    assert np.max(np.abs(-z[2:4] - lam_bvp)) > 1.0


def test_cold_start_converges_on_ex2a():
    data, direct, seeded = solved("ex2a")
    cold = solve_indirect(data, cold=True)
    assert cold.success, cold.message
    assert "straight line" in cold.message
    cc = cross_check(seeded, cold)
    assert cc["max_position_diff"] <= 1e-5 and cc["cost_rel_diff"] <= 1e-6
    assert cross_check(direct, cold)["max_position_diff"] <= 1e-3
    # The continuous optimum (MEASURED-FACTS: -1.711604).
    assert cold.cost == pytest.approx(-1.711604, abs=2e-6)


def test_smoothing_continuation_reaches_the_exact_solution():
    data, direct, exact = solved("waiting")
    via = solve_indirect(data, seed=direct, exact_first=False)
    assert via.success, via.message
    stages = via.stages
    eps = [s["eps"] for s in stages]
    assert stages[0]["stage"] == "smooth" and stages[-1]["stage"] == "exact"
    assert all(a > b for a, b in zip(eps[:-2], eps[1:-1])) and eps[-1] == 0.0
    cc = cross_check(exact, via)
    assert cc["max_position_diff"] <= 1e-5 and cc["cost_rel_diff"] <= 1e-6


def test_failure_is_reported_as_data():
    # A straight line through three obstacles, no continuation, a small mesh budget.
    data, direct, _ = solved("random0")
    t0 = time.perf_counter()
    res = solve_indirect(data, cold=True, continuation=False, max_nodes=300)
    assert time.perf_counter() - t0 < 5.0
    assert not res.success
    assert res.status in (
        "max_nodes",
        "singular_jacobian",
        "bc_tolerance",
        "nonfinite",
        "margin_violated",
    )
    assert res.stats.name == "solve_bvp" and res.method == "indirect"
    cc = cross_check(direct, res)
    assert cc["indirect_status"] == res.status
    json.dumps(cc)


def test_cross_check_contract_fields():
    data, direct, indirect = solved("ex2a")
    cc = cross_check(direct, indirect)
    assert set(cc) >= {"indirect_status", "max_position_diff", "cost_rel_diff", "indirect"}
    assert isinstance(cc["max_position_diff"], float) and isinstance(cc["cost_rel_diff"], float)
    assert cc["cost_rel_diff"] == pytest.approx(
        abs(direct.cost - indirect.cost) / abs(indirect.cost)
    )
    ind = cc["indirect"]
    keys = ("t", "x", "y", "v", "theta", "lambda1", "lambda2")
    assert set(ind) == set(keys) | {"cost"}
    n = len(ind["t"])
    assert n >= FINE_N // 2 and all(isinstance(ind[k], list) and len(ind[k]) == n for k in keys)
    assert isinstance(ind["cost"], float) and ind["cost"] == indirect.cost
    assert ind["t"][0] == data.t0 and ind["t"][-1] == data.t_final
    json.loads(json.dumps(cc))
    st = indirect.stats
    assert st.name == "solve_bvp" and st.iterations >= 1 and st.solve_time_s > 0
