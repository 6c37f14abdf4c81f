"""The deployment gate: human enhancement on where pi_0's task value is safe, off where it says danger."""

import numpy as np
import pytest
from stable_baselines3 import PPO

from sb3_rlhg import CoinShareEnv
from wrappers.gate import AdaptiveTaskGate


@pytest.fixture(scope="module")
def pi0():
    return PPO("MlpPolicy", CoinShareEnv(), seed=0, n_steps=64, batch_size=64).learn(64)  # observes [t, reachable]


def test_gate_follows_the_pretrained_task_value(pi0):
    env = CoinShareEnv(task_gate=True)
    probe = AdaptiveTaskGate(env, pi0, danger_value=0.0)
    values = [probe.task_value(np.array([t / 10, r, 1.0], dtype=np.float32)) for t in range(10) for r in (0.0, 1.0)]
    threshold = float(np.median(values))
    gated = AdaptiveTaskGate(env, pi0, danger_value=threshold)
    flags, seen_values = [], []
    obs, _ = gated.reset(seed=0)
    for _ in range(60):
        flags.append(obs[-1])
        seen_values.append(gated.last_task_value)
        obs, _, terminated, truncated, _ = gated.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = gated.reset()
    flags, seen_values = np.array(flags), np.array(seen_values)
    np.testing.assert_array_equal(flags, (seen_values >= threshold).astype(np.float32))
    assert 0 < flags.mean() < 1  # both modes happen


def test_gate_stays_off_without_a_human(pi0):
    env = CoinShareEnv(task_gate=True, beta=0.0)
    gated = AdaptiveTaskGate(env, pi0, danger_value=-1e9)  # never in danger
    obs, _ = gated.reset(seed=1)
    assert obs[-1] == 0.0


def test_gate_rejects_mismatched_policies(pi0):
    with pytest.raises(ValueError, match="observes 3 entries; expected 2"):
        AdaptiveTaskGate(CoinShareEnv(task_gate=False), PPO("MlpPolicy", CoinShareEnv(task_gate=True)), 0.0)
    with pytest.raises(TypeError, match="actor-critic"):
        AdaptiveTaskGate(CoinShareEnv(task_gate=True), object(), 0.0)


def test_readme_example_on_kaz():
    """The README's example: the gate follows pi_0's task value on a real game."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import PPO

    import wrappers

    pi0 = PPO("MlpPolicy", gym.make("rlhg/KAZ-v0", partner="novice"), seed=0)
    base = gym.make("rlhg/KAZ-v0", partner="novice", task_gate=True)
    obs, _ = wrappers.AdaptiveTaskGate(base, pi0, danger_value=-1e9).reset(seed=0)
    assert obs[-1] == 1.0  # never in danger: the human is enhanced
    env = wrappers.AdaptiveTaskGate(gym.make("rlhg/KAZ-v0", partner="novice", task_gate=True), pi0, danger_value=1e9)
    obs, _ = env.reset(seed=0)
    assert obs[-1] == 0.0 and np.isfinite(env.last_task_value)  # always in danger: play for the task
