"""Overcooked (overcooked-ai 1.1.0) with the dynamics and layouts of Carroll et al.'s 2019 human-human trials.

``rlhg/Overcooked-<layout>-v0`` (layouts: ``cramped_room``, ``asymmetric_advantages``,
``coordination_ring``, ``random0`` = forced_coordination, ``random3``): two cooks; the human is
``player_0`` by default (either seat can be the human). Human goals (``human_reward``, shape (2,)):
soups the human delivered, onions the human put in pots; task reward: soups the team delivered
(plus the optional shaped reward, see :class:`wrappers.overcooked.env.OvercookedParallelEnv`).

There are no scripted Overcooked partners: the partner is a behaviour clone of the human trials, made by
``scripts/clone_overcooked_humans.py`` following Carroll et al.: ``BC`` from the train trials to train with,
``H_proxy`` from the test trials to evaluate with. Both clones of every layout ship with the package
(:data:`CLONES_DIR`, ``<layout>/{bc.zip,h_proxy.zip,report.json}``) and are partners by name:
``partner="bc"`` or ``"h_proxy"`` (sampling their actions, as behaviour-cloned humans should; ``"bc_pool"``: BC of
three training seeds, one drawn per episode, ``bc_seed1.zip`` and ``bc_seed2.zip`` beside ``bc.zip``); the default
partner of every game, ``"expert"``, is BC here, so the ids work with no arguments::

    import gymnasium as gym, wrappers
    env = gym.make("rlhg/Overcooked-cramped_room-v0")  # the BC clone of cramped_room
    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner="h_proxy")
    env = gym.make("rlhg/Overcooked-cramped_room-v0", partner=wrappers.PolicyPartner.load("my_clone.zip"))

The game needs ``overcooked-ai==1.1.0`` installed without its declared dependencies (``scripts/setup.sh``);
it is imported only when an Overcooked game is built, and ``gym`` is never needed.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo.utils.env import ParallelEnv

from wrappers.games.base import Game, TaskReward
from wrappers.partners.scripted import Skill

#: the human data's layouts (``random0`` is the package's forced_coordination)
LAYOUT_NAMES = ("cramped_room", "asymmetric_advantages", "coordination_ring", "random0", "random3")
#: the human goals, in the order of ``human_reward``
HUMAN_GOALS = ("soups_delivered", "onions_potted")
#: the committed clones, ``<layout>/{bc.zip,h_proxy.zip,report.json}`` (package data; rebuilt with
#: ``scripts/clone_overcooked_humans.py --layout all --out-dir wrappers/overcooked/models``)
CLONES_DIR = Path(__file__).resolve().parent / "models"
#: the partner names of the committed clones: BC (train trials), H_proxy (test trials), and BC again from training
#: seeds 1 and 2 (the same trials and recipe)
CLONE_NAMES = ("bc", "h_proxy", "bc_seed1", "bc_seed2")
#: partners that are a pool of committed clones (:class:`wrappers.PartnerPool`, one drawn per episode): name -> clones
CLONE_POOLS = {"bc_pool": ("bc", "bc_seed1", "bc_seed2")}
#: what the embedding's default partner, ``"expert"``, stands for in Overcooked (there is no scripted expert)
DEFAULT_CLONE = "bc"
#: steps without a change of position and orientation after which a committed clone unblocks (Carroll et al.)
UNSTUCK_TIME = 3
#: held-out partners built from the clones, never trained with: name -> (clone, probability of a random action)
NOISY_CLONES = {"h_proxy_noisy": ("h_proxy", 0.25)}


def clone_path(layout: str, name: str = DEFAULT_CLONE) -> Path:
    """The committed clone ``name`` of ``layout``: a zip that :meth:`wrappers.PolicyPartner.load` reads.

    :param layout: one of :data:`LAYOUT_NAMES`
    :param name: one of :data:`CLONE_NAMES`
    :return: the zip's path (in the installed package)
    :raises ValueError: an unknown layout or clone name
    :raises FileNotFoundError: the clone is missing (e.g. a checkout without the package data)
    """
    if layout not in LAYOUT_NAMES:
        raise ValueError(f"Unknown Overcooked layout {layout!r}: expected one of {list(LAYOUT_NAMES)}")
    if name not in CLONE_NAMES:
        raise ValueError(f"Unknown Overcooked clone {name!r}: expected one of {list(CLONE_NAMES)}")
    path = CLONES_DIR / layout / f"{name}.zip"
    if not path.is_file():
        raise FileNotFoundError(
            f"The {name} clone of {layout} is missing ({path}): rebuild it with "
            f"scripts/clone_overcooked_humans.py --layout {layout} --out-dir {CLONES_DIR}"
        )
    return path


def clone_report(layout: str) -> dict[str, Any]:
    """The ``report.json`` of ``layout``'s committed clones (settings, agreement, soups per episode)."""
    return json.loads((clone_path(layout).parent / "report.json").read_text())


def human_goals(events: Mapping[str, list[bool]], player: int) -> np.ndarray:
    """``[soups delivered, onions potted]`` by ``player`` in a step, from the package's ``event_infos``."""
    return np.array([events["soup_delivery"][player], events["potting_onion"][player]], dtype=np.float32)


class OvercookedGame(Game):
    """Two-cook Overcooked in one of the human data's layouts.

    Human goals (K=2): ``[soups delivered by the human, onions the human put in a pot]`` this step,
    read from the package's per-player step events (``soup_delivery``, ``potting_onion``). Task
    reward: the env's own shared reward, i.e. the team's soups this step (plus ``reward_shaping``
    times the shaped rewards, in soup units).

    :param layout: one of :data:`LAYOUT_NAMES`
    :param max_cycles: the horizon (steps per episode); 400 as in Carroll et al.'s training
    :param observation: ``"featurized"`` (the package's 96-dim features) or ``"lossless"`` (its
        (width, height, 26) masks, flattened by the embedding)
    :param reward_shaping: weight of the package's shaped rewards in the task reward (0: soups only);
        can be changed between episodes (:attr:`reward_shaping`) to anneal it
    :param counter_goals: let the featurisation see objects on counters (off in the package's own env)
    :param featurizer: ``"numpy"`` (default: tables precomputed per layout) or ``"overcooked-ai"`` (the
        package's own functions); the same observations either way (see
        :class:`wrappers.overcooked.env.OvercookedParallelEnv`), so it is no setting a clone depends on
    :param partner_stuck_time: the committed clones (``"bc"``, ``"h_proxy"``, ...) unblock when stuck as Carroll
        et al.'s 2019 BC agents did (:class:`~wrappers.overcooked.partner.ClonePartner`'s ``stuck_time``: when
        their position and orientation have not changed over this many steps, their last actions are left out
        of their distribution); 0 turns it off. Partner objects passed in are used as they are.
    :param random_seats: each episode, swap with probability 1/2 which of the layout's cooks each seat plays, as
        Carroll et al. 2019 trained PPO (see :class:`wrappers.overcooked.env.OvercookedParallelEnv`): the AI and
        the human then learn and play both start cells and roles
    :param env: an already built :class:`wrappers.overcooked.env.OvercookedParallelEnv` to use
    :param render_mode: ``None`` or ``"ansi"``
    """

    name = "overcooked"
    default_human_seat = "player_0"
    n_human_goals = 2

    def __init__(
        self,
        layout: str = "cramped_room",
        max_cycles: int = 400,
        observation: str = "featurized",
        reward_shaping: float = 0.0,
        counter_goals: bool = False,
        featurizer: str = "numpy",
        partner_stuck_time: int = UNSTUCK_TIME,
        random_seats: bool = False,
        env: ParallelEnv | None = None,
        render_mode: str | None = None,
    ) -> None:
        if layout not in LAYOUT_NAMES:
            raise ValueError(f"Unknown Overcooked layout {layout!r}: expected one of {list(LAYOUT_NAMES)}")
        if int(partner_stuck_time) < 0:
            raise ValueError(f"partner_stuck_time must be >= 0 (0: off), got {partner_stuck_time}")
        # kept out of settings: they describe what a clone was trained on, and both featurizers agree
        self.featurizer = featurizer
        self.partner_stuck_time = int(partner_stuck_time)
        self.random_seats = bool(random_seats)
        self.settings = {
            "layout": layout,
            "observation": observation,
            "reward_shaping": float(reward_shaping),
            "counter_goals": bool(counter_goals),
        }
        super().__init__(max_cycles, env, render_mode)
        self._seat_index = {seat: i for i, seat in enumerate(self.env.possible_agents)}

    def make_env(self) -> ParallelEnv:
        from wrappers.overcooked.env import OvercookedParallelEnv  # imports overcooked-ai

        return OvercookedParallelEnv(
            horizon=self.max_cycles,
            render_mode=self.render_mode,
            featurizer=self.featurizer,
            random_seats=self.random_seats,
            **self.settings,
        )

    @property
    def reward_shaping(self) -> float:
        """Weight of the shaped rewards in the task reward (settable, e.g. annealed by a callback)."""
        return self.env.reward_shaping

    @reward_shaping.setter
    def reward_shaping(self, value: float) -> None:
        self.env.reward_shaping = float(value)
        self.settings["reward_shaping"] = float(value)

    def after_step(self, human_seat: str, rewards: dict[str, float], stepped: set[str]) -> tuple[np.ndarray, TaskReward]:
        human = human_goals(self.env.last_events, self._seat_index[human_seat])
        # both seats get the same (team) reward from the env
        return human, float(rewards[human_seat])

    def scripted_partner(self, level: str | Skill, seat: str) -> Any:
        """The partner a name stands for: a committed clone of this layout, or ``"random"``.

        ``"bc"`` and ``"h_proxy"`` load the layout's clone (:func:`clone_path`) as a
        :class:`wrappers.PolicyPartner` that samples its actions (a
        :class:`~wrappers.overcooked.partner.ClonePartner`: the same actions, faster); ``"expert"``, the embedding's default
        partner, is ``"bc"`` (Overcooked has no scripted levels), so ``gym.make`` needs no partner.
        ``"h_proxy_noisy"`` is H_proxy pressing a random key a quarter of the time (:data:`NOISY_CLONES`), a
        partner no config trains with. ``"bc_pool"`` is BC of training seeds 0, 1 and 2, one drawn per episode
        (:data:`CLONE_POOLS`).

        :param level: a name of :data:`CLONE_NAMES`, ``"bc_pool"``, ``"h_proxy_noisy"``, ``"expert"`` (= ``"bc"``)
            or ``"random"``
        :param seat: the human's seat (a clone plays either: its observations are player-centric)
        :return: the partner
        :raises ValueError: another name, or game settings the clones were not trained with
        """
        name = DEFAULT_CLONE if level == "expert" else level
        if isinstance(name, str) and name in CLONE_NAMES:
            return self._clone(name, seat)
        if isinstance(name, str) and name in CLONE_POOLS:
            from wrappers.partners.policy import PartnerPool

            members = CLONE_POOLS[name]
            return PartnerPool([self._clone(member, seat) for member in members], names=members)
        if isinstance(name, str) and name in NOISY_CLONES:
            from wrappers.partners.policy import NoisyPartner

            clone, epsilon = NOISY_CLONES[name]
            return NoisyPartner(self._clone(clone, seat), epsilon, int(self.env.action_space(seat).n))
        if level == "random":
            return self._random_or_none(level, seat)
        raise ValueError(
            f"Overcooked has no scripted {level!r} partner: expected one of "
            f"{[*CLONE_NAMES, *CLONE_POOLS, *NOISY_CLONES, 'expert', 'random']} "
            f"('expert' is {DEFAULT_CLONE!r}, the layout's committed clone) or a partner object, "
            "e.g. wrappers.PolicyPartner.load('my_clone.zip')"
        )

    def _clone(self, name: str, seat: str) -> Any:
        from wrappers.overcooked.partner import ClonePartner, check_clone  # imports torch

        layout = self.settings["layout"]
        trained = clone_report(layout)["settings"]
        # the features differ with these settings: a clone would act on what it has never seen
        differing = {
            key: (trained[key], self.settings[key])
            for key in ("observation", "counter_goals")
            if trained[key] != self.settings[key]
        }
        if differing:
            raise ValueError(
                f"The committed {name} clone of {layout} was trained with other game settings "
                f"(setting: (clone's, this game's)): {differing}; pass a clone of your own as partner="
            )
        # behaviour-cloned humans sample their actions, as report.json measured them playing; ClonePartner
        # is PolicyPartner with a leaner forward pass (the same actions from the same seed) and 2019's unblocking
        path = str(clone_path(layout, name))
        check_clone(path, layout, self.settings["observation"], self.settings["counter_goals"])
        partner = ClonePartner.load(path, deterministic=False, stuck_time=self.partner_stuck_time)
        partner.check_spaces(seat, self.env.observation_space(seat), self.env.action_space(seat))
        return partner


def play_pair(
    layout: str,
    players: Mapping[str, Any],
    n_episodes: int = 10,
    seed: int = 0,
    **game_kwargs: Any,
) -> dict[str, np.ndarray]:
    """Let two partners (e.g. two clones) play a layout together; no AI learner involved.

    :param layout: one of :data:`LAYOUT_NAMES`
    :param players: a partner per seat (``player_0``, ``player_1``): ``partner(obs, info) -> action``
        with ``reset(seed)``
    :param n_episodes: episodes to play; the game is deterministic, so partners should sample
        (e.g. ``PolicyPartner(..., deterministic=False)``) for episodes to differ
    :param seed: episode ``e`` resets the partners with seeds ``seed + 1000 * e`` and ``+ 1``
    :param game_kwargs: :class:`OvercookedGame` settings (``max_cycles``, ``observation``, ...)
    :return: ``{"soups": (n_episodes,), "<seat>/<goal>": (n_episodes,) per seat and human goal}``
    """
    game = OvercookedGame(layout=layout, **game_kwargs)
    env = game.env
    missing = [seat for seat in env.possible_agents if seat not in players]
    if missing:
        raise ValueError(f"No player for seat(s) {missing}: expected one for each of {env.possible_agents}")
    out = {"soups": np.zeros(n_episodes)}
    for seat in env.possible_agents:
        for goal in HUMAN_GOALS:
            out[f"{seat}/{goal}"] = np.zeros(n_episodes)
    for episode in range(n_episodes):
        for k, seat in enumerate(env.possible_agents):
            players[seat].reset(seed=seed + 1000 * episode + k)
        obs, infos = env.reset(seed=seed + episode)
        while env.agents:
            actions = {seat: int(players[seat](obs[seat], infos[seat])) for seat in env.agents}
            obs, _, _, _, infos = env.step(actions)
            out["soups"][episode] += sum(env.last_events["soup_delivery"])
            for i, seat in enumerate(env.possible_agents):
                for goal, value in zip(HUMAN_GOALS, human_goals(env.last_events, i), strict=True):
                    out[f"{seat}/{goal}"][episode] += value
    env.close()
    return out
