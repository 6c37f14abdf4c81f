"""Stage I recovers the closed-form primitive value; Stage II's gain does what the paper says."""

import numpy as np
import pytest
from helpers import policy_probs
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import RLHG, CoinShareEnv
from sb3_rlhg.envs import HELP, LEAVE, TAKE
from sb3_rlhg.evaluation import evaluate_human_gain


@pytest.mark.trains
def test_stage_one_converges_to_the_closed_form_primitive_value():
    env = make_vec_env(CoinShareEnv, n_envs=4, seed=0)
    model = RLHG(
        "MlpPolicy",
        env,
        seed=0,
        n_steps=1024,
        batch_size=512,
        human_gamma=0.9,
        human_gae_lambda=0.5,
        human_learning_rate=2e-3,
        primitive_value_epochs=4,
    )
    policy_before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    # The exact human value of all 20 states under this (untrained, stochastic) policy.
    obs, exact = CoinShareEnv().human_values(lambda o: policy_probs(model, o), gamma=0.9)
    errors = []
    for round_index in range(9):
        if round_index == 6:  # anneal, to average out the noise of the sampled returns
            model.human_value.optimizer.param_groups[0]["lr"] = 3e-4
        model.estimate_primitive_value(8192)
        fitted = model._human_estimates(obs)[0][:, 0]
        errors.append(np.abs(fitted - exact))
    assert model.primitive_value_fitted
    for name, value in model.policy.state_dict().items():  # the policy is frozen in Stage I
        assert (value == policy_before[name]).all(), name
    assert exact.min() > 1.0 and exact.max() > 7.0
    # From errors of several units down to a few percent of the values.
    assert errors[0].mean() > 1.0
    assert errors[-1].mean() < 0.1 and errors[-1].max() < 0.3, [e.mean() for e in errors]
    assert model.primitive_value_explained_variance > 0.3


@pytest.mark.trains
def test_gain_leaves_the_coin_when_the_human_can_take_it_and_helps_when_it_cannot():
    """The spec's behavioural property, on one seed (several seeds: scripts/benchmark_learning.py)."""
    hyperparameters = {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 1e-3}
    env = make_vec_env(CoinShareEnv, n_envs=4, seed=0)
    pretrained = PPO("MlpPolicy", env, seed=0, **hyperparameters).learn(40_000)
    model = RLHG.from_pretrained(pretrained, env, seed=0, primitive_value_timesteps=10_000).learn(80_000)

    obs, _ = CoinShareEnv().human_values(lambda o: np.full((len(o), 3), 1 / 3), 0.99)
    reachable = obs[:, 1] == 1.0
    before, after = policy_probs(pretrained, obs), policy_probs(model, obs)
    # The self-centred agent takes the coins (TAKE beats LEAVE by only 1 - catch_prob, so not in every round).
    assert before[:, TAKE].mean() > 0.9 and before[~reachable, TAKE].min() > 0.9, before
    assert after[reachable, LEAVE].mean() > 0.9, after  # RLHG leaves them to the human when it can reach them
    assert after[~reachable, HELP].mean() > 0.9, after  # and helps when it cannot

    evaluation_env = make_vec_env(CoinShareEnv, n_envs=4, seed=1000)
    base = evaluate_human_gain(pretrained, evaluation_env, 200)
    ours = evaluate_human_gain(model, evaluation_env, 200)
    assert ours.task.mean() >= 0.93 * base.task.mean()  # the ideal human-centred policy keeps 0.97 of it
    assert ours.human.mean() >= 1.5 * base.human.mean()  # and more than doubles the human's


def test_warm_start_copies_the_primitive_value_into_the_human_critic_and_only_when_asked():
    obs = CoinShareEnv().human_values(lambda o: np.full((len(o), 3), 1 / 3), gamma=0.9)[0]
    estimates = {}
    for warm in (False, True):
        env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
        model = RLHG("MlpPolicy", env, seed=0, n_steps=64, batch_size=64, warm_start_human_critic=warm)
        model.estimate_primitive_value(256)
        primitive, _, critic = model._human_estimates(obs)
        estimates[warm] = (primitive, critic)
        # Stage II then trains V_H from there: it is a copy, not shared parameters.
        model.learn(128)
        assert not np.allclose(model._human_estimates(obs)[2], critic)
        assert np.allclose(model._human_estimates(obs)[0], primitive)  # V_phi stays frozen
    cold_primitive, cold_critic = estimates[False]
    warm_primitive, warm_critic = estimates[True]
    np.testing.assert_allclose(warm_critic, warm_primitive, rtol=0, atol=1e-6)
    assert np.abs(cold_critic - cold_primitive).max() > 0.1  # an untrained V_H is nowhere near V_phi
