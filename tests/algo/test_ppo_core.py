"""PPO core unchanged: with alpha = 0 and beta = 1, RLHG and HRE train the policy exactly as stock PPO."""

import numpy as np
import pytest
import torch as th
from helpers import FAST_PPO, assert_same_policy
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env

from sb3_rlhg import HRE, RLHG, CoinShareEnv, gain


def train(algo, **kwargs):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=11)
    model = algo("MlpPolicy", env, seed=5, **FAST_PPO, **kwargs)
    model.learn(64 * 2 * 4)  # four updates
    return model


@pytest.mark.parametrize(
    "algo, kwargs",
    [(RLHG, {"alpha": 0.0, "human_advantage": "hre"}), (HRE, {"alpha": 0.0}), (HRE, {"alpha": 0.0, "human_batch_size": 32})],
)
def test_alpha_zero_equals_stock_ppo(algo, kwargs):
    ppo = train(PPO)
    ours = train(algo, **kwargs)
    assert ours._n_updates == ppo._n_updates == 8
    # The human side really trained (its own optimiser), and still the policy is PPO's.
    assert ours.human_value.optimizer.state, "the human value module was never updated"
    assert_same_policy(ppo, ours)
    np.testing.assert_array_equal(ppo.rollout_buffer.advantages, ours.rollout_buffer.advantages)


def test_alpha_changes_the_policy():
    """The equality above is not vacuous: with alpha > 0 the same run diverges from PPO."""
    ppo = train(PPO)
    ours = train(HRE, alpha=2.0)
    differences = [(ppo.policy.state_dict()[k] - v).abs().max().item() for k, v in ours.policy.state_dict().items()]
    assert max(differences) > 1e-4


def test_dual_clip_surrogate():
    advantages = th.tensor([1.0, 1.0, -1.0, -1.0, -1.0, -0.5])
    ratio = th.tensor([0.5, 2.0, 0.5, 2.0, 10.0, 1.0])
    ppo = th.min(advantages * ratio, advantages * th.clamp(ratio, 0.8, 1.2))
    th.testing.assert_close(gain.clipped_surrogate(advantages, ratio, 0.2, None), ppo)
    dual = gain.clipped_surrogate(advantages, ratio, 0.2, 3.0)
    # Positive advantages and small ratios: PPO's objective; negative advantage with ratio 10: bounded by c * A.
    th.testing.assert_close(dual, th.tensor([0.5, 1.2, -0.8, -2.0, -3.0, -0.5]))


@pytest.mark.parametrize("mode", ["gain", "positive_gain", "hre"])
def test_from_pretrained_with_alpha_zero_continues_ppo_exactly(tmp_path, mode):
    """From pi_0's zip, RLHG with alpha = 0 ends where PPO.load(zip) continued for the same steps does, in every mode:
    the weights and optimiser state carry over, and Stage I leaves no trace (own RNG, the env seeded again)."""
    pi0 = PPO("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=2, seed=0), seed=0, **FAST_PPO).learn(256)
    pi0.save(tmp_path / "pi0.zip")

    continued = PPO.load(tmp_path / "pi0.zip", env=make_vec_env(CoinShareEnv, n_envs=2, seed=11), seed=5)
    continued.learn(64 * 2 * 3)
    ours = RLHG.from_pretrained(
        tmp_path / "pi0.zip",
        make_vec_env(CoinShareEnv, n_envs=2, seed=11),
        seed=5,
        alpha=0.0,
        human_advantage=mode,
        primitive_value_timesteps=128,
    )
    assert ours.policy.optimizer.state, "pi_0's optimiser state was not taken over"
    ours.learn(64 * 2 * 3)
    assert ours.primitive_value_fitted == (mode != "hre")
    assert_same_policy(continued, ours)
    for a, b in zip(continued.policy.optimizer.state.values(), ours.policy.optimizer.state.values(), strict=True):
        th.testing.assert_close(a["exp_avg"], b["exp_avg"], rtol=0, atol=1e-6)
