"""The multi-AI showcase: a human archer and three AI archers in KAZ, through SuperSuit, trained by RLHG."""

import numpy as np
from stable_baselines3 import PPO

from sb3_rlhg import RLHG
from wrappers.vec import make_team_vec_env


def test_kaz_team_trains_with_rlhg():
    env = make_team_vec_env("kaz", n_envs=2, seed=0, partner="novice", num_archers=4, max_cycles=200)
    assert env.num_envs == 2 * 3  # three AI archers per copy, one slot each
    assert env.get_attr("n_human_goals") == [1] * 6
    env.reset()
    for _ in range(20):
        _, _, _, infos = env.step(np.array([env.action_space.sample() for _ in range(6)]))
        per_copy = [np.concatenate([infos[3 * c + k]["human_reward"] for k in range(3)]) for c in range(2)]
        for rewards in per_copy:  # the human's reward is the same on every AI slot of a copy
            assert (rewards == rewards[0]).all()
    pretrained = PPO("MlpPolicy", env, n_steps=32, batch_size=96, seed=0).learn(192)
    model = RLHG.from_pretrained(pretrained, env, primitive_value_timesteps=192, seed=0).learn(192)
    assert model.primitive_value_fitted and model.rollout_buffer.human_rewards.shape == (32, 6, 1)
