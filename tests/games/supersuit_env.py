"""A scripted ParallelEnv with known streams, and plain SuperSuit beside our adapter, for the adapter tests."""

from pathlib import Path
from typing import Any

import numpy as np
import supersuit as ss
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

from wrappers.vec import make_vec_env

HUMAN_GOALS = 2


class ScriptedParallelEnv(ParallelEnv):
    """
    A tiny ParallelEnv whose ends are set exactly.

    Observation of agent ``i`` at step ``t``: ``[t, i, episode_id, last action]``; ``episode_id`` is drawn
    from the env's RNG at reset (it shows seeding). Reward ``(i + 1) * (1 + action)``. Infos carry
    ``human_reward = [t, 1]`` (reset infos carry zeros, as the partner embedding's may) and ``agent``.

    :param n_agents: number of agents
    :param episode_len: the episode ends after this many steps
    :param end: "truncation" or "termination": how the episode ends for agents still in it
    :param leave_at: agent -> step at which that agent terminates on its own (needs black death)
    :param render_mode: None or "rgb_array" (frames filled with a value from ``episode_id``)
    :param empty_infos: return empty info dicts
    :param close_marker: file created when ``close`` is called
    """

    metadata = {"name": "scripted_v0", "render_modes": ["rgb_array"]}

    def __init__(
        self,
        n_agents: int = 2,
        episode_len: int = 4,
        end: str = "truncation",
        leave_at: dict[str, int] | None = None,
        render_mode: str | None = None,
        empty_infos: bool = False,
        close_marker: str | None = None,
    ):
        self.possible_agents = [f"agent_{i}" for i in range(n_agents)]
        self.agents = []
        self.episode_len = episode_len
        self.end = end
        self.leave_at = leave_at or {}
        self.render_mode = render_mode
        self.empty_infos = empty_infos
        self.close_marker = close_marker
        self.np_random = np.random.default_rng()
        self.last_options: dict | None = None

    def observation_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-np.inf, np.inf, (4,), np.float32)

    def action_space(self, agent: str) -> spaces.Discrete:
        return spaces.Discrete(3)

    def _obs(self, agent: str, action: int = 0) -> np.ndarray:
        return np.array([self.t, self.possible_agents.index(agent), self.episode_id, action], dtype=np.float32)

    def _info(self, agent: str, human_reward: np.ndarray) -> dict[str, Any]:
        return {} if self.empty_infos else {"human_reward": human_reward, "agent": agent}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self.last_options = options
        self.episode_id = float(self.np_random.random())
        self.t = 0
        self.agents = self.possible_agents[:]
        zeros = np.zeros(HUMAN_GOALS, dtype=np.float32)
        infos = {agent: {**self._info(agent, zeros), "reset_marker": True} for agent in self.agents}
        if self.empty_infos:
            infos = {agent: {} for agent in self.agents}
        return {agent: self._obs(agent) for agent in self.agents}, infos

    def step(self, actions: dict) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:  # SuperSuit's black_death_v3 steps the env once more after it is over
            return {}, {}, {}, {}, {}
        self.t += 1
        at_end = self.t >= self.episode_len
        human_reward = np.array([self.t, 1.0], dtype=np.float32)
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for agent in self.agents:
            action = int(actions[agent])
            leaves = self.leave_at.get(agent) == self.t
            obs[agent] = self._obs(agent, action)
            rewards[agent] = float((self.possible_agents.index(agent) + 1) * (1 + action))
            terms[agent] = leaves or (at_end and self.end == "termination")
            truncs[agent] = not leaves and at_end and self.end == "truncation"
            infos[agent] = self._info(agent, human_reward)
        self.agents = [agent for agent in self.agents if not (terms[agent] or truncs[agent])]
        return obs, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | None:
        if self.render_mode == "rgb_array":
            return np.full((2, 3, 3), int(self.episode_id * 255), dtype=np.uint8)
        return None

    def close(self) -> None:
        if self.close_marker:
            Path(self.close_marker).touch()


def supersuit_sb3(n_envs: int = 2, num_cpus: int = 0, black_death: bool = False, base_class="stable_baselines3", **kwargs):
    """Plain SuperSuit, as its docs show it."""
    env = ScriptedParallelEnv(**kwargs)
    if black_death:
        env = ss.black_death_v3(env)
    return ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), n_envs, num_cpus=num_cpus, base_class=base_class)


def ours(n_envs: int = 2, black_death: bool = False, monitor: bool = False, seed: int | None = 0, **kwargs):
    return make_vec_env(ScriptedParallelEnv, n_envs, seed=seed, env_kwargs=kwargs, black_death=black_death, monitor=monitor)


def zeros_action(venv) -> np.ndarray:
    return np.zeros(venv.num_envs, dtype=np.int64)


def run(venv, n_steps: int, actions=None) -> list[tuple]:
    """Step ``n_steps`` times; return the (obs, rewards, dones, infos) of each step."""
    actions = zeros_action(venv) if actions is None else actions
    return [venv.step(actions) for _ in range(n_steps)]
