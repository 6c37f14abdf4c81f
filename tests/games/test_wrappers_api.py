"""API conformance of the game side: gymnasium registration, SB3's check_env, PettingZoo's parallel_api_test."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test
from stable_baselines3.common.env_checker import check_env

import wrappers
from wrappers import embed_partner

ENV_IDS = ["rlhg/KAZ-v0", "rlhg/Tag-v0", "rlhg/Spread-v0"]
# short episodes keep the suite fast; the settings are the games' own kwargs
FAST = {"rlhg/KAZ-v0": {"max_cycles": 60}, "rlhg/Tag-v0": {"max_cycles": 30}, "rlhg/Spread-v0": {"max_cycles": 25}}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_registered_and_check_env(env_id: str) -> None:
    assert env_id in gym.registry
    env = gym.make(env_id, **FAST[env_id])
    check_env(env.unwrapped, warn=True)
    check_env(env, warn=True)
    assert isinstance(env.observation_space, gym.spaces.Box)
    assert env.observation_space.dtype == np.float32
    assert len(env.observation_space.shape) == 1
    assert isinstance(env.action_space, gym.spaces.Discrete)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_check_env_agent_only_mix(env_id: str) -> None:
    env = gym.make(env_id, beta=0.5, filler="random", **FAST[env_id])
    check_env(env.unwrapped, warn=True)
    # gate on by default when beta < 1: one extra element in [0, 1]
    plain = gym.make(env_id, **FAST[env_id])
    assert env.observation_space.shape[0] == plain.observation_space.shape[0] + 1
    assert env.observation_space.low[-1] == 0.0 and env.observation_space.high[-1] == 1.0


@pytest.mark.parametrize("game", ["kaz", "tag", "spread"])
def test_parallel_api(game: str) -> None:
    env = embed_partner(game, "novice", max_cycles=40)
    parallel_api_test(env, num_cycles=200)


def test_parallel_api_three_agents() -> None:
    # Spread N=3: two AI seats; KAZ with 3 archers: two AI seats that can die independently
    parallel_api_test(embed_partner("spread", "expert", N=3, max_cycles=30), num_cycles=100)
    env = embed_partner("kaz", "random", num_archers=3, max_cycles=300)
    assert env.possible_agents == ["archer_1", "archer_2"]
    parallel_api_test(env, num_cycles=300)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_info_every_step_and_episode_end(env_id: str) -> None:
    env = gym.make(env_id, **FAST[env_id])
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        assert isinstance(info["human_reward"], np.ndarray)
        assert info["human_reward"].dtype == np.float32 and info["human_reward"].shape == (1,)
        assert info["human_present"] is True
        assert isinstance(reward, float)
        if terminated or truncated:
            break
    max_cycles = FAST[env_id]["max_cycles"]
    if steps == max_cycles:
        assert truncated and not terminated  # time limit
    else:
        assert terminated and not truncated  # game over (KAZ)
    assert steps <= max_cycles


def test_kaz_game_over_is_terminated() -> None:
    # a zombie reaching the bottom ends KAZ: with everyone idle that happens well before 900 cycles
    env = gym.make("rlhg/KAZ-v0", partner=wrappers.RandomPartner(gym.spaces.Discrete(6)))
    env.reset(seed=0)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(5)
        steps += 1
    assert terminated and not truncated and steps < 900
    assert "human_reward" in info


def test_task_gate_last_element() -> None:
    env = embed_partner("tag", "expert", beta=0.0, filler="random", task_gate=True, max_cycles=5)
    obs, infos = env.reset(seed=0)
    assert all(o[-1] == 0.0 for o in obs.values())
    assert not any(i["human_present"] for i in infos.values())
    env = embed_partner("tag", "expert", beta=1.0, task_gate=True, max_cycles=5)
    obs, _ = env.reset(seed=0)
    assert all(o[-1] == 1.0 for o in obs.values())
    # the rest of the observation is the game's own, flattened
    raw = env.game.env.unwrapped.observe("adversary_1")
    np.testing.assert_array_equal(obs["adversary_1"][:-1], raw.astype(np.float32))
    # explicit gate off with beta < 1
    env = embed_partner("tag", "expert", beta=0.5, filler="random", task_gate=False, max_cycles=5)
    assert env.observation_space("adversary_1").shape == (12,)


def test_make_kwargs_reach_the_game() -> None:
    env = gym.make("rlhg/Tag-v0", prey_max_speed=0.5, max_cycles=17, human_seat="adversary_1").unwrapped
    assert env.embedded.human_seat == "adversary_1" and env.seat == "adversary_0"
    world = env.embedded.game.env.unwrapped.world
    assert [a.max_speed for a in world.agents if not a.adversary] == [0.5]
    env.reset(seed=1)
    n = 0
    while True:
        _, _, term, trunc, _ = env.step(0)
        n += 1
        if term or trunc:
            break
    assert n == 17 and trunc


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_rgb_array(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array", **FAST[env_id])
    env.reset(seed=0)
    env.step(0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    env.close()


def test_embed_a_built_pettingzoo_env() -> None:
    from mpe2 import simple_tag_v4
    from pettingzoo.butterfly import knights_archers_zombies_v11

    env = embed_partner(simple_tag_v4.parallel_env(num_adversaries=3, num_obstacles=2, max_cycles=20), "expert")
    assert env.possible_agents == ["adversary_1", "adversary_2"] and env.max_cycles == 20
    assert env.observation_space("adversary_1").shape == (16,)
    parallel_api_test(env, num_cycles=30)
    kaz = knights_archers_zombies_v11.parallel_env(num_archers=2, num_knights=1, max_zombies=5)
    env = embed_partner(kaz, "expert")
    assert env.game.env is kaz and env.partner.max_zombies == 5
    assert env.possible_agents == ["archer_1", "knight_0"]
    with pytest.raises(ValueError, match="continuous_actions=False"):
        embed_partner(simple_tag_v4.parallel_env(continuous_actions=True))
    with pytest.raises(ValueError, match="obs_method='vector'"):
        embed_partner(knights_archers_zombies_v11.parallel_env(obs_method="vector-masked"))
