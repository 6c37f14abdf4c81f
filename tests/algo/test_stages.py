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
        fitted = model._human_estimates(obs).primitive[:, 0]
        errors.append(np.abs(fitted - exact))
    assert model.primitive_value_fitted
    for name, value in model.policy.state_dict().items():  # the policy is frozen in Stage I
        assert (value == policy_before[name]).all(), name
    assert exact.min() > 1.0 and exact.max() > 7.0
    # From errors of several units down to a few percent of the values.
    assert errors[0].mean() > 1.0
    assert errors[-1].mean() < 0.1 and errors[-1].max() < 0.3, [e.mean() for e in errors]
    assert model.primitive_value_explained_variance > 0.3


#: The human critics' settings the mode comparison was measured with (the defaults before 2026-12-18). With the
#: defaults since (lr 1e-3, 10 Stage I epochs) positive_gain also left the coin 0.996 of the time on this seed
#: (docs/findings.md): the slow-down is a property of these settings, not shown for the new ones.
MEASURED_HUMAN_CRITICS = {"human_learning_rate": 3e-4, "primitive_value_epochs": None}


@pytest.mark.trains
def test_the_modes_that_share_an_expected_gradient_learn_alike_and_the_outcome_mask_slows_learning():
    """
    gain and hre differ by a state-only baseline, so they follow the same expected policy gradient; positive_gain's
    mask 1(Delta > 0) depends on the sampled outcome (here mostly the human's own coin, which no action changes), so
    it drops much of the signal that LEAVE beats TAKE (docs/theory.md). From the same pi_0 with the same seed, steps
    and human critics' settings: gain and hre both learn to leave the coin when the human can reach it and to help
    when it cannot, keep the task return and raise the human's; positive_gain still leaves far less often. Measured
    on 3 seeds (docs/findings.md): after 30k steps, LEAVE-when-reachable 0.97-0.99 for gain and hre, 0.53-0.74 for
    positive_gain.
    """
    hyperparameters = {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "learning_rate": 1e-3}
    obs, _ = CoinShareEnv().human_values(lambda o: np.full((len(o), 3), 1 / 3), 0.99)
    reachable = obs[:, 1] == 1.0
    # The start must be a self-centred agent that takes the coins. TAKE beats LEAVE by only 1 - catch_prob, so a
    # 40k-step PPO does not always get there, and which seed does depends on the CPU's float rounding
    # (docs/findings.md). Start from the first seed whose pi_0 does.
    for pi0_seed in range(5):
        env = make_vec_env(CoinShareEnv, n_envs=4, seed=pi0_seed)
        pretrained = PPO("MlpPolicy", env, seed=pi0_seed, **hyperparameters).learn(40_000)
        before = policy_probs(pretrained, obs)
        if before[reachable, LEAVE].mean() < 0.2 and before[~reachable, TAKE].min() > 0.9:
            break
    else:
        pytest.fail(f"no self-centred pi_0 in 5 seeds; the last one's action probabilities: {before}")

    evaluation_env = make_vec_env(CoinShareEnv, n_envs=4, seed=1000)
    base = evaluate_human_gain(pretrained, evaluation_env, 200)
    leave, help_ = {}, {}
    for mode in ("gain", "hre", "positive_gain"):
        env = make_vec_env(CoinShareEnv, n_envs=4, seed=0)
        model = RLHG.from_pretrained(
            pretrained, env, seed=0, human_advantage=mode, primitive_value_timesteps=10_000, **MEASURED_HUMAN_CRITICS
        )
        model.learn(30_000)
        probs = policy_probs(model, obs)
        leave[mode], help_[mode] = probs[reachable, LEAVE].mean(), probs[~reachable, HELP].mean()
        if mode != "positive_gain":
            ours = evaluate_human_gain(model, evaluation_env, 200)
            assert ours.task.mean() >= 0.93 * base.task.mean()  # the ideal human-centred policy keeps 0.97 of it
            assert ours.human.mean() >= 1.5 * base.human.mean()  # and more than doubles the human's
    assert min(leave["gain"], leave["hre"]) > 0.9 and min(help_["gain"], help_["hre"]) > 0.8, (leave, help_)
    assert abs(leave["gain"] - leave["hre"]) < 0.1, leave
    assert leave["positive_gain"] < min(leave["gain"], leave["hre"]) - 0.15, leave


def test_warm_start_copies_the_primitive_value_into_the_human_critic_and_only_when_asked():
    obs = CoinShareEnv().human_values(lambda o: np.full((len(o), 3), 1 / 3), gamma=0.9)[0]
    estimates = {}
    for warm in (False, True):
        env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
        model = RLHG("MlpPolicy", env, seed=0, n_steps=64, batch_size=64, warm_start_human_critic=warm)
        model.estimate_primitive_value(256)
        fitted = model._human_estimates(obs)
        primitive, critic = fitted.primitive, fitted.human
        estimates[warm] = (primitive, critic)
        # Stage II then trains V_H from there: it is a copy, not shared parameters.
        model.learn(128)
        assert not np.allclose(model._human_estimates(obs).human, critic)
        assert np.allclose(model._human_estimates(obs).primitive, primitive)  # V_phi stays frozen
    cold_primitive, cold_critic = estimates[False]
    warm_primitive, warm_critic = estimates[True]
    np.testing.assert_allclose(warm_critic, warm_primitive, rtol=0, atol=1e-6)
    assert np.abs(cold_critic - cold_primitive).max() > 0.1  # an untrained V_H is nowhere near V_phi


def test_stage_two_batches_carry_the_frozen_trunk_features_of_their_own_observations():
    """V_omega reads the V_phi trunk features computed once per rollout: in PPO's minibatches and in the human
    critics' own ones they are the features of the batch's own observations, as the frozen trunk gives them."""
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    for human_batch_size in (None, 48):  # PPO's minibatches, then the human critics' own
        model = RLHG("MlpPolicy", env, seed=0, n_steps=64, batch_size=32, human_batch_size=human_batch_size)
        model.estimate_primitive_value(256)
        model.learn(128)
        buffer = model.rollout_buffer
        batches = buffer.get(32) if human_batch_size is None else buffer.human_batches(48, np.random.default_rng(0))
        seen = 0
        for batch in batches:
            expected = model.human_value.primitive_features(batch.observations).detach().numpy()
            assert batch.primitive_features.shape == (len(expected), 64)
            np.testing.assert_allclose(batch.primitive_features.numpy(), expected, rtol=0, atol=1e-6)
            seen += len(expected)
        assert seen == 128
