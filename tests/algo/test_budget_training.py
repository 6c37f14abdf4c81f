"""A task budget (``task_retention``) in training: the reference from Stage I or a warm-up, α set by the controller
after every Stage II rollout, saved and resumed exactly, and clear errors for bad budgets."""

import csv
import math

import numpy as np
import pytest
from helpers import FAST_PPO, straight_and_resumed
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import HRE, RLHG, CoinShareEnv, RecurrentHRE
from sb3_rlhg.human.stage_one import Stage


@pytest.fixture(scope="module")
def pi0():
    return PPO("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=2, seed=0), seed=0, **FAST_PPO).learn(1024)


def alphas_over_rollouts(model, rollouts: int) -> list[float]:
    seen = []
    for _ in range(rollouts):
        model.learn(model.n_steps * model.n_envs, reset_num_timesteps=False)
        seen.append(model.alpha)
    return seen


def budget_model(pi0, **kwargs):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=1)
    return RLHG.from_pretrained(pi0, env, seed=0, primitive_value_timesteps=512, **kwargs)


def test_stage_one_measures_the_reference_on_pi0s_own_episodes(pi0):
    model = budget_model(pi0, task_retention=0.95)
    assert model.task_budget.reference is None
    model.estimate_primitive_value(512)  # 512 steps of 2 envs: 50 ten-round episodes, all with the human (beta 1)
    episodes = [info["r"] for info in model.ep_info_buffer]
    assert len(episodes) == 50
    assert model.task_budget.reference == pytest.approx(np.mean(episodes))
    # the same episodes give the controller its first estimate of a measurement's noise
    assert model.task_budget.noise_dof == 49
    spread = np.var(np.array(episodes) / np.mean(episodes), ddof=1)
    assert model.task_budget.noise_sum_squares / 49 == pytest.approx(spread)
    assert model.alpha == 0.0, "alpha starts at alpha_init (0) and moves only in Stage II"


def test_alpha_rises_while_the_task_has_slack(pi0):
    # pi_0 keeps all of its task return at first, 0.1 above the bound: alpha must rise, rollout after rollout
    model = budget_model(pi0, task_retention=0.9)
    model.estimate_primitive_value(512)
    integrals = []
    for _ in range(4):
        model.learn(model.n_steps * model.n_envs, reset_num_timesteps=False)
        integrals.append(model.task_budget.integral)
    # the integral term: the task had slack after every rollout
    assert all(b > a for a, b in zip([0.0, *integrals[:-1]], integrals, strict=True)), integrals
    assert integrals[0] < model.alpha < model.task_budget.alpha_max, "a slack of 0.1 raises alpha, gradually"


def test_alpha_falls_when_the_task_is_below_the_bound(pi0):
    # a given reference far above what pi_0 makes: the task is far below the bound, so alpha must fall to 0
    model = budget_model(pi0, task_retention=0.9, task_reference=1000.0, budget_kwargs={"alpha_init": 3.0})
    alphas = alphas_over_rollouts(model, 4)
    assert alphas[0] < 3.0 and alphas[-1] == 0.0, alphas
    assert model.task_budget.reference == 1000.0, "a given reference is kept, not measured in Stage I"


def test_a_budget_of_one_keeps_alpha_near_zero(pi0):
    model = budget_model(pi0, task_retention=1.0)
    alphas = alphas_over_rollouts(model, 12)
    assert max(alphas) < 1.0 and np.mean(alphas) < 0.5, alphas


def test_alpha_and_the_controller_are_saved_and_resumed_exactly(pi0, tmp_path):
    """learn(2N) == learn(N), save, load, learn(N), as tests/algo/test_pretrained_and_io.py checks without a budget."""
    import torch as th

    def build():
        env = make_vec_env(CoinShareEnv, n_envs=2, seed=1)
        return RLHG.from_pretrained(pi0, env, seed=0, primitive_value_timesteps=512, task_retention=0.95), env

    straight, resumed = straight_and_resumed(build, 3 * 128, tmp_path / "half.zip")
    assert straight.task_budget.updates == 6
    assert resumed.task_budget == straight.task_budget and resumed.alpha == straight.alpha
    for name, value in straight.policy.state_dict().items():
        th.testing.assert_close(resumed.policy.state_dict()[name], value, rtol=0, atol=0, msg=name)


def test_hre_measures_the_reference_in_a_warm_up_with_the_frozen_policy():
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = HRE("MlpPolicy", env, seed=0, task_retention=0.95, task_reference_timesteps=200, **FAST_PPO)
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model._stage_one_before_learn(progress_bar=False)
    assert model.task_budget.reference > 0 and model.num_timesteps == 0
    assert all((before[k] == v).all() for k, v in model.policy.state_dict().items()), "the warm-up trains nothing"
    model.learn(256)
    assert model.task_budget.updates == 2


def test_no_episode_to_measure_the_reference_on_is_a_clear_error_and_the_policy_is_unchanged():
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = HRE("MlpPolicy", env, seed=0, task_retention=0.95, task_reference_timesteps=4, **FAST_PPO)
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    with pytest.raises(RuntimeError, match="no human-present episode ended in the warm-up"):
        model.learn(128)
    assert all((before[k] == v).all() for k, v in model.policy.state_dict().items())
    assert model.alpha == 0.0 and model.task_budget.reference is None


def test_agent_only_episodes_are_not_the_reference(pi0):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=1, env_kwargs={"beta": 0.0})
    model = RLHG.from_pretrained(pi0, env, seed=0, task_retention=0.95, human_advantage="hre")
    with pytest.raises(RuntimeError, match="no human-present episode"):
        model.learn(128)


def test_learn_says_where_the_budget_stands(pi0, capsys, tmp_path):
    from stable_baselines3.common.logger import configure

    # retention about 1 against a budget of 0.5: after two rollouts the task has clear room left
    model = budget_model(pi0, task_retention=0.5, verbose=1)
    model.set_logger(configure(str(tmp_path), ["stdout", "csv"]))
    model.learn(2 * model.n_steps * model.n_envs)
    assert model.task_budget.verdict() == "unspent"
    with open(tmp_path / "progress.csv") as progress:
        logged = [float(v) for row in csv.DictReader(progress) if (v := row["human/task_retention_se"])]
    assert logged[-1] == pytest.approx(model.task_budget.smoothed_variance**0.5)
    printed = capsys.readouterr().out
    assert "Task budget 0.5 unspent: smoothed retention" in printed and "train longer" in printed
    quiet = budget_model(pi0, task_retention=0.5)
    quiet.learn(quiet.n_steps * quiet.n_envs)
    assert "Task budget" not in capsys.readouterr().out, "verbose=0 prints nothing"


def test_the_recurrent_classes_take_a_budget():
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = RecurrentHRE(
        "MlpLstmPolicy", env, seed=0, task_retention=0.9, task_reference=1.0, n_steps=32, batch_size=64, n_epochs=1
    )
    model.learn(128)
    assert model.task_budget.updates == 2 and model.alpha > 0.0
    assert model.stage is Stage.ENHANCE


@pytest.mark.parametrize("value", [0.0, -0.1, 1.5, math.nan, "most"])
def test_a_bad_task_retention_is_a_clear_error(value):
    with pytest.raises(ValueError, match="task_retention"):
        RLHG("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=1), task_retention=value)


def test_a_budget_and_a_fixed_alpha_together_are_a_clear_error():
    with pytest.raises(ValueError, match=r"alpha=1\.0 and task_retention=0\.95 were both given"):
        RLHG("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=1), alpha=1.0, task_retention=0.95)


def test_budget_settings_without_a_budget_are_a_clear_error():
    with pytest.raises(ValueError, match="give task_retention too"):
        RLHG("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=1), task_reference=5.0)


def test_without_a_budget_alpha_is_the_default_and_fixed(pi0):
    model = budget_model(pi0)
    assert model.task_budget is None and model.alpha == 2.0
    model.learn(256)
    assert model.alpha == 2.0
