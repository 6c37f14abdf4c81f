"""What SB3 users rely on keeps working: loggers with the human/ keys, TensorBoard, progress bars; real games train."""

import csv

import gymnasium as gym
import numpy as np
import pytest
from helpers import FAST_PPO
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import VecNormalize

from sb3_rlhg import HRE, RLHG, CoinShareEnv


def test_csv_log_has_the_human_keys(tmp_path):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    pretrained = PPO("MlpPolicy", env, seed=0, **FAST_PPO)
    model = RLHG.from_pretrained(pretrained, env, primitive_value_timesteps=256)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(512)
    with open(tmp_path / "progress.csv") as file:
        rows = list(csv.DictReader(file))
    keys = set(rows[-1])
    for key in (
        "human/ep_return_mean",
        "human/return_mean",
        "human/gain_mean",
        "human/positive_gain_fraction",
        "human/gain_loss",
        "human/critic_loss",
        "human/primitive_value_explained_variance",
        "human/primitive_value_loss",
        "human/value_explained_variance",
        "human/gain_value_mean",
    ):
        assert key in keys, key
    last = rows[-1]
    assert 0.0 <= float(last["human/positive_gain_fraction"]) <= 1.0
    assert float(last["human/ep_return_mean"]) > 0


def test_tensorboard_and_progress_bar(tmp_path):
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = RLHG.from_pretrained(
        PPO("MlpPolicy", env, **FAST_PPO), env, primitive_value_timesteps=128, tensorboard_log=str(tmp_path)
    )
    model.learn(256, progress_bar=True)
    runs = sorted(path.name for path in tmp_path.iterdir())
    assert runs == ["RLHG_1", "RLHG_primitive_value_1"], runs  # Stage I and Stage II, each its own run
    for run in runs:
        assert list((tmp_path / run).glob("events.out.tfevents.*")), run


def test_callbacks_see_every_step_and_vecnormalize_works():
    class Count(BaseCallback):
        calls = 0

        def _on_step(self) -> bool:
            Count.calls += 1
            return True

    env = VecNormalize(make_vec_env(CoinShareEnv, n_envs=2, seed=0))
    model = HRE("MlpPolicy", env, **FAST_PPO).learn(256, callback=Count())
    assert Count.calls == 256 // 2
    assert model.get_vec_normalize_env() is env
    assert np.isfinite(model.rollout_buffer.human_returns).all()


@pytest.mark.parametrize("env_id", ["rlhg/KAZ-v0", "rlhg/Tag-v0", "rlhg/Spread-v0"])
def test_registered_games_train_with_ppo_and_rlhg(env_id):
    import wrappers  # noqa: F401  (registers the ids)

    env = make_vec_env(env_id, n_envs=2, seed=0, env_kwargs={"partner": "novice"})
    assert isinstance(gym.make(env_id).unwrapped, wrappers.SingleAIEnv)
    pretrained = PPO("MlpPolicy", env, seed=0, **FAST_PPO).learn(256)
    model = RLHG.from_pretrained(pretrained, env, primitive_value_timesteps=256).learn(256)
    assert model.primitive_value_fitted and model.n_human_goals == 1 and model.beta == 1.0
    assert model.rollout_buffer.human_rewards.shape == (64, 2, 1)
    assert np.isfinite(model.rollout_buffer.human_returns).all()
    if env_id != "rlhg/KAZ-v0":  # Tag (100 steps) and Spread (25) finish episodes within the run
        assert len(model.human_ep_info_buffer) > 0 and len(model.ep_info_buffer) > 0


def test_agent_only_episodes_log_their_task_return(tmp_path):
    env = make_vec_env(lambda: CoinShareEnv(beta=0.5, task_gate=True), n_envs=2, seed=0)
    model = HRE("MlpPolicy", env, seed=0, **FAST_PPO)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(512)
    with open(tmp_path / "progress.csv") as file:
        rows = list(csv.DictReader(file))
    values = [float(row["human/agent_only_task_return"]) for row in rows if row.get("human/agent_only_task_return")]
    assert values and all(np.isfinite(values))
    assert len(model.agent_only_ep_info_buffer) > 0 and len(model.human_ep_info_buffer) > 0


def test_human_critics_are_fitted_in_minibatches_by_default():
    model = RLHG("MlpPolicy", make_vec_env(CoinShareEnv, n_envs=2, seed=0), batch_size=32, n_steps=64)
    assert model.human_batch_size == 32 and model.human_n_epochs == model.n_epochs and model.warm_start_human_critic


@pytest.mark.parametrize("human_batch_size, steps, draws", [(None, 8, False), (64, 4, True)])
def test_human_critics_step_on_ppos_minibatches_when_the_sizes_match(human_batch_size, steps, draws):
    """Same sizes: V_H takes one step per PPO minibatch, on PPO's indices, drawing nothing; else its own shuffled batches."""
    env = make_vec_env(CoinShareEnv, n_envs=2, seed=0)
    model = HRE("MlpPolicy", env, seed=0, n_steps=64, batch_size=32, n_epochs=2, human_batch_size=human_batch_size)
    rng_state = model._human_rng.bit_generator.state
    model.learn(128)  # one rollout of 128 samples
    critic_weight = next(model.human_value.human_critic.parameters())
    assert int(model.human_value.optimizer.state[critic_weight]["step"]) == steps
    assert (model._human_rng.bit_generator.state != rng_state) is draws
