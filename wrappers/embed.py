"""Embed a partner in the human's seat of a PettingZoo game; expose the AI seats as a ParallelEnv.

Per step, every AI seat gets:

- reward: the task reward (team objective, see :mod:`wrappers.games`);
- ``info["human_reward"]``: np.float32 array (K,), what the human achieved of each goal this step;
- ``info["human_present"]``: False in agent-only episodes (the seat is played by the filler).

Observations of AI seats are flattened to float32; with the task gate on, a 0/1 flag
(1 = human present) is appended as the last element.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

from wrappers.games import Game
from wrappers.registration import game_from_env, make_game

_MAX_SEED = 2**31 - 1


def _flat_box(space: spaces.Space, gate: bool) -> spaces.Box:
    """Float32 flat Box for a seat's observation space (plus the gate element)."""
    flat = spaces.flatten_space(space)
    low = flat.low.astype(np.float32)
    high = flat.high.astype(np.float32)
    if gate:
        low, high = np.append(low, np.float32(0.0)), np.append(high, np.float32(1.0))
    return spaces.Box(low=low, high=high, dtype=np.float32)


class PartnerEmbeddedEnv(ParallelEnv):
    """A PettingZoo ParallelEnv over the AI seats of ``game``; a partner plays the human's seat.

    Each episode is human-agent with probability ``beta`` (drawn from the env's seeded rng) and
    otherwise agent-only: the ``filler`` plays the human's seat and ``human_present`` is False.
    ``human_reward`` is still computed in agent-only episodes (it is then what the filler achieved).

    :param game: a :class:`wrappers.games.Game`
    :param partner: a skill level (``"novice"``, ``"expert"``, ``"random"``) or a partner object
        (callable ``partner(obs, info) -> action`` with ``reset(seed)``)
    :param beta: probability that an episode is human-agent, in [0, 1]
    :param filler: who plays the human's seat in agent-only episodes (a level or a partner object,
        e.g. a :class:`wrappers.partners.PolicyPartner` of the frozen pretrained agent);
        required when ``beta < 1``
    :param human_seat: the human's seat (default: the game's, e.g. ``archer_0``)
    :param task_gate: append the 0/1 human-present flag to every AI observation
        (default: on iff ``beta < 1``)
    """

    def __init__(
        self,
        game: Game,
        partner: Any = "expert",
        beta: float = 1.0,
        filler: Any = None,
        human_seat: str | None = None,
        task_gate: bool | None = None,
    ) -> None:
        if not isinstance(beta, (int, float, np.floating)) or not 0.0 <= float(beta) <= 1.0:
            raise ValueError(f"beta={beta!r} is out of range: expected a probability in [0, 1]")
        self.game = game
        self._env = game.env
        seats = game.human_seats()
        human_seat = game.default_human_seat if human_seat is None else human_seat
        if human_seat not in seats:
            raise ValueError(f"Unknown human seat {human_seat!r} for game {game.name!r}: expected one of {list(seats)}")
        self.human_seat = human_seat
        self.beta = float(beta)
        if self.beta < 1.0 and filler is None:
            raise ValueError(
                f"beta={self.beta} < 1 needs a filler for agent-only episodes: pass filler= a partner object "
                "(e.g. PolicyPartner.load('pretrained_agent.zip')) or a level name ('random', 'novice', 'expert')"
            )
        self.task_gate = self.beta < 1.0 if task_gate is None else bool(task_gate)
        self.partner = self._make_partner(partner, "partner")
        self.filler = None if filler is None else self._make_partner(filler, "filler")

        self.possible_agents = [a for a in seats if a != human_seat]
        if not self.possible_agents:
            raise ValueError(f"Game {game.name!r} has no AI seat left once {human_seat!r} is the human")
        self.agents: list[str] = []
        self._observation_spaces = {a: _flat_box(self._env.observation_space(a), self.task_gate) for a in self.possible_agents}
        self._action_spaces = {a: self._env.action_space(a) for a in self.possible_agents}
        self._human_action_space = self._env.action_space(human_seat)
        discrete = isinstance(self._human_action_space, spaces.Discrete) and self._human_action_space.start == 0
        self._human_action_n = int(self._human_action_space.n) if discrete else None
        self.metadata = {
            "name": f"rlhg_{game.name}_v0",
            "is_parallelizable": True,
            "render_modes": self._env.metadata.get("render_modes", []),
            "render_fps": self._env.metadata.get("render_fps"),
        }
        self.render_mode = getattr(self._env, "render_mode", None)
        #: number of human goals K (the length of ``info["human_reward"]``); RLHG reads it
        self.n_human_goals = game.n_human_goals
        self.max_cycles = game.max_cycles
        self.human_present = True
        self._rng = np.random.default_rng()
        self._seat_player: Any = self.partner
        self._last_obs: dict[str, Any] = {}
        self._human_info: dict[str, Any] = {}
        self._seat_observers: list[Callable[[dict[str, Any]], None]] = []

    def add_seat_observer(self, observer: Callable[[dict[str, Any]], None]) -> None:
        """Call ``observer(event)`` at every reset and every step the human's seat acts in.

        Used by :class:`sb3_rlhg.demos.recording.DemoRecorder` to record demonstrations. Events are dicts:
        ``{"kind": "reset", "seed", "human_present"}`` after the game's reset, and
        ``{"kind": "step", "obs", "action", "reward", "human_reward", "terminated", "truncated",
        "human_present"}`` after a step, where ``obs`` is the seat's observation the action was
        chosen on, ``reward`` the game's own reward of the seat and ``human_reward`` the (K,) human
        reward of the step.

        :param observer: the callback
        """
        self._seat_observers.append(observer)

    def _make_partner(self, spec: Any, role: str) -> Any:
        if isinstance(spec, str):
            return self.game.scripted_partner(spec, self.human_seat)
        if not callable(spec) or not hasattr(spec, "reset"):
            raise TypeError(
                f"{role}={spec!r} is not a partner: "
                "expected a level name or an object with __call__(obs, info) and reset(seed)"
            )
        if hasattr(spec, "check_spaces"):
            spec.check_spaces(
                self.human_seat, self._env.observation_space(self.human_seat), self._env.action_space(self.human_seat)
            )
        # a recurrent partner's LSTM state, or an unblocking clone's recent poses, belongs to one game, and
        # make_vec_env hands every env the same object: each env gets its own copy (stateless partners stay shared,
        # as the published runs had them)
        return spec.fresh() if getattr(spec, "keeps_episode_state", False) else spec

    def observation_space(self, agent: str) -> spaces.Box:
        """Flat float32 observation space of an AI seat."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        """Action space of an AI seat (the game's)."""
        return self._action_spaces[agent]

    def _ai_obs(self, obs: Any) -> np.ndarray:
        flat = np.asarray(obs, dtype=np.float32).reshape(-1)
        if self.task_gate:
            flat = np.append(flat, np.float32(self.human_present))
        return flat

    def _info(self, human_reward: np.ndarray) -> dict[str, Any]:
        return {"human_reward": human_reward.copy(), "human_present": self.human_present}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode: draw human-agent vs agent-only, reset the partner and the game.

        :param seed: seeds the episode draw, the partner and the game (later resets without a
            seed continue the same random stream, so a seeded sequence of episodes is reproducible)
        :param options: passed to the game's reset
        :return: observations and infos of the AI seats
        """
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        game_seed = int(seed) if seed is not None else int(self._rng.integers(_MAX_SEED))
        self.human_present = bool(self._rng.random() < self.beta)
        self._seat_player = self.partner if self.human_present else self.filler
        self._seat_player.reset(seed=int(self._rng.integers(_MAX_SEED)))
        self.game.on_reset(int(self._rng.integers(_MAX_SEED)))
        obs, infos = self._env.reset(seed=game_seed, options=options)
        self._last_obs = obs
        self._human_info = dict(infos.get(self.human_seat, {}))
        self.agents = [a for a in self._env.agents if a in self._observation_spaces]
        for observer in self._seat_observers:
            observer({"kind": "reset", "seed": game_seed, "human_present": self.human_present})
        zeros = np.zeros(self.n_human_goals, dtype=np.float32)
        return {a: self._ai_obs(obs[a]) for a in self.agents}, {a: self._info(zeros) for a in self.agents}

    def _human_action(self) -> Any:
        action = self._seat_player(self._last_obs[self.human_seat], self._human_info)
        space = self._human_action_space
        # Fast path for the common case (a Python or NumPy int inside a Discrete space), checked every step.
        if self._human_action_n is not None and isinstance(action, (int, np.integer)) and 0 <= action < self._human_action_n:
            return int(action)
        ok = False
        try:
            if isinstance(space, spaces.Discrete) and np.ndim(action) == 0 and float(action) == int(action):
                action = int(action)
            ok = space.contains(action)
        except (TypeError, ValueError):
            ok = False
        if not ok:
            role = "partner" if self.human_present else "filler"
            raise ValueError(
                f"The {role} {self._seat_player!r} returned action {action!r} for seat {self.human_seat!r}: "
                f"expected an element of {space}"
            )
        return action

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict]]:
        """Step the game with the AI seats' actions; the partner and the game's NPCs act too.

        :param actions: one action per live AI seat
        :return: observations, rewards (task reward), terminations, truncations, infos of the AI seats
        """
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise KeyError(f"No action for live AI seat(s) {missing}: expected actions for {self.agents}")
        full = {a: actions[a] for a in self.agents}
        game_agents = self._env.agents  # one lookup through the PettingZoo wrapper chain per step
        if self.human_seat in game_agents:
            full[self.human_seat] = self._human_action()
        full.update(self.game.npc_actions(self._last_obs))
        stepped = set(game_agents)
        self.game.before_step()
        obs, rewards, terms, truncs, infos = self._env.step(full)
        human_reward, task = self.game.after_step(self.human_seat, rewards, stepped)
        if self._seat_observers and self.human_seat in full:
            event = {
                "kind": "step",
                "obs": self._last_obs[self.human_seat],
                "action": full[self.human_seat],
                "reward": float(rewards.get(self.human_seat, 0.0)),
                "human_reward": human_reward.copy(),
                "terminated": bool(terms.get(self.human_seat, False)),
                "truncated": bool(truncs.get(self.human_seat, False)),
                "human_present": self.human_present,
            }
            for observer in self._seat_observers:
                observer(event)
        self._last_obs = obs
        if self.human_seat in infos:
            self._human_info = dict(infos[self.human_seat])

        live = [a for a in self.agents if a in obs]
        out_obs = {a: self._ai_obs(obs[a]) for a in live}
        out_rew = {a: float(task[a]) if isinstance(task, dict) else float(task) for a in live}
        out_term = {a: bool(terms[a]) for a in live}
        out_trunc = {a: bool(truncs[a]) for a in live}
        out_info = {a: self._info(human_reward) for a in live}
        self.agents = [a for a in self._env.agents if a in self._observation_spaces]
        return out_obs, out_rew, out_term, out_trunc, out_info

    def render(self) -> Any:
        """Render the underlying game."""
        return self._env.render()

    def state(self) -> np.ndarray:
        """Global state of the underlying game."""
        return self._env.state()

    def close(self) -> None:
        """Close the underlying game."""
        self._env.close()


def embed_partner(
    game_env: str | Game | ParallelEnv,
    partner: Any = "expert",
    *,
    beta: float = 1.0,
    filler: Any = None,
    human_seat: str | None = None,
    task_gate: bool | None = None,
    **game_kwargs: Any,
) -> PartnerEmbeddedEnv:
    """Embed a partner in the human's seat of a game and return the AI seats as a ParallelEnv.

    :param game_env: a game name (``"kaz"``, ``"tag"``, ``"spread"``), a :class:`wrappers.games.Game`,
        or a built PettingZoo ParallelEnv of a supported game (identified by ``metadata["name"]``,
        used as is; see :func:`wrappers.registration.game_from_env`)
    :param partner: a level (``"novice"``, ``"expert"``, ``"random"``) or a partner object
    :param beta: probability that an episode is human-agent, in [0, 1]
    :param filler: plays the human's seat in agent-only episodes; required when ``beta < 1``
    :param human_seat: the human's seat (default: the game's)
    :param task_gate: append the human-present flag to AI observations (default: ``beta < 1``)
    :param game_kwargs: game settings, e.g. ``max_cycles``, ``prey_max_speed`` (see :mod:`wrappers.games`)
    :return: the embedded env
    """
    if isinstance(game_env, Game):
        if game_kwargs:
            raise ValueError(f"Game settings {sorted(game_kwargs)} were given with a built Game: set them on the Game instead")
        game = game_env
    elif isinstance(game_env, str):
        game = make_game(game_env, **game_kwargs)
    elif isinstance(game_env, ParallelEnv) or hasattr(game_env, "possible_agents"):
        game = game_from_env(game_env, **game_kwargs)
    else:
        raise TypeError(f"game_env={game_env!r}: expected a game name, a wrappers.games.Game or a PettingZoo env")
    return PartnerEmbeddedEnv(game, partner=partner, beta=beta, filler=filler, human_seat=human_seat, task_gate=task_gate)
