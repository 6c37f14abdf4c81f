"""The partially observable view (``observe_every``, ``rlhg/TagFlicker-v0``): a game where memory matters."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wrappers  # noqa: F401
from wrappers import SingleAIEnv


def test_tag_flicker_refreshes_the_view_every_third_step_with_a_fresh_flag():
    env = gym.make("rlhg/TagFlicker-v0", partner="novice")
    full = SingleAIEnv("tag", partner="novice")
    obs, _ = env.reset(seed=4)
    full_obs, _ = full.reset(seed=4)
    assert obs.shape == (full_obs.shape[0] + 1,) and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs, np.append(full_obs, 1.0))
    held = full_obs
    for t in range(1, 10):
        obs, _, _, _, info = env.step(1)
        full_obs, *_ = full.step(1)
        fresh = t % 3 == 0
        held = full_obs if fresh else held
        assert obs[-1] == float(fresh)
        np.testing.assert_array_equal(obs[:-1], held)  # the last fresh view, until the next
        assert fresh or not np.array_equal(obs[:-1], full_obs)  # the game moved on meanwhile
        assert "human_reward" in info  # the human's side is the full game's
    check_env(SingleAIEnv("tag", partner="novice", observe_every=3), skip_render_check=True)


@pytest.mark.parametrize("bad", [0, -1, 1.5, "3"])
def test_observe_every_must_be_a_whole_number_of_steps(bad):
    with pytest.raises(ValueError, match="observe_every"):
        SingleAIEnv("tag", partner="novice", observe_every=bad)


def test_observe_every_refuses_to_blank_the_task_gate():
    with pytest.raises(ValueError, match="task-gate flag"):
        SingleAIEnv("tag", partner="novice", beta=0.5, filler="novice", observe_every=3)
