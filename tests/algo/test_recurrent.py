"""RecurrentRLHG and RecurrentHRE on sb3-contrib's RecurrentPPO: with alpha = 0 they train RecurrentPPO's policy
exactly; the human returns follow the episodes across sequences; zips round-trip with their LSTM states."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from helpers import assert_same_policy
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import CoinShareEnv, RecurrentHRE, RecurrentRLHG

FAST_LSTM = {
    "n_steps": 64,
    "batch_size": 32,
    "n_epochs": 2,
    "learning_rate": 3e-4,
    "policy_kwargs": {"lstm_hidden_size": 16, "net_arch": [16]},
}


def make_env(seed: int = 11, max_episode_steps: int | None = None):
    wrapper = None if max_episode_steps is None else gym.wrappers.TimeLimit
    kwargs = None if max_episode_steps is None else {"max_episode_steps": max_episode_steps}
    return make_vec_env(CoinShareEnv, n_envs=2, seed=seed, wrapper_class=wrapper, wrapper_kwargs=kwargs)


def train(algo, steps: int = 64 * 2 * 3, **kwargs):
    model = algo("MlpLstmPolicy", make_env(), seed=5, **FAST_LSTM, **kwargs)
    return model.learn(steps)


@pytest.mark.parametrize(
    "algo, kwargs",
    [
        (RecurrentRLHG, {"alpha": 0.0, "human_advantage": "hre"}),
        (RecurrentHRE, {"alpha": 0.0}),
        (RecurrentHRE, {"alpha": 0.0, "human_batch_size": 48, "human_n_epochs": 3}),
    ],
)
def test_alpha_zero_equals_recurrent_ppo(algo, kwargs):
    ppo = train(RecurrentPPO)
    ours = train(algo, **kwargs)
    assert ours._n_updates == ppo._n_updates == 6
    assert ours.human_value.optimizer.state, "the human value module was never updated"
    assert_same_policy(ppo, ours)
    np.testing.assert_array_equal(ppo.rollout_buffer.advantages, ours.rollout_buffer.advantages)


def test_alpha_changes_the_recurrent_policy():
    """The equality above is not vacuous: with alpha > 0 the same run diverges from RecurrentPPO."""
    ppo = train(RecurrentPPO)
    ours = train(RecurrentHRE, alpha=2.0)
    assert max((ppo.policy.state_dict()[k] - v).abs().max().item() for k, v in ours.policy.state_dict().items()) > 1e-4


@pytest.mark.parametrize("mode", ["gain", "positive_gain", "hre"])
def test_from_pretrained_with_alpha_zero_continues_recurrent_ppo_exactly(tmp_path, mode):
    """From pi_0's RecurrentPPO zip, alpha = 0 ends where RecurrentPPO.load(zip) continued does, in every mode: Stage I
    leaves no trace on the policy, its optimiser or the RNG stream."""
    pi0 = RecurrentPPO("MlpLstmPolicy", make_env(0), seed=0, **FAST_LSTM).learn(256)
    pi0.save(tmp_path / "pi0.zip")
    continued = RecurrentPPO.load(tmp_path / "pi0.zip", env=make_env(), seed=5)
    continued.learn(64 * 2 * 3)
    ours = RecurrentRLHG.from_pretrained(
        tmp_path / "pi0.zip", make_env(), seed=5, alpha=0.0, human_advantage=mode, primitive_value_timesteps=128
    )
    assert ours.policy.optimizer.state, "pi_0's optimiser state was not taken over"
    ours.learn(64 * 2 * 3)
    assert ours.primitive_value_fitted == (mode != "hre")
    assert_same_policy(continued, ours)
    for a, b in zip(continued.policy.optimizer.state.values(), ours.policy.optimizer.state.values(), strict=True):
        th.testing.assert_close(a["exp_avg"], b["exp_avg"], rtol=0, atol=1e-6)


def reference_lambda_returns(rewards, values, starts, last_values, last_dones, gamma, lam):
    """Per env, per episode, from the definition G_t = r_t + gamma * ((1 - lam) V_{t+1} + lam G_{t+1})."""
    n_steps, n_envs = rewards.shape[:2]
    returns = np.zeros_like(rewards, dtype=np.float64)
    for env in range(n_envs):
        following = last_values[env] if not last_dones[env] else None  # what comes after the last stored step
        next_return = following
        for t in reversed(range(n_steps)):
            if next_return is None:  # the episode ends at t
                returns[t, env] = rewards[t, env]
            else:
                next_value = last_values[env] if t == n_steps - 1 else values[t + 1, env]
                returns[t, env] = rewards[t, env] + gamma * ((1 - lam) * next_value + lam * next_return)
            next_return = None if starts[t, env] else returns[t, env]
    return returns


def test_human_returns_follow_episodes_across_sequences_as_the_task_returns_do():
    # episodes of at most 7 steps (truncated) or 10 rounds, in rollouts of 64 steps: ends fall inside sequences
    model = RecurrentHRE("MlpLstmPolicy", make_env(max_episode_steps=7), seed=3, alpha=1.0, **FAST_LSTM)
    model._setup_learn(64 * 2, None)
    buffer = model.rollout_buffer
    stored = {}
    model.collect_rollouts(model.env, model._init_callback(None), buffer, n_rollout_steps=64)
    starts = buffer.episode_starts.copy()
    assert starts[1:].sum() > 4, "episodes must start inside the rollout"
    with th.no_grad():
        last = model.human_value.human_value(th.as_tensor(model._last_obs)).numpy()
        last_task = (
            model.policy.predict_values(
                th.as_tensor(model._last_obs), model._last_lstm_states.vf, th.as_tensor(model._last_episode_starts).float()
            )
            .numpy()
            .ravel()
        )
    dones = model._last_episode_starts
    task = reference_lambda_returns(buffer.rewards, buffer.values, starts, last_task, dones, model.gamma, model.gae_lambda)
    np.testing.assert_allclose(buffer.returns, task, rtol=0, atol=1e-5)
    human = reference_lambda_returns(
        buffer.human_rewards[..., 0],
        buffer.human_values[..., 0],
        starts,
        last[:, 0],
        dones,
        model.human_gamma,
        model.human_gae_lambda,
    )
    np.testing.assert_allclose(buffer.human_returns[..., 0], human, rtol=0, atol=1e-5)
    stored.update(task=task, human=human, starts=starts, obs=buffer.observations.copy())
    # after sb3-contrib flattens for its sequences (env-major), every human target sits beside its own step
    list(buffer.get(32))
    env_major = lambda x: x.swapaxes(0, 1).reshape(-1, *x.shape[2:])  # noqa: E731
    np.testing.assert_array_equal(buffer.episode_starts.ravel(), env_major(stored["starts"]))
    np.testing.assert_array_equal(buffer.observations, env_major(stored["obs"]))
    np.testing.assert_allclose(buffer.returns.ravel(), env_major(stored["task"]), atol=1e-5)
    np.testing.assert_allclose(buffer.human_returns[:, 0], env_major(stored["human"]), atol=1e-5)
    assert buffer.human_present.shape == (128,)


def test_save_load_predict_with_states_gives_the_same_actions(tmp_path):
    model = train(RecurrentRLHG, steps=128, alpha=1.0, human_advantage="hre")
    model.save(tmp_path / "model.zip")
    loaded = RecurrentRLHG.load(tmp_path / "model.zip")
    assert (loaded.alpha, loaded.human_advantage) == (1.0, "hre")
    for name, tensor in model.human_value.state_dict().items():
        th.testing.assert_close(loaded.human_value.state_dict()[name], tensor, rtol=0, atol=0)
    env = CoinShareEnv()
    obs, _ = env.reset(seed=0)
    states = {"a": None, "b": None}
    start = np.ones(1, dtype=bool)
    for _ in range(25):
        a, states["a"] = model.predict(obs, state=states["a"], episode_start=start, deterministic=True)
        b, states["b"] = loaded.predict(obs, state=states["b"], episode_start=start, deterministic=True)
        assert a == b
        np.testing.assert_array_equal(states["a"][0], states["b"][0])
        obs, _, terminated, truncated, _ = env.step(a)
        start = np.array([terminated or truncated])
        if terminated or truncated:
            obs, _ = env.reset()


def test_from_pretrained_checks_the_lstm_layout_and_the_algorithm(tmp_path):
    RecurrentPPO("MlpLstmPolicy", make_env(0), seed=0, **FAST_LSTM).save(tmp_path / "lstm16.zip")
    with pytest.raises(ValueError, match="LSTM layout"):
        RecurrentRLHG.from_pretrained(tmp_path / "lstm16.zip", make_env(), policy_kwargs={"lstm_hidden_size": 8})
    PPO("MlpPolicy", make_env(0), seed=0, n_steps=64).save(tmp_path / "ff.zip")
    with pytest.raises(ValueError, match="no LSTM"):
        RecurrentRLHG.from_pretrained(tmp_path / "ff.zip", make_env(), policy="MlpLstmPolicy")
    with pytest.raises(TypeError, match="RecurrentPPO model"):
        RecurrentRLHG.from_pretrained(PPO.load(tmp_path / "ff.zip"), make_env())
    with pytest.raises(ValueError, match="dual_clip"):
        RecurrentRLHG("MlpLstmPolicy", make_env(), dual_clip=3.0)
