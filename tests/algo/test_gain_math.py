"""The RLHG equations against plain NumPy references, on random rollouts with episode ends and truncations."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import RLHG, CoinShareEnv, gain
from sb3_rlhg.buffers import RLHGRolloutBuffer


def reference_lambda_returns(rewards, values, episode_starts, last_values, last_dones, gamma, lam):
    """The forward-view recursion G_t = r_t + gamma (1 - done_t) [(1 - lam) V_{t+1} + lam G_{t+1}], one env at a time."""
    n_steps, n_envs = rewards.shape[:2]
    returns = np.zeros_like(rewards, dtype=np.float64)
    for env in range(n_envs):
        for t in reversed(range(n_steps)):
            if t == n_steps - 1:
                done, next_value, next_return = last_dones[env], last_values[env], last_values[env]
            else:
                done, next_value, next_return = episode_starts[t + 1, env], values[t + 1, env], returns[t + 1, env]
            returns[t, env] = rewards[t, env] + gamma * (1 - done) * ((1 - lam) * next_value + lam * next_return)
    return returns


def record_steps(env) -> list:
    """Make ``env.step`` also append each ``(obs, rewards, dones, infos)`` it returns to the returned list."""
    steps = []
    original_step = env.step

    def recording_step(actions):
        result = original_step(actions)
        steps.append(result)
        return result

    env.step = recording_step
    return steps


@st.composite
def rollouts(draw):
    n_steps = draw(st.integers(1, 12))
    n_envs = draw(st.integers(1, 3))
    n_goals = draw(st.integers(1, 3))
    floats = st.floats(-5, 5, allow_nan=False, width=32)
    per_goal = (n_steps, n_envs, n_goals)
    return {
        "rewards": draw(arrays(np.float32, per_goal, elements=floats)),
        "values": draw(arrays(np.float32, per_goal, elements=floats)),
        "episode_starts": draw(arrays(np.float32, (n_steps, n_envs), elements=st.sampled_from([0.0, 1.0]))),
        "last_values": draw(arrays(np.float32, (n_envs, n_goals), elements=floats)),
        "last_dones": draw(arrays(np.float32, (n_envs,), elements=st.sampled_from([0.0, 1.0]))),
        "gamma": draw(st.floats(0.5, 1.0)),
        "lam": draw(st.floats(0.0, 1.0)),
    }


@settings(max_examples=200, deadline=None)
@given(rollouts())
def test_lambda_returns_match_forward_view_reference(r):
    _, returns = gain.lambda_returns(
        r["rewards"], r["values"], r["episode_starts"], r["last_values"], r["last_dones"], r["gamma"], r["lam"]
    )
    expected = reference_lambda_returns(
        r["rewards"], r["values"], r["episode_starts"], r["last_values"], r["last_dones"], r["gamma"], r["lam"]
    )
    np.testing.assert_allclose(returns, expected, rtol=1e-4, atol=1e-3)


@settings(max_examples=50, deadline=None)
@given(rollouts())
def test_one_goal_lambda_returns_equal_sb3_task_gae(r):
    n_steps, n_envs = r["rewards"].shape[:2]
    buffer = RolloutBuffer(
        n_steps,
        gym.spaces.Box(-1, 1, (1,)),
        gym.spaces.Discrete(2),
        "cpu",
        gae_lambda=r["lam"],
        gamma=r["gamma"],
        n_envs=n_envs,
    )
    buffer.rewards = r["rewards"][..., 0].copy()
    buffer.values = r["values"][..., 0].copy()
    buffer.episode_starts = r["episode_starts"].copy()
    buffer.compute_returns_and_advantage(th.as_tensor(r["last_values"][:, 0]), r["last_dones"])
    advantages, returns = gain.lambda_returns(
        r["rewards"][..., :1],
        r["values"][..., :1],
        r["episode_starts"],
        r["last_values"][:, :1],
        r["last_dones"],
        r["gamma"],
        r["lam"],
    )
    np.testing.assert_allclose(advantages[..., 0], buffer.advantages, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(returns[..., 0], buffer.returns, rtol=1e-5, atol=1e-5)


@settings(max_examples=200, deadline=None)
@given(
    rollouts(),
    st.sampled_from(gain.HUMAN_ADVANTAGES),
    st.floats(0, 4),
)
def test_gain_mask_advantages_and_combination_match_reference(r, mode, alpha):
    rng = np.random.default_rng(0)
    human_returns, human_values = r["rewards"], r["values"]
    n_steps, n_envs, n_goals = human_returns.shape
    primitive = rng.normal(size=human_returns.shape).astype(np.float32)
    gain_values = np.abs(rng.normal(size=human_returns.shape)).astype(np.float32)
    present = rng.integers(0, 2, size=(n_steps, n_envs)).astype(np.float32)
    task_adv = rng.normal(size=(n_steps, n_envs)).astype(np.float32)
    weights = rng.uniform(0, 2, size=n_goals).astype(np.float32)

    gains = gain.human_gain(human_returns, primitive)
    mask = gain.gain_loss_mask(gains, present)
    human_adv = gain.human_centred_advantage(mode, human_returns, human_values, gains, gain_values)
    combined = gain.combined_advantage(task_adv, human_adv, weights, alpha, present)

    # Element by element, as the spec words it.
    for t in range(n_steps):
        for e in range(n_envs):
            weighted = 0.0
            for k in range(n_goals):
                delta = float(human_returns[t, e, k]) - float(primitive[t, e, k])
                assert np.isclose(gains[t, e, k], delta, atol=1e-5)
                assert mask[t, e, k] == float(delta > 0 and present[t, e] == 1)
                if mode == "gain":
                    expected = delta - gain_values[t, e, k]
                elif mode == "positive_gain":
                    expected = (delta - gain_values[t, e, k]) if delta > 0 else 0.0
                else:
                    expected = human_returns[t, e, k] - human_values[t, e, k]
                assert np.isclose(human_adv[t, e, k], expected, atol=1e-5)
                weighted += weights[k] * expected
            expected_combined = task_adv[t, e] + (alpha * weighted if present[t, e] else 0.0)
            assert np.isclose(combined[t, e], expected_combined, rtol=1e-4, atol=1e-4)


def test_rollout_buffer_bootstraps_truncated_human_returns_with_v_h():
    """End to end through collect_rollouts: truncations add gamma_H * V_H(terminal obs) to the human reward."""
    env = make_vec_env(lambda: gym.wrappers.TimeLimit(CoinShareEnv(n_rounds=10), max_episode_steps=3), n_envs=2, seed=3)
    model = RLHG("MlpPolicy", env, human_advantage="hre", alpha=1.0, n_steps=16, batch_size=32, seed=0, human_gamma=0.9)
    model._setup_learn(32, None)
    callback = model._init_callback(None)
    raw_steps = record_steps(env)  # the raw human rewards and truncations as the env reports them
    model.collect_rollouts(env, callback, model.rollout_buffer, n_rollout_steps=16)
    buffer: RLHGRolloutBuffer = model.rollout_buffer

    n_truncated = 0
    for step, (_, _, dones, infos) in enumerate(raw_steps):
        for idx, info in enumerate(infos):
            expected = info["human_reward"].astype(np.float64)
            if dones[idx] and info.get("TimeLimit.truncated", False):
                n_truncated += 1
                terminal = th.as_tensor(info["terminal_observation"][None])
                with th.no_grad():
                    expected = expected + 0.9 * model.human_value.human_value(terminal).numpy()[0]
            np.testing.assert_allclose(buffer.human_rewards[step, idx], expected, rtol=1e-5, atol=1e-5)
    assert n_truncated >= 8

    with th.no_grad():
        last_values = model.human_value.human_value(th.as_tensor(raw_steps[-1][0])).numpy()
    last_dones = raw_steps[-1][2].astype(np.float32)
    expected_returns = reference_lambda_returns(
        buffer.human_rewards, buffer.human_values, buffer.episode_starts, last_values, last_dones, 0.9, model.human_gae_lambda
    )
    np.testing.assert_allclose(buffer.human_returns, expected_returns, rtol=1e-4, atol=1e-4)
    # HRE: A_H = G^H - V_H, added to the task advantage with weight alpha.
    np.testing.assert_allclose(
        buffer.advantages, buffer.task_advantages + (buffer.human_returns - buffer.human_values)[..., 0], rtol=1e-4, atol=1e-4
    )
    # The task critic's target stays the task return.
    np.testing.assert_allclose(buffer.returns, buffer.task_advantages + buffer.values, rtol=1e-5, atol=1e-5)


def test_logged_human_episode_returns_match_the_infos():
    env = make_vec_env(lambda: CoinShareEnv(n_rounds=7, beta=0.6), n_envs=3, seed=5)
    model = RLHG("MlpPolicy", env, human_advantage="hre", n_steps=20, batch_size=60, seed=0)
    infos_seen = record_steps(env)
    model.learn(200)  # 4 rollouts of 20 steps, episodes of 7 crossing the rollout boundaries
    expected, running = [], np.zeros(3)
    for _, _, dones, infos in infos_seen:
        for idx, info in enumerate(infos):
            running[idx] += info["human_reward"][0]
            if dones[idx]:
                if info["human_present"]:
                    expected.append(running[idx])
                running[idx] = 0.0
    assert 0 < len(expected) < 3 * 80 // 7
    assert sorted(model.human_ep_info_buffer) == pytest.approx(sorted(expected))
