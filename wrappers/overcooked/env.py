"""A PettingZoo ParallelEnv over overcooked-ai's ``OvercookedGridworld`` with the dynamics of its human data.

The MDP is the package's own (``overcooked_ai_py.mdp.overcooked_mdp``, overcooked-ai 1.1.0); nothing of
the game logic is re-implemented. Two methods are overridden so that the MDP plays like the game the
2019 human-human trials (Carroll et al., "On the Utility of Learning about Humans for Human-AI
Coordination") were recorded in, where a pot starts cooking by itself when its third onion goes in:

- :meth:`HumanDataGridworld.soup_to_be_cooked_at_location` is always False, so an empty-handed
  interact on a pot never starts it (1.1.0 starts any pot with >= 1 ingredient that way);
- :meth:`HumanDataGridworld.resolve_interacts` starts every full, idle pot after the interacts.

With both, the MDP replays every recorded trial step for step (see :mod:`sb3_rlhg.demos.overcooked_trials`).

Importing: :mod:`wrappers.overcooked.package` imports ``mdp/overcooked_mdp.py`` without running the
package's ``__init__`` (it imports ``gym``); ``gym`` is never needed. The 96-dim featurisation
(``OvercookedGridworld.featurize_state``) asks a motion planner for walking distances; the package's
``MotionPlanner`` needs scipy, uses ``np.Inf`` and is normally cached as a pickle inside
site-packages, so :class:`WalkingDistances` answers the same queries from a breadth-first search
(``tests/games/test_overcooked_env.py`` checks it against ``MotionPlanner`` distance for distance).
Observations are computed by :mod:`wrappers.overcooked.features` (``featurizer="numpy"``: the package's
arrays from tables precomputed per layout: features 25-45x, masks 10-15x faster) or by the package's own functions
(``featurizer="overcooked-ai"``).

Actions (the package's ``Action.INDEX_TO_ACTION``): 0 north, 1 south, 2 east, 3 west, 4 stay, 5 interact.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

from wrappers.overcooked.features import FEATURIZERS, NumpyFeaturizer, PackageFeaturizer, make_featurizer

# INSTALL_HINT and overcooked_package_dir are re-exported: callers have imported them from here
from wrappers.overcooked.package import INSTALL_HINT, load_overcooked_mdp, overcooked_package_dir  # noqa: F401

_mdp = load_overcooked_mdp()
Action = _mdp.Action
Direction = _mdp.Direction
OvercookedGridworld = _mdp.OvercookedGridworld
OvercookedState = _mdp.OvercookedState

#: the data's layout names -> the package's layout file with the same grid (``None``: random3 has none);
#: every MDP is built from :data:`DATA_GRIDS` (the tests check the files and the data agree)
LAYOUTS: dict[str, str | None] = {
    "cramped_room": "cramped_room",
    "asymmetric_advantages": "asymmetric_advantages",
    "coordination_ring": "coordination_ring",
    "random0": "forced_coordination",
    "random3": None,
}
#: grids of the human data's ``layout`` column (players 1 and 2 at their start positions); random3
#: has no layout file in 1.1.0 (counter_circuit has other start positions and tomatoes)
DATA_GRIDS: dict[str, tuple[str, ...]] = {
    "cramped_room": ("XXPXX", "O  2O", "X1  X", "XDXSX"),
    "asymmetric_advantages": ("XXXXXXXXX", "O XSXOX S", "X   P 1 X", "X2  P   X", "XXXDXDXXX"),
    "coordination_ring": ("XXXPX", "X 1 P", "D2X X", "O   X", "XOSXX"),
    "random0": ("XXXPX", "O X1P", "O2X X", "D X X", "XXXSX"),
    "random3": ("XXXPPXXX", "X      X", "D XXXX S", "X2    1X", "XXXOOXXX"),
}
#: the data's only order: three onions (the package's layout files say the same)
ONION_SOUP = [{"ingredients": ["onion", "onion", "onion"]}]
#: what the package's recipes are worth (20 per soup); the data's score counts 5
MDP_SOUP_VALUE = 20
DATA_SOUP_VALUE = 5
OBSERVATIONS = ("featurized", "lossless")
SEATS = ("player_0", "player_1")


class HumanDataGridworld(OvercookedGridworld):
    """``OvercookedGridworld`` with the cooking rule of the human data: a pot starts when its third onion goes in.

    Constructed exactly like ``OvercookedGridworld`` (use :func:`make_mdp`).
    """

    def soup_to_be_cooked_at_location(self, state: Any, pos: tuple[int, int]) -> bool:
        # only resolve_interacts asks: an empty-handed interact on a pot never starts it in the data
        return False

    def resolve_interacts(self, new_state: Any, joint_action: Any, events_infos: dict) -> tuple[list, list]:
        rewards = super().resolve_interacts(new_state, joint_action, events_infos)
        # the pot whose last ingredient just went in starts cooking in the same step (tick 1 after the step)
        for pos in self.get_pot_locations():
            soup = new_state.objects.get(pos)
            if soup is not None and soup.is_idle and len(soup.ingredients) == _mdp.Recipe.MAX_NUM_INGREDIENTS:
                soup.begin_cooking()
        return rewards


def check_layout(layout: str) -> str:
    """Return ``layout`` if it is one of the data's layouts, else raise a ``ValueError`` naming them."""
    if layout not in LAYOUTS:
        raise ValueError(f"Unknown Overcooked layout {layout!r}: expected one of {list(LAYOUTS)}")
    return layout


def make_mdp(layout: str) -> HumanDataGridworld:
    """The MDP of one of the data's layouts, with the data's dynamics.

    :param layout: ``cramped_room``, ``asymmetric_advantages``, ``coordination_ring``, ``random0``
        (the package's ``forced_coordination``) or ``random3`` (built from the data's grid)
    :return: the MDP (onion soups only, cook time 20, 20 per soup as in the package)
    """
    check_layout(layout)
    # from_grid is the package's own grid parser; it returns the base class, so rebuild with ours.
    # (The package configures its Recipe class globally per MDP: every layout here uses the same onion soup.)
    base = OvercookedGridworld.from_grid(
        list(DATA_GRIDS[layout]), {"start_bonus_orders": [], "start_all_orders": ONION_SOUP, "layout_name": layout}
    )
    return HumanDataGridworld(
        terrain=base.terrain_mtx,
        start_player_positions=base.start_player_positions,
        start_bonus_orders=[],
        start_all_orders=ONION_SOUP,
        layout_name=layout,
    )


class WalkingDistances:
    """Shortest walking distances between (position, orientation) pairs of a layout, by breadth-first search.

    Answers ``min_cost_to_feature`` as the package's ``MotionPlanner`` does (same goals, same order,
    same ties), which is all ``OvercookedGridworld.featurize_state`` asks of its planner, without scipy or
    a cache file. One step = one action (a move, or a turn when the move is blocked), as in the planner.

    :param mdp: the layout's MDP
    :param counter_goals: counters that count as places to walk to (the package's environment uses none,
        ``NO_COUNTERS_PARAMS``: then objects left on counters are invisible to the "closest" features)
    """

    def __init__(self, mdp: Any, counter_goals: list[tuple[int, int]] | None = None) -> None:
        self.mdp = mdp
        self.counter_goals = list(counter_goals or [])
        self.nodes = mdp.get_valid_player_positions_and_orientations()
        index = {node: i for i, node in enumerate(self.nodes)}
        successors = [[index[mdp._move_if_direction(pos, o, d)] for d in Direction.ALL_DIRECTIONS] for pos, o in self.nodes]
        self.index = index
        self.distance = np.full((len(self.nodes), len(self.nodes)), np.inf)
        for start in range(len(self.nodes)):
            self.distance[start, start] = 0
            queue = deque([start])
            while queue:
                node = queue.popleft()
                for nxt in successors[node]:
                    if self.distance[start, nxt] == np.inf:
                        self.distance[start, nxt] = self.distance[start, node] + 1
                        queue.append(nxt)
        free = set(mdp.get_valid_player_positions())
        self.motion_goals_for_pos: dict[tuple[int, int], list[tuple]] = {}
        for terrain, positions in mdp.terrain_pos_dict.items():
            if terrain == " ":
                continue
            for feature in positions:
                goals = []
                for d in Direction.ALL_DIRECTIONS:
                    adjacent = Action.move_in_direction(feature, d)
                    if adjacent in free:
                        goals.append((adjacent, Direction.OPPOSITE_DIRECTIONS[d]))
                self.motion_goals_for_pos[feature] = goals

    @property
    def motion_planner(self) -> WalkingDistances:
        """``featurize_state`` takes a medium-level action manager and asks its ``motion_planner``."""
        return self

    def _is_goal(self, goal: tuple) -> bool:
        pos, orientation = goal
        facing = Action.move_in_direction(pos, orientation)
        terrain = self.mdp.get_terrain_type_at_pos(facing)
        return terrain != " " and (terrain != "X" or facing in self.counter_goals)

    def gridworld_distance(self, start: tuple, goal: tuple) -> float:
        """Actions from ``start`` to ``goal`` (both ``(position, orientation)``), ``inf`` if unreachable."""
        return float(self.distance[self.index[start], self.index[goal]])

    def min_cost_to_feature(
        self, start_pos_and_or: tuple, feature_pos_list: list, with_argmin: bool = False, debug: bool = False
    ) -> Any:
        """Actions to reach and interact with the nearest of ``feature_pos_list`` (``MotionPlanner``'s contract)."""
        best, best_feature = np.inf, None
        row = self.distance[self.index[start_pos_and_or]]
        for feature in feature_pos_list:
            for goal in self.motion_goals_for_pos[feature]:
                if not self._is_goal(goal):
                    continue
                dist = row[self.index[goal]]
                if dist < best:
                    best, best_feature = dist, feature
        cost = best + 1  # the interact
        return (cost, best_feature) if with_argmin else cost


def legacy_state(state_dict: dict[str, Any], mdp: Any, timestep: int = 0) -> Any:
    """An ``OvercookedState`` from a state of the 2019 human data (``ast.literal_eval`` of the ``state`` column).

    The data's soups are ``{"state": [ingredient, count, time]}`` with ``time`` 0 while idle and then
    counting up while cooking and on after the soup is done; the package's ``SoupState.from_dict``
    reads exactly that legacy form (idle at 0, ready from the cook time on).

    :param state_dict: ``{"players": [...], "objects": {"x,y": {...}}, "order_list": ..., ...}``
    :param mdp: the layout's MDP (for the orders)
    :param timestep: the state's time step
    :return: the state
    """
    return OvercookedState.from_dict(
        {
            "players": state_dict["players"],
            "objects": list(state_dict["objects"].values()),
            "bonus_orders": [],
            "all_orders": mdp.start_all_orders,
            "timestep": timestep,
        }
    )


def action_index(action: Any) -> int:
    """Index (0-5) of an action as the data writes it: ``[dx, dy]`` or ``"INTERACT"``."""
    if isinstance(action, str):
        if action.lower() == Action.INTERACT:
            return Action.ACTION_TO_INDEX[Action.INTERACT]
        raise ValueError(f"Unknown Overcooked action {action!r}: expected 'INTERACT' or a direction [dx, dy]")
    key = tuple(int(x) for x in action)
    if key not in Action.ACTION_TO_INDEX:
        raise ValueError(f"Unknown Overcooked action {action!r}: expected one of {Action.ALL_ACTIONS}")
    return Action.ACTION_TO_INDEX[key]


class UnsupportedRenderModeError(ValueError, TypeError):
    """
    A render mode the env does not have. Also a ``TypeError``, because SB3's ``make_vec_env`` asks every
    env id for ``render_mode="rgb_array"`` and retries without it only on a ``TypeError``.
    """


class OvercookedParallelEnv(ParallelEnv):
    """Two cooks (``player_0``, ``player_1``) in one of the human data's layouts, as a PettingZoo ParallelEnv.

    Each step both players act (Discrete(6)); the episode is truncated after ``horizon`` steps (no
    termination). Both seats get the same reward: soups the team delivered this step, plus
    ``reward_shaping`` times the package's shaped rewards of both players in soup units (its
    ``BASE_REW_SHAPING_PARAMS``: 3 for a useful onion in a pot, 3 for a useful dish pickup, 5 for a soup
    pickup, against 20 for a soup); Carroll et al. anneal such a weight from 1 to 0, and
    ``reward_shaping`` can be set between episodes for that. ``infos[seat]`` hold the seat's step
    events (``soup_delivery``, ``potting_onion``, ...: the package's ``event_infos``), ``sparse_reward``
    and ``shaped_reward`` (the package's, 20 per soup).

    :param layout: one of :data:`LAYOUTS`
    :param horizon: steps per episode (400 as in Carroll et al.'s training; the recorded trials are ~1200)
    :param observation: ``"featurized"``: the package's 96-dim player-centric features
        (``featurize_state``, num_pots=2); ``"lossless"``: its (width, height, 26) player-centric masks
        (``lossless_state_encoding``)
    :param reward_shaping: weight of the shaped rewards (0: soups only)
    :param counter_goals: let the featurisation see objects on counters (see :class:`WalkingDistances`);
        False as in the package's environment
    :param featurizer: what computes the observations: ``"numpy"`` (default,
        :class:`~wrappers.overcooked.features.NumpyFeaturizer`: the package's arrays, exactly, from tables
        precomputed for the layout) or ``"overcooked-ai"`` (the package's own ``featurize_state`` /
        ``lossless_state_encoding``, the reference: 25-45x slower for the features, 10-15x for the masks).
        Both give the same observations (tested on every state of the human trials and on random rollouts), so
        a clone or an agent plays the same with either; ``"overcooked-ai"`` is there to check a new layout
        against (:func:`~wrappers.overcooked.features.check_featurizer`). On a grid the tables cannot describe,
        ``"numpy"`` falls back to the package's functions with a warning naming the layout.
    :param random_seats: at each reset, swap with probability 1/2 which of the layout's two cooks each seat plays
        (its start cell and its index in the package's state), as overcooked-ai's gym env draws its agent's index
        per episode, which Carroll et al. 2019 trained their PPO agents in; so one agent learns both seats. The
        draw is seeded by ``reset(seed=...)``; :attr:`swapped` tells the episode's. Observations, events, infos and
        rewards stay in seat order.
    :param render_mode: ``None``, ``"ansi"`` (``render`` returns the package's ``state_string``) or
        ``"human"`` (``render`` prints it)
    """

    metadata: dict[str, Any] = {
        "name": "overcooked_v0",
        "render_modes": ["ansi", "human"],
        "render_fps": 5,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        layout: str = "cramped_room",
        horizon: int = 400,
        observation: str = "featurized",
        reward_shaping: float = 0.0,
        counter_goals: bool = False,
        featurizer: str = "numpy",
        random_seats: bool = False,
        render_mode: str | None = None,
    ) -> None:
        check_layout(layout)
        if featurizer not in FEATURIZERS:
            raise ValueError(f"Unknown Overcooked featurizer {featurizer!r}: expected one of {list(FEATURIZERS)}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"Unknown Overcooked observation {observation!r}: expected one of {list(OBSERVATIONS)}")
        if int(horizon) < 1:
            raise ValueError(f"horizon={horizon!r}: expected a positive number of steps")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise UnsupportedRenderModeError(
                f"render_mode={render_mode!r}: expected None or one of {self.metadata['render_modes']}"
            )
        self.layout = layout
        self.horizon = int(horizon)
        self.observation = observation
        self.reward_shaping = float(reward_shaping)
        self.render_mode = render_mode
        self.mdp = make_mdp(layout)
        self.distances = WalkingDistances(self.mdp, self.mdp.get_counter_locations() if counter_goals else [])
        self.featurizer_name = featurizer
        self.featurizer: NumpyFeaturizer | PackageFeaturizer = make_featurizer(featurizer, self.mdp, self.distances)
        self.possible_agents = list(SEATS)
        self.agents: list[str] = []
        if observation == "featurized":
            shape = tuple(self.mdp.get_featurize_state_shape(num_pots=2))
            bound = float(max(*self.mdp.shape, self.mdp_cook_time()))  # deltas, positions, counts, cook time
            box = spaces.Box(-bound, bound, shape=shape, dtype=np.float32)
        else:
            shape = tuple(int(x) for x in self.mdp.get_lossless_state_encoding_shape())
            box = spaces.Box(0.0, float(self.mdp_cook_time()), shape=shape, dtype=np.float32)
        self._observation_space = box
        self._action_space = spaces.Discrete(len(Action.ALL_ACTIONS))
        self.state_: Any = None
        self.last_events: dict[str, list[bool]] = {}
        self.random_seats = bool(random_seats)
        #: whether ``player_0`` plays the package's player 1 this episode (only with ``random_seats``)
        self.swapped = False
        self._seat_rng = np.random.default_rng()

    @staticmethod
    def mdp_cook_time() -> int:
        """Cook time of the onion soup (20)."""
        return int(_mdp.Recipe(["onion"] * 3).time)

    def observation_space(self, agent: str) -> spaces.Box:
        """Each seat's observation space."""
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Discrete:
        """Each seat's action space: Discrete(6)."""
        return self._action_space

    def observe(self, state: Any, observation: str | None = None) -> dict[str, np.ndarray]:
        """Both seats' observations of ``state`` (an ``OvercookedState``): the env's kind, or ``observation``'s
        (``"featurized"`` or ``"lossless"``: what a player that sees the other kind is given)."""
        if observation is None:  # every step's case: the kind the constructor checked
            observation = self.observation
        elif observation not in OBSERVATIONS:
            raise ValueError(f"Unknown Overcooked observation {observation!r}: expected one of {list(OBSERVATIONS)}")
        if self.featurizer.mdp is not self.mdp or self.featurizer.distances is not self.distances:
            # the MDP or planner was replaced after construction: tables of the old one would be wrong in silence
            self.featurizer = make_featurizer(self.featurizer_name, self.mdp, self.distances)
        if observation == "featurized":
            per_player = self.featurizer.featurize(state)
        else:
            per_player = self.featurizer.lossless(state, self.horizon)
        if self.swapped:
            per_player = per_player[::-1]
        return {seat: np.asarray(obs, dtype=np.float32) for seat, obs in zip(self.possible_agents, per_player, strict=True)}

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start from the layout's start state (the game is deterministic: ``seed`` changes nothing).

        :param seed: seeds the seats' draw of ``random_seats`` (the game itself is deterministic)
        :param options: ``{"state": OvercookedState}`` starts from that state instead
        :return: observations and infos
        """
        start = (options or {}).get("state")
        if seed is not None:
            self._seat_rng = np.random.default_rng(seed)
        self.swapped = self.random_seats and bool(self._seat_rng.integers(2))
        self.state_ = (start if start is not None else self.mdp.get_standard_start_state()).deepcopy()
        self.agents = list(self.possible_agents)
        self.last_events = {}
        return self.observe(self.state_), {seat: {} for seat in self.agents}

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict]]:
        """Both players act at once.

        :param actions: an action index (0-5) per seat
        :return: observations, rewards, terminations, truncations, infos
        """
        if not self.agents:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        missing = [seat for seat in self.agents if seat not in actions]
        if missing:
            raise KeyError(f"No action for seat(s) {missing}: expected actions for {self.agents}")
        joint = []
        for seat in self.possible_agents:
            a = actions[seat]
            index = int(a)
            # Discrete.contains, without its cost (a tenth of a step once the observations are cheap)
            if index != a or not 0 <= index < self._action_space.n:
                raise ValueError(f"Action {a!r} of {seat} is not an Overcooked action: expected an integer in 0..5")
            joint.append(Action.INDEX_TO_ACTION[index])
        if self.swapped:
            joint.reverse()
        self.state_, info = self.mdp.get_state_transition(self.state_, joint)
        self.last_events = info["event_infos"]
        if self.swapped:  # the package's lists are per cook: put them in seat order
            self.last_events = {name: flags[::-1] for name, flags in self.last_events.items()}
            info = {**info, **{key: info[key][::-1] for key in ("sparse_reward_by_agent", "shaped_reward_by_agent")}}
        soups = sum(self.last_events["soup_delivery"])
        shaped = sum(info["shaped_reward_by_agent"])
        reward = float(soups + self.reward_shaping * shaped / MDP_SOUP_VALUE)
        truncated = self.state_.timestep >= self.horizon
        obs = self.observe(self.state_)
        infos = {}
        for i, seat in enumerate(self.possible_agents):
            infos[seat] = {
                "events": {name: bool(flags[i]) for name, flags in self.last_events.items() if flags[i]},
                "sparse_reward": float(info["sparse_reward_by_agent"][i]),
                "shaped_reward": float(info["shaped_reward_by_agent"][i]),
            }
        agents = list(self.agents)
        if truncated:
            self.agents = []
        return (
            obs,
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, truncated),
            infos,
        )

    def render(self) -> str | None:
        """The grid as text: returned (``"ansi"``) or printed (``"human"``)."""
        if self.render_mode is None or self.state_ is None:
            return None
        text = self.mdp.state_string(self.state_)
        if self.render_mode == "human":
            print(text)
            return None
        return text

    def close(self) -> None:
        """Nothing to release."""
