"""The task-budget controller of α (sb3_rlhg/budget.py) on a simulated agent whose task retention falls with α."""

import math

import numpy as np
import pytest

from sb3_rlhg.budget import TaskBudget


class LaggedAgent:
    """Retention ``1 - slope * a`` where ``a`` follows the commanded α with a lag (a policy adapts over rollouts)."""

    def __init__(self, slope: float = 0.02, lag: float = 0.7, noise: float = 0.01, seed: int = 0):
        self.slope, self.lag, self.noise = slope, lag, noise
        self.effective_alpha = 0.0
        self.rng = np.random.default_rng(seed)

    def episodes(self, alpha: float, reference: float, n: int = 4) -> list[float]:
        self.effective_alpha = self.lag * self.effective_alpha + (1 - self.lag) * alpha
        retention = 1.0 - self.slope * self.effective_alpha
        return list(reference * (retention + self.noise * self.rng.standard_normal(n)))


def run(budget: TaskBudget, agent: LaggedAgent, updates: int) -> tuple[list[float], list[float]]:
    alphas, retentions = [], []
    for _ in range(updates):
        returns = agent.episodes(budget.alpha, budget.reference)
        retentions.append(float(np.mean(returns)) / budget.reference)
        alphas.append(budget.update(returns))
    return alphas, retentions


def test_alpha_rises_with_slack_then_settles_at_the_bound():
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    alphas, retentions = run(budget, LaggedAgent(), updates=120)
    assert alphas[9] > alphas[0] > 0.0, "with slack (retention ~1 at α = 0), α must rise"
    # the bound is crossed at α = 2.5; the controller must come back and hold it
    assert 0.93 <= np.mean(retentions[-40:]) <= 0.97
    assert 1.5 < np.mean(alphas[-40:]) < 3.5
    assert max(alphas) < 6.0, "no wild overshoot"


def test_alpha_falls_when_the_task_drops_below_the_bound():
    budget = TaskBudget(task_retention=0.95, reference=20.0, alpha_init=6.0)  # retention 0.88 at α = 6
    agent = LaggedAgent()
    agent.effective_alpha = 6.0
    alphas, _ = run(budget, agent, updates=15)
    assert alphas[0] < 6.0 and alphas[-1] < alphas[0], "below the bound, α must fall"


def test_a_budget_of_one_keeps_alpha_near_zero():
    budget = TaskBudget(task_retention=1.0, reference=20.0)
    alphas, _ = run(budget, LaggedAgent(noise=0.02), updates=100)
    assert np.mean(alphas) < 0.3 and max(alphas) < 1.0


def test_no_finished_episode_holds_alpha():
    budget = TaskBudget(task_retention=0.9, reference=5.0, alpha_init=1.5)
    assert budget.update([]) == 1.5 and budget.updates == 0


def test_state_round_trip_continues_exactly():
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    agent = LaggedAgent(seed=3)
    run(budget, agent, updates=10)
    copy = TaskBudget.from_state_dict(budget.state_dict())
    assert copy == budget
    returns = agent.episodes(budget.alpha, 20.0)
    assert copy.update(returns) == budget.update(returns)


@pytest.mark.parametrize("value", [0.0, -0.5, 1.01, math.nan, math.inf, "high", None])
def test_bad_task_retention_is_a_clear_error(value):
    with pytest.raises(ValueError, match="task_retention"):
        TaskBudget(task_retention=value)


@pytest.mark.parametrize("reference", [0.0, -3.0, math.nan])
def test_a_reference_that_is_not_positive_is_a_clear_error(reference):
    with pytest.raises(ValueError, match="positive reference"):
        TaskBudget(task_retention=0.95, reference=reference)


def test_update_before_the_reference_is_measured_is_an_error():
    with pytest.raises(RuntimeError, match="reference"):
        TaskBudget(task_retention=0.95).update([1.0])


def test_the_same_gains_reach_a_bound_that_lies_at_a_large_alpha():
    """On log(1 + α) the controller multiplies a large α: a bound at α = 100 is reached as one at α = 2.5 is."""
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    alphas, retentions = run(budget, LaggedAgent(slope=0.0005, noise=0.04), updates=120)
    assert 0.93 <= np.mean(retentions[-40:]) <= 0.97
    assert 60.0 < np.mean(alphas[-40:]) < 160.0
    assert alphas[30] > 10 * alphas[10] > 0.0, "with slack at a large α, α grows by factors, not by steps"


def noisy_runs(
    sigma: float, tolerance: float | None, seeds: int = 30, slope: float = 0.02, episodes: int = 4, rollouts: int = 37
) -> tuple[np.ndarray, np.ndarray]:
    """
    Overcooked's measurement by default: 37 rollouts of 4 episodes (60,000 steps of 4 envs × 400), a per-episode
    spread ``sigma`` of retention (pi_0 with the BC partner: 0.125 on cramped_room, 0.55 on random0), a reference
    measured on 25 such episodes, the bound at α = 2.5 (``slope`` 0.02). Tag's: ``sigma`` 0.22, 17 episodes, 30
    rollouts, the bound at α = 32 (``slope`` 0.05 / 32). Returns each seed's true retention at the end, and its
    largest α.
    """
    ends, peaks = [], []
    for seed in range(seeds):
        agent = LaggedAgent(slope=slope, noise=sigma, seed=seed)
        reference_episodes = 20.0 * (1 + sigma * agent.rng.standard_normal(25))
        budget = TaskBudget(task_retention=0.95, measurement_tolerance=tolerance)
        budget.set_reference(float(np.mean(reference_episodes)), reference_episodes)
        alphas = [budget.update(agent.episodes(budget.alpha, 20.0, n=episodes)) for _ in range(rollouts)]
        ends.append(1.0 - agent.slope * (agent.lag * agent.effective_alpha + (1 - agent.lag) * budget.alpha))
        peaks.append(max(alphas))
    return np.array(ends), np.array(peaks)


def test_a_very_noisy_measurement_no_longer_drives_alpha_on_a_random_walk():
    """At random0's spread, one full step per rollout sends α anywhere (alpha_max in 8 of 10 real runs); weighted by
    their precision, the rollouts move α little, and the budget is not overspent."""
    ends, peaks = noisy_runs(sigma=0.55, tolerance=None)
    assert np.mean(ends < 0.93) >= 0.2 and np.median(peaks) > 10.0, "the unweighted controller overspends"
    ends, peaks = noisy_runs(sigma=0.55, tolerance=0.05)
    assert np.all(ends >= 0.95) and np.max(peaks) < 5.0


def test_a_moderately_noisy_measurement_still_finds_the_bound():
    """At cramped_room's spread, the weighted controller reaches the band as often as the unweighted one, without its
    overshoot."""
    unweighted_ends, unweighted_peaks = noisy_runs(sigma=0.125, tolerance=None)
    ends, peaks = noisy_runs(sigma=0.125, tolerance=0.05)
    assert np.mean((ends >= 0.93) & (ends <= 0.97)) >= 0.6
    assert np.mean((ends >= 0.93) & (ends <= 0.97)) >= np.mean((unweighted_ends >= 0.93) & (unweighted_ends <= 0.97))
    assert np.min(ends) >= 0.93 and np.max(peaks) < np.max(unweighted_peaks)


def test_a_measurement_counts_by_its_precision():
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    assert budget.measurement_weight(4) == 1.0, "no estimate of the spread yet: a full step"
    budget.set_reference(20.0, [18.0, 22.0, 20.0])  # retentions 0.9, 1.1, 1.0: a spread of 0.1
    assert budget.noise_dof == 2
    assert budget.measurement_weight(4) == pytest.approx(0.05**2 / (0.05**2 + 0.1**2 / 4))
    assert budget.measurement_weight(100) > budget.measurement_weight(4) > budget.measurement_weight(1)
    budget.update([19.0])  # one episode: no spread to pool
    assert budget.noise_dof == 2 and budget.last_weight == pytest.approx(0.05**2 / (0.05**2 + 0.1**2))
    exact = TaskBudget(task_retention=0.95, reference=20.0, measurement_tolerance=None)
    exact.set_reference(20.0, [18.0, 22.0])
    assert exact.measurement_weight(1) == 1.0


@pytest.mark.parametrize("value", [0.0, -0.1, math.nan, "wide"])
def test_a_bad_measurement_tolerance_is_a_clear_error(value):
    with pytest.raises(ValueError, match="measurement_tolerance"):
        TaskBudget(task_retention=0.95, measurement_tolerance=value)


def test_a_controller_saved_before_the_weighting_resumes_without_it():
    saved = TaskBudget(task_retention=0.95, reference=20.0).state_dict()
    for key in ("measurement_tolerance", "noise_sum_squares", "noise_dof", "last_weight"):
        del saved[key]
    resumed = TaskBudget.from_state_dict(saved)
    assert resumed.measurement_tolerance is None
    resumed.update([18.0, 22.0])
    assert resumed.last_weight == 1.0


def test_a_controller_saved_on_alpha_itself_resumes_with_its_alpha_on_the_log_scale():
    saved = TaskBudget(task_retention=0.95, reference=20.0).state_dict()
    del saved["scale"]
    saved.update(integral=2.0, alpha=2.0)  # as the controller on α itself saved them
    resumed = TaskBudget.from_state_dict(saved)
    assert resumed.integral == pytest.approx(math.log1p(2.0)) and resumed.alpha == 2.0
    assert resumed.update([19.0]) == pytest.approx(math.expm1(math.log1p(2.0)), rel=1e-9), "at no slack α stays"


def measure_reference(budget: TaskBudget, spread: float) -> None:
    """The reference 20 from 25 episodes of the given per-episode spread of retention."""
    budget.set_reference(20.0, 20.0 * (1 + spread * np.random.default_rng(0).standard_normal(25)))


def test_the_verdict_says_where_the_budget_stands():
    assert TaskBudget(task_retention=0.95, reference=20.0).verdict() == "unmeasured"
    # a bound far beyond where α gets in 10 steps (α 1000), precisely measured: the budget is unspent
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    measure_reference(budget, spread=0.01)
    run(budget, LaggedAgent(slope=0.00005, noise=0.01), updates=10)
    assert budget.verdict() == "unspent"
    # the bound at α 2.5, reached and held
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    measure_reference(budget, spread=0.01)
    run(budget, LaggedAgent(noise=0.01), updates=120)
    assert budget.verdict() == "at the bound"
    # far past the bound (retention 0.88 at α 6): overspent
    budget = TaskBudget(task_retention=0.95, reference=20.0, alpha_init=6.0)
    measure_reference(budget, spread=0.01)
    agent = LaggedAgent(noise=0.01)
    agent.effective_alpha = 6.0
    run(budget, agent, updates=1)
    assert budget.verdict() == "overspent"
    # the same slack as the unspent one, measured as noisily as random0's (spread 0.55, 4 episodes): no verdict
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    measure_reference(budget, spread=0.55)
    run(budget, LaggedAgent(slope=0.00005, noise=0.55), updates=10)
    assert budget.verdict() == "too noisy to tell"


def test_the_smoothed_retentions_standard_error_matches_its_spread_over_seeds():
    """At a fixed α (no task cost), ``smoothed_variance`` is the sampling variance of the smoothed retention."""
    finals, variances = [], []
    for seed in range(400):
        agent = LaggedAgent(slope=0.0, noise=0.125, seed=seed)
        budget = TaskBudget(task_retention=0.95, measurement_tolerance=0.05)
        budget.set_reference(20.0, 20.0 * (1 + 0.125 * agent.rng.standard_normal(25)))
        for _ in range(20):
            budget.update(agent.episodes(budget.alpha, 20.0))
        finals.append(budget.smoothed_retention)
        variances.append(budget.smoothed_variance)
    assert np.std(finals) == pytest.approx(np.sqrt(np.mean(variances)), rel=0.15)


def test_a_controller_saved_before_the_standard_error_resumes_without_a_verdict_until_it_measures():
    budget = TaskBudget(task_retention=0.95, reference=20.0)
    run(budget, LaggedAgent(seed=1), updates=3)
    state = budget.state_dict()
    del state["smoothed_variance"]
    resumed = TaskBudget.from_state_dict(state)
    assert resumed.smoothed_variance is None and resumed.verdict() == "unmeasured"
    resumed.update(LaggedAgent(seed=2).episodes(resumed.alpha, 20.0))
    assert resumed.smoothed_variance is not None
