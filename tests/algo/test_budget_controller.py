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


def test_a_controller_saved_on_alpha_itself_resumes_with_its_alpha_on_the_log_scale():
    saved = TaskBudget(task_retention=0.95, reference=20.0).state_dict()
    del saved["scale"]
    saved.update(integral=2.0, alpha=2.0)  # as the controller on α itself saved them
    resumed = TaskBudget.from_state_dict(saved)
    assert resumed.integral == pytest.approx(math.log1p(2.0)) and resumed.alpha == 2.0
    assert resumed.update([19.0]) == pytest.approx(math.expm1(math.log1p(2.0)), rel=1e-9), "at no slack α stays"
