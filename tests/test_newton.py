"""The Newton fast path against IPOPT on the same transcription, and its own guarantees."""

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from pursuit_ocp import load_scenario, problem_from_scenario
from pursuit_ocp.mission import warm_guess
from pursuit_ocp.solvers.backends import get_transcription
from pursuit_ocp.planning.initial import guess_from_path, homotopy_guesses
from pursuit_ocp.scenario.motion import Linear, Static
from pursuit_ocp.solvers import continuation
from pursuit_ocp.solvers.active_set import HELD
from pursuit_ocp.solvers.newton import CondensedNewton
from pursuit_ocp.planning.multistart import plan_direct
from pursuit_ocp.model.problem import ProblemData

from pursuit_ocp.testing import exhaustive_guesses, random_scenario

EX2A = Path(__file__).resolve().parents[1] / "scenarios" / "ex2a-transverse.yaml"


def ex2a() -> ProblemData:
    return problem_from_scenario(load_scenario(EX2A))


def solve_both(data, guess, nodes):
    newton, _ = get_transcription(data.n_obstacles, nodes, solver="newton")
    ipopt, _ = get_transcription(data.n_obstacles, nodes, solver="ipopt")
    return (
        newton.solve(data, guess.X, reference=newton.reference(data)),
        ipopt.solve(data, guess.X, guess.V, guess.Theta),
    )


def test_same_optimum_as_ipopt_on_ex2a_with_its_multipliers():
    data = ex2a()
    guess = homotopy_guesses(data, 50)[0]
    fast, ref = solve_both(data, guess, 50)
    assert fast.success and ref.success, (fast.status, ref.status)
    assert fast.cost == pytest.approx(ref.cost, rel=1e-9)
    np.testing.assert_allclose(fast.X, ref.X, atol=1e-6)
    np.testing.assert_allclose(fast.V, ref.V, atol=1e-6)
    np.testing.assert_allclose(fast.S, ref.S, atol=1e-6)
    # Closed-form multipliers vs IPOPT's multipliers of the dynamics rows.
    np.testing.assert_allclose(fast.lam_dyn, ref.lam_dyn, atol=1e-4 * np.abs(ref.lam_dyn).max())


@pytest.mark.parametrize("seed", [0, 3, 5, 11])
def test_random_scenarios_same_best_optimum_as_ipopt(seed):
    """The whole multi-start search with either back end finds the same best cost.

    With its default 24 starts: with 12, seed 3's best class is found only by chance (an
    IPOPT start leaving its guess's class for it), by either back end."""
    data = problem_from_scenario(random_scenario(np.random.default_rng(seed)))
    fast = plan_direct(data, nodes=40, backend="newton")
    ref = plan_direct(data, nodes=40, backend="ipopt")
    assert fast.success and ref.success
    assert fast.cost == pytest.approx(ref.cost, rel=1e-6, abs=1e-6)
    # ... and the fast path did solve starts itself (failover alone would also pass).
    assert sum(r.solver == "newton" and r.success for r in fast.starts) >= 2


def test_closed_form_free_flight_is_solved_exactly():
    """No obstacle, w_d = 0: constant speed L/T on the chord, J = -w_v T ln(v_max - L/T)."""
    data = ProblemData(
        start=np.zeros(2),
        t0=0.0,
        t_final=6.0,
        target=Static(start=(4.0, 3.0)).position,
        obstacles=(),
        margins=np.zeros(0),
        w_b=np.zeros(0),
        w_d=0.0,
        w_v=0.7,
        v_max=1.5,
    )
    solver = CondensedNewton(0, 30)
    # A wiggly start in the domain: Newton must straighten it.
    tau = np.linspace(0, 1, 31)
    X = np.vstack([4 * tau, 3 * tau + 0.4 * np.sin(np.pi * tau)])
    raw = solver.solve(data, X)
    assert raw.success, raw.status
    np.testing.assert_allclose(raw.V, 5.0 / 6.0, rtol=1e-7)
    assert raw.cost == pytest.approx(-0.7 * 6.0 * np.log(1.5 - 5.0 / 6.0), rel=1e-10)


def test_warm_replan_converges_quadratically():
    """Start moved 1 cm from the previous optimum: at most 3 Newton steps."""
    data = ex2a()
    first = plan_direct(data, nodes=50)
    moved = dataclasses.replace(data, start=data.start + np.array([0.01, 0.0]))
    guess = warm_guess(first.trajectory, moved, 50)
    solver, _ = get_transcription(1, 50, solver="newton")
    raw = solver.solve(moved, guess.X)
    assert raw.success and raw.iterations <= 3, (raw.status, raw.iterations)
    ref, _ = get_transcription(1, 50, solver="ipopt")
    assert raw.cost == pytest.approx(ref.solve(moved, guess.X, guess.V, guess.Theta).cost, rel=1e-9)


def test_a_guess_through_an_obstacle_is_entered_by_margin_continuation():
    """Straight through a static obstacle: the continuation ends at a strict local
    optimum of the NLP, which IPOPT started there confirms (it does not move)."""
    data = ProblemData(
        start=np.zeros(2),
        t0=0.0,
        t_final=6.0,
        target=Static(start=(6.0, 0.0)).position,
        obstacles=(Static(start=(3.0, 0.1)).position,),
        margins=np.array([0.6]),
        w_b=np.array([0.8]),
        w_d=0.0,
        w_v=1.0,
        v_max=2.0,
    )
    X = np.vstack([np.linspace(0, 6, 41), np.zeros(41)])
    newton, _ = get_transcription(1, 40, solver="newton")
    fast = newton.solve(data, X)
    assert fast.success, fast.status
    assert np.all(fast.X[1, 1:-1] < 0)  # went below, the side the guess was on
    g = guess_from_path(fast.X, 6.0 / 40, "newton")
    ipopt, _ = get_transcription(1, 40, solver="ipopt")
    ref = ipopt.solve(data, g.X, g.V, g.Theta)
    assert ref.success
    assert fast.cost == pytest.approx(ref.cost, rel=1e-9)
    np.testing.assert_allclose(fast.X, ref.X, atol=1e-5)


def test_a_margin_the_path_hugs_is_grown_by_leaps(monkeypatch):
    """corridor-box's 13th coarse guess enters the domain by a continuation whose path hugs
    its margin (about 2 mm of room a round): leaping along the last two rounds' secant ends
    at the same minimum, which IPOPT started there confirms, in under half the steps."""
    data = problem_from_scenario(load_scenario(EX2A.parent / "corridor-box.yaml"))
    guess = homotopy_guesses(data, 12, max_starts=24)[12]
    newton, _ = get_transcription(data.n_obstacles, 12, solver="newton", hard_margins=False)
    leaping = newton.solve(data, guess.X, reference=newton.reference(data))
    monkeypatch.setattr(continuation, "LEAPS", ())
    creeping = newton.solve(data, guess.X, reference=newton.reference(data))
    assert leaping.success and creeping.success, (leaping.status, creeping.status)
    assert leaping.iterations < 0.5 * creeping.iterations, (leaping.iterations, creeping.iterations)
    assert leaping.cost == pytest.approx(creeping.cost, rel=1e-9)
    g = guess_from_path(leaping.X, (data.t_final - data.t0) / 12, "newton")
    ipopt, _ = get_transcription(data.n_obstacles, 12, solver="ipopt", hard_margins=False)
    ref = ipopt.solve(data, g.X, g.V, g.Theta)
    assert ref.success and leaping.cost == pytest.approx(ref.cost, rel=1e-9)


def test_waiting_optimum_by_the_standstill_active_set():
    """Where stopping is optimal (v = 0, the kink of |p_k+1 - p_k|) the standing intervals
    are an active set: same stops, cost, path and multipliers as IPOPT's bound v >= 0."""
    data = ProblemData(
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
    auto = plan_direct(data, nodes=50)
    ref = plan_direct(data, nodes=50, backend="ipopt")
    fast, slow = auto.raw, ref.raw
    assert fast.solver == "newton" and fast.success, fast.status
    standing = fast.V == 0.0
    assert standing.sum() >= 5
    np.testing.assert_array_equal(standing, slow.V < 1e-6)
    # IPOPT relaxes the bound v >= 0 by ~1e-8 (bound_relax_factor): its cost is lower by that.
    assert fast.cost == pytest.approx(ref.cost, rel=1e-7)
    np.testing.assert_allclose(fast.X, slow.X, atol=1e-6)
    np.testing.assert_allclose(fast.lam_dyn, slow.lam_dyn, atol=1e-6 * np.abs(slow.lam_dyn).max())
    # A standing interval faces where the pursuer goes next.
    k = np.flatnonzero(standing)[0]
    assert fast.Theta[k] == pytest.approx(fast.Theta[np.flatnonzero(~standing[k:])[0] + k])


def test_results_are_not_aliased_to_the_solver_buffers():
    data = ex2a()
    solver, _ = get_transcription(1, 50, solver="newton")
    g = homotopy_guesses(data, 50)[0]
    first = solver.solve(data, g.X)
    S, lam = first.S.copy(), first.lam_dyn.copy()
    solver.solve(dataclasses.replace(data, start=data.start + 0.3), g.X)
    np.testing.assert_array_equal(first.S, S)
    np.testing.assert_array_equal(first.lam_dyn, lam)


def test_misuse_is_an_error_naming_the_argument():
    data = ex2a()
    solver, _ = get_transcription(1, 50, solver="newton")
    with pytest.raises(ValueError, match="X0"):
        solver.solve(data, np.zeros((2, 10)))
    with pytest.raises(ValueError, match="obstacles"):
        CondensedNewton(2, 50).solve(data, np.zeros((2, 51)))
    with pytest.raises(ValueError, match="nodes"):
        CondensedNewton(1, 1)
    with pytest.raises(ValueError, match="backend"):
        plan_direct(data, backend="newtonn")


def test_compiled_functions_give_the_same_solves_and_are_cached(tmp_path, monkeypatch):
    """Compiled C twins: identical results, loaded from the disk cache by a new solver."""
    from pursuit_ocp.solvers import jit

    monkeypatch.setenv("PURSUIT_OCP_CACHE", str(tmp_path))
    monkeypatch.setenv("PURSUIT_OCP_JIT", "1")
    if not jit.enabled():
        pytest.skip("no C compiler")
    data = ex2a()
    solver = CondensedNewton(1, 20)
    assert not solver.compiled
    g = homotopy_guesses(data, 20)[0]
    vm = solver.solve(data, g.X)
    assert solver.compile(wait=True)
    native = solver.solve(data, g.X)
    assert native.success and native.iterations == vm.iterations
    np.testing.assert_allclose(native.X, vm.X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(native.lam_dyn, vm.lam_dyn, rtol=1e-12, atol=1e-12)
    assert native.cost == pytest.approx(vm.cost, rel=1e-14)
    assert len(list(tmp_path.glob("*.so"))) == 1
    again = CondensedNewton(1, 20)  # a new solver (or process): from the cache
    assert again.compiled
    assert again.solve(data, g.X).cost == pytest.approx(vm.cost, rel=1e-14)
    # A damaged entry is not loaded (and removed); compiling rebuilds it.
    from pursuit_ocp.solvers.condensed import cache_key

    entry = tmp_path / f"{cache_key(1, 12, 1e-4)}.so"
    entry.write_bytes(b"not a library")
    rebuilt = CondensedNewton(1, 12)
    assert not rebuilt.compiled and not entry.exists()
    assert rebuilt.compile(wait=True) and entry.exists()


def test_compilation_can_be_turned_off(tmp_path, monkeypatch):
    monkeypatch.setenv("PURSUIT_OCP_CACHE", str(tmp_path))
    monkeypatch.setenv("PURSUIT_OCP_JIT", "0")
    solver = CondensedNewton(1, 20)
    assert not solver.compile(wait=True) and not solver.compiled
    assert not list(tmp_path.iterdir())


def test_a_dead_build_leaves_nothing_that_blocks_the_next(tmp_path, monkeypatch):
    """A lock file and a half-written source of a build that died, then a build that
    fails before its compiler starts: the next build still runs and cleans up."""
    import casadi as ca

    from pursuit_ocp.solvers import jit
    from pursuit_ocp.solvers.condensed import cache_key

    monkeypatch.setenv("PURSUIT_OCP_CACHE", str(tmp_path))
    monkeypatch.setenv("PURSUIT_OCP_JIT", "1")
    if not jit.enabled():
        pytest.skip("no C compiler")
    key = cache_key(0, 8, 1e-4)
    (tmp_path / f"{key}.lock").write_text("")  # nobody holds it
    (tmp_path / f".{key}.99999.c").write_text("half a source file")  # a dead build's
    solver = CondensedNewton(0, 8)

    def broken(*args, **kwargs):
        raise RuntimeError("injected code generation failure")

    monkeypatch.setattr(ca, "CodeGenerator", broken)
    assert not solver.compile(wait=True)
    monkeypatch.undo()
    monkeypatch.setenv("PURSUIT_OCP_CACHE", str(tmp_path))
    monkeypatch.setenv("PURSUIT_OCP_JIT", "1")
    t = time.perf_counter()
    assert solver.compile(wait=True)
    assert time.perf_counter() - t < 60  # not waiting out a timeout
    assert not list(tmp_path.glob(".*"))  # leftovers removed


def perturbed_costs(solver, data, X, rng, n=40, size=1e-6):
    """J (no interval standing: the true objective) at ``X`` and with one interior node
    moved by ``size`` m in a random direction (feasible moves only), ``n`` times."""
    ref = solver.reference(data)
    obstacles = ref[2:].reshape(data.n_obstacles, 2, -1)[:, :, 2:-1:2]

    def cost(Y):
        if data.n_obstacles:
            c = np.sum((Y[None, :, 1:-1] - obstacles) ** 2, axis=1) - data.margins[:, None] ** 2
            if c.min() < solver.safety_epsilon:
                return None  # a node's margin bound: not a feasible point
        value, room = solver.objective(data, Y)
        return value if room > 0 else None

    base = cost(X)
    others = []
    for _ in range(n):
        Y = X.copy()
        angle = rng.uniform(0, 2 * np.pi)
        Y[:, rng.integers(1, X.shape[1] - 1)] += size * np.array([np.cos(angle), np.sin(angle)])
        value = cost(Y)
        if value is not None:
            others.append(value)
    return base, np.array(others)


#: The most a held standstill's plan may gain from freeing it, relative to its cost.
HELD_GAIN = 1e-6


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_any_guess_ends_in_a_clean_failure_or_a_true_local_minimum(seed):
    """Random scenarios, random (often infeasible, often waiting) guesses: the fast path
    never raises and never reports a non-finite success; what it calls converged is a
    feasible local minimum of the NLP — no feasible random perturbation of its nodes is
    cheaper (the objective evaluated with every interval free to move). A standstill held
    at the end of an active-set cycle (HELD) is a minimum with that interval standing:
    freeing it may gain a little (seeds 8260 and 8737: 1.3e-9 and 3.0e-8 of the cost; 8 of
    the 10 held results of seeds 8200-9399 gain nothing), bounded here by HELD_GAIN."""
    rng = np.random.default_rng(seed)
    data = problem_from_scenario(random_scenario(rng))
    N = 24
    newton, _ = get_transcription(data.n_obstacles, N, solver="newton")
    for guess in exhaustive_guesses(data, N, 3, rng):
        raw = newton.solve(data, guess.X)
        assert isinstance(raw.status, str) and raw.iterations >= 0
        if not raw.success:
            continue
        assert np.all(np.isfinite(raw.X)) and np.isfinite(raw.cost)
        assert np.all(raw.V >= 0) and np.all(raw.V < data.v_max)
        assert np.all(raw.S > 0)
        base, others = perturbed_costs(newton, data, raw.X, rng)
        assert base == pytest.approx(raw.cost, rel=1e-12, abs=1e-12)
        gain = HELD_GAIN if raw.status == HELD else 1e-12
        assert others.size and np.all(others >= base - gain * max(1.0, abs(base)))


def test_the_coarse_grid_fails_over_only_classes_newton_did_not_reach():
    """corridor-box: a start on the coarse grid fails Newton's method (its iteration limit),
    and the class of its guess was reached by converged starts, so it does not go to IPOPT;
    the plan is the IPOPT-only search's optimum all the same (cost to 1e-6)."""
    data = problem_from_scenario(load_scenario(EX2A.parent / "corridor-box.yaml"))
    fast = plan_direct(data, nodes=50)
    ref = plan_direct(data, nodes=50, backend="ipopt")
    coarse = [s for s in fast.starts if s.X.shape[1] != 51]
    failed = [s for s in coarse if s.solver == "newton" and not s.success]
    assert failed and not any(s.failover for s in coarse)
    assert fast.success and ref.success
    assert fast.cost == pytest.approx(ref.cost, rel=1e-6)
