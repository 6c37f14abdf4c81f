"""Overcooked observations, computed from tables precomputed per layout: the same arrays as overcooked-ai's, faster.

overcooked-ai 1.1.0's ``OvercookedGridworld.featurize_state`` (the 96-dim player-centric features) and
``lossless_state_encoding`` (the ``(width, height, 26)`` masks) rebuild everything that depends only on
the layout at every call: closest dispensers, serving locations and pots by asking a motion planner, walls,
terrain masks, through dictionaries of formatted names. :class:`NumpyFeaturizer` asks the planner once per
(position, orientation) when it is built and keeps the answers in NumPy tables; per state it only reads
the players and the objects. It gives exactly the package's arrays (same values, same dtype: float64
features, int masks); the tests check it on every state of the 76 human trials and on long random
rollouts of all five layouts. :class:`PackageFeaturizer` calls the package's own functions, the reference.
``scripts/bench_overcooked.py`` measures both: ours is 25-45x faster for the features, 10-15x for the masks.

The env picks one by name (``featurizer="numpy"``, the default, or ``"overcooked-ai"``):
:func:`make_featurizer`. A grid the tables cannot describe (not two players, a free cell on the border,
a terrain character the package does not define) raises :class:`UnsupportedLayoutError` in
:class:`NumpyFeaturizer`; :func:`make_featurizer` then falls back to the package's functions with a
warning naming the layout. :func:`check_featurizer` compares the two on any states, e.g. of a new layout.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from typing import Any

import numpy as np

from wrappers.overcooked.package import load_overcooked_mdp

_mdp = load_overcooked_mdp()
Direction = _mdp.Direction
Recipe = _mdp.Recipe

#: the featurizers by name: ours (tables precomputed per layout) and the package's own functions
FEATURIZERS = ("numpy", "overcooked-ai")
#: terrain characters of overcooked-ai's grids: free floor, counter, onion / tomato / dish dispensers, pot, serving
TERRAIN = " XOTDPS"
#: the package's order of held objects in the features (its ``IDX_TO_OBJ``)
HELD_OBJECTS = ("onion", "soup", "dish", "tomato")
#: features per player: orientation 4, held object 4, 6 closest (dx, dy), soup contents 2, pots 10 each, walls 4
_BASE_FEATURES = 26
_POT_FEATURES = 10
# offsets of the closest-feature deltas in a player's block (the package's dict order)
_ONION, _TOMATO, _DISH, _SOUP, _SOUP_CONTENTS, _SERVING, _EMPTY_COUNTER, _POTS = 8, 10, 12, 14, 16, 18, 20, 22
# lossless layers: players 0-9, terrain 10-15, then the variable layers and urgency
_TERRAIN_LAYERS = {"P": 10, "X": 11, "O": 12, "T": 13, "D": 14, "S": 15}
_IN_POT, _IN_SOUP, _COOK_TIME, _DONE, _DISHES, _ONIONS, _TOMATOES, _URGENCY = 16, 18, 20, 21, 22, 23, 24, 25
_LOOSE_LAYER = {"dish": _DISHES, "onion": _ONIONS, "tomato": _TOMATOES}
# the other player's view swaps the two players' location and orientation layers
_SWAP_PLAYERS = np.array([1, 0, *range(6, 10), *range(2, 6), *range(10, 26)])


class UnsupportedLayoutError(ValueError):
    """A grid :class:`NumpyFeaturizer` cannot precompute (it names the layout and why)."""


def _layout_name(mdp: Any) -> str:
    return str(getattr(mdp, "layout_name", "unnamed_layout"))


def _check_layout(mdp: Any) -> None:
    """Raise :class:`UnsupportedLayoutError` unless the tables can describe ``mdp`` exactly."""
    grid = mdp.terrain_mtx
    name = _layout_name(mdp)
    if mdp.num_players != 2:
        raise UnsupportedLayoutError(f"layout {name!r} has {mdp.num_players} players: the numpy featurizer needs 2")
    if not grid or any(len(row) != len(grid[0]) for row in grid):
        raise UnsupportedLayoutError(f"layout {name!r} has a ragged or empty grid")
    unknown = sorted({c for row in grid for c in row} - set(TERRAIN))
    if unknown:
        raise UnsupportedLayoutError(f"layout {name!r} has terrain {unknown} beyond overcooked-ai's {list(TERRAIN)}")
    height, width = len(grid), len(grid[0])
    border = [(x, y) for y in range(height) for x in range(width) if x in (0, width - 1) or y in (0, height - 1)]
    free = [pos for pos in border if grid[pos[1]][pos[0]] == " "]
    if free:
        # a wall feature would look past the grid's edge (the package indexes around it)
        raise UnsupportedLayoutError(f"layout {name!r} has free cells on its border {free}: expected a closed kitchen")


class PackageFeaturizer:
    """overcooked-ai's own ``featurize_state`` and ``lossless_state_encoding`` (the reference).

    :param mdp: the layout's MDP
    :param distances: what ``featurize_state`` asks for closest features (a ``WalkingDistances`` or the
        package's ``MotionPlanner``: anything with ``min_cost_to_feature``)
    :param num_pots: pots encoded per player
    """

    name = "overcooked-ai"

    def __init__(self, mdp: Any, distances: Any, num_pots: int = 2) -> None:
        self.mdp = mdp
        self.distances = distances
        self.num_pots = int(num_pots)
        # featurize_state reads the planner from a medium-level action manager
        self._mlam = distances if hasattr(distances, "motion_planner") else _PlannerHolder(distances)

    def featurize(self, state: Any) -> list[np.ndarray]:
        """Each player's 96-dim features (float64), as ``featurize_state`` returns them."""
        return self.mdp.featurize_state(state, self._mlam, num_pots=self.num_pots)

    def lossless(self, state: Any, horizon: int = 400) -> tuple[np.ndarray, ...]:
        """Each player's ``(width, height, 26)`` masks (int), as ``lossless_state_encoding`` returns them."""
        return self.mdp.lossless_state_encoding(state, horizon=horizon)


class _PlannerHolder:
    def __init__(self, planner: Any) -> None:
        self.motion_planner = planner


class NumpyFeaturizer:
    """The package's two observations from tables precomputed for one layout (exactly its arrays, faster).

    Built once per layout and planner: for every (position, orientation) of a player, the closest
    dispensers and serving location (as the planner ranks them: same costs, same ties), the pots in the
    order the features list them, the walls around it and the player's constant features; per counter,
    its walking cost (finite only for counters the planner treats as goals, ``counter_goals``). Per state
    it reads the players and the objects (objects on counters in the state's own order, which decides
    ties exactly as in the package).

    :param mdp: the layout's MDP
    :param distances: the planner ``featurize_state`` would be given (anything with ``min_cost_to_feature``)
    :param num_pots: pots encoded per player (the env uses 2)
    :raises UnsupportedLayoutError: a grid the tables cannot describe (see :func:`make_featurizer`)
    """

    name = "numpy"

    def __init__(self, mdp: Any, distances: Any, num_pots: int = 2) -> None:
        _check_layout(mdp)
        self.mdp = mdp
        self.distances = distances
        self.num_pots = int(num_pots)
        self.n_features = _BASE_FEATURES + _POT_FEATURES * self.num_pots
        planner = getattr(distances, "motion_planner", distances)
        self.nodes = list(mdp.get_valid_player_positions_and_orientations())
        self.node_index = {node: i for i, node in enumerate(self.nodes)}
        self.pot_locations = list(mdp.get_pot_locations())
        self.counters = list(mdp.get_counter_locations())
        self._counter_set = frozenset(self.counters)
        self._pot_set = frozenset(self.pot_locations)
        dispensers = {
            "onion": mdp.get_onion_dispenser_locations(),
            "tomato": mdp.get_tomato_dispenser_locations(),
            "dish": mdp.get_dish_dispenser_locations(),
        }
        n = len(self.nodes)
        self.templates = np.zeros((n, self.n_features))
        # per node and held-object kind: the best dispenser's cost and place, before counters compete
        self._dispenser_best: dict[str, list[tuple[float, tuple[int, int] | None]]] = {k: [] for k in dispensers}
        self._closest_pots: list[list[tuple[int, int] | None]] = []
        #: per node: counter -> walking cost, only the counters it can reach (none without counter goals)
        self.counter_costs: list[dict[tuple[int, int], float]] = []
        #: per node: reachable counters from nearest to farthest (the grid's order breaks ties, as the package's does)
        self._ranked_counters: list[list[tuple[int, int]]] = []
        offsets = {"onion": _ONION, "tomato": _TOMATO, "dish": _DISH}
        for i, (pos, orientation) in enumerate(self.nodes):
            row = self.templates[i]
            row[Direction.DIRECTION_TO_INDEX[orientation]] = 1
            for kind, locations in dispensers.items():
                cost, loc = planner.min_cost_to_feature((pos, orientation), list(locations), with_argmin=True)
                self._dispenser_best[kind].append((cost, loc))
                if loc is not None:
                    row[offsets[kind] : offsets[kind] + 2] = _delta(loc, pos)
            _, serving = planner.min_cost_to_feature((pos, orientation), mdp.get_serving_locations(), with_argmin=True)
            if serving is not None:
                row[_SERVING : _SERVING + 2] = _delta(serving, pos)
            # the package takes the closest pot, removes it, takes the next closest, ...
            remaining, pots = list(self.pot_locations), []
            for j in range(self.num_pots):
                _, pot = planner.min_cost_to_feature((pos, orientation), remaining, with_argmin=True)
                pots.append(pot)
                if pot:
                    remaining.remove(pot)
                    start = _POTS + _POT_FEATURES * j
                    row[start] = 1  # exists
                    row[start + 8 : start + 10] = _delta(pot, pos)
            self._closest_pots.append(pots)
            for d, direction in enumerate(Direction.ALL_DIRECTIONS):
                x, y = pos[0] + direction[0], pos[1] + direction[1]
                row[self.n_features - 4 + d] = mdp.terrain_mtx[y][x] != " "
            costs = {}
            for counter in self.counters:
                cost = planner.min_cost_to_feature((pos, orientation), [counter])
                if np.isfinite(cost):
                    costs[counter] = cost
            self.counter_costs.append(costs)
            order = {c: k for k, c in enumerate(self.counters)}
            self._ranked_counters.append(sorted(costs, key=lambda c, costs=costs, order=order: (costs[c], order[c])))
        #: whether objects on counters can ever be "closest" (False without counter goals: then they never are)
        self.sees_counters = any(self.counter_costs)
        width, height = mdp.shape
        self.base_masks = np.zeros((width, height, 26), dtype=int)
        for terrain, layer in _TERRAIN_LAYERS.items():
            for x, y in mdp.terrain_pos_dict.get(terrain, []):
                self.base_masks[x, y, layer] = 1

    def _node(self, player: Any) -> int:
        try:
            return self.node_index[(player.position, player.orientation)]
        except KeyError:
            raise ValueError(
                f"Player at {player.position} facing {player.orientation} is not on a free cell of layout "
                f"{_layout_name(self.mdp)!r}: not a state of this layout"
            ) from None

    def featurize(self, state: Any) -> list[np.ndarray]:
        """Each player's features, equal to ``featurize_state(state, planner, num_pots)`` (float64).

        :param state: an ``OvercookedState`` of this layout
        :return: ``[player 0's features, player 1's]``, each ``(2 * (26 + 10 * num_pots) + 4,)``
        """
        objects = state.objects
        players = state.players
        n = self.n_features
        out = np.empty((2, 2 * n + 4))
        own = (out[0, :n], out[1, :n])  # views: each player's own block, filled in place
        on_counters: dict[str, list[tuple[int, int]]] = {}
        if self.sees_counters:
            for obj in objects.values():
                if obj.position in self._counter_set:
                    on_counters.setdefault(obj.name, []).append(obj.position)
        pot_rows: dict[tuple[int, int], np.ndarray] = {}
        for i, player in enumerate(players):
            row, node, (x, y) = own[i], self._node(player), player.position
            row[:] = self.templates[node]
            held = player.held_object
            held_name = held.name if held is not None else None
            if held_name is not None:
                row[4 + HELD_OBJECTS.index(held_name)] = 1
            for kind, offset in (("onion", _ONION), ("tomato", _TOMATO), ("dish", _DISH)):
                if held_name == kind:
                    row[offset] = row[offset + 1] = 0
                elif kind in on_counters:
                    cost, loc = self._dispenser_best[kind][node]
                    loc = self._closer_on_counter(node, cost, loc, on_counters[kind])
                    row[offset], row[offset + 1] = (loc[0] - x, loc[1] - y) if loc is not None else (0, 0)
            soup = held if held_name == "soup" else None
            if held_name != "soup" and "soup" in on_counters:
                loc = self._closer_on_counter(node, np.inf, None, on_counters["soup"])
                if loc is not None:
                    row[_SOUP], row[_SOUP + 1] = loc[0] - x, loc[1] - y
                    soup = objects[loc]
            if soup is not None:
                ingredients = soup.ingredients
                row[_SOUP_CONTENTS] = ingredients.count("onion")
                row[_SOUP_CONTENTS + 1] = ingredients.count("tomato")
            if self.sees_counters:
                loc = next((c for c in self._ranked_counters[node] if c not in objects), None)
                if loc is not None:
                    row[_EMPTY_COUNTER], row[_EMPTY_COUNTER + 1] = loc[0] - x, loc[1] - y
            for j, pot in enumerate(self._closest_pots[node]):
                if pot is None:
                    break
                if pot not in pot_rows:
                    pot_rows[pot] = _pot_state(objects.get(pot))
                start = _POTS + _POT_FEATURES * j + 1
                row[start : start + 7] = pot_rows[pot]
        # player-centric: own block, the other's block, the other's position relative to one's own, one's own
        out[0, n : 2 * n] = own[1]
        out[1, n : 2 * n] = own[0]
        (x0, y0), (x1, y1) = players[0].position, players[1].position
        out[0, 2 * n :] = x1 - x0, y1 - y0, x0, y0
        out[1, 2 * n :] = x0 - x1, y0 - y1, x1, y1
        return [out[0], out[1]]

    def _closer_on_counter(
        self, node: int, cost: float, loc: tuple[int, int] | None, candidates: list[tuple[int, int]]
    ) -> tuple[int, int] | None:
        """The package's scan over dispensers then counter objects: a later one wins only if strictly closer."""
        costs = self.counter_costs[node]
        for candidate in candidates:
            c = costs.get(candidate)
            if c is not None and c < cost:
                cost, loc = c, candidate
        return loc

    def lossless(self, state: Any, horizon: int = 400) -> tuple[np.ndarray, ...]:
        """Each player's masks, equal to ``lossless_state_encoding(state, horizon)`` (int, ``(width, height, 26)``).

        :param state: an ``OvercookedState`` of this layout
        :param horizon: the episode's length (the urgency layer marks its last 40 steps)
        :return: ``(player 0's masks, player 1's)``
        """
        masks = self.base_masks.copy()
        players = state.players
        for i, player in enumerate(players):
            x, y = player.position
            masks[x, y, i] = 1
            masks[x, y, 2 + 4 * i + Direction.DIRECTION_TO_INDEX[player.orientation]] = 1
        loose = list(state.objects.values()) + [p.held_object for p in players if p.held_object is not None]
        for obj in loose:
            x, y = obj.position
            name = obj.name
            if name == "soup":
                ingredients = obj.ingredients
                onions, tomatoes = ingredients.count("onion"), ingredients.count("tomato")
                in_pot = obj.position in self._pot_set
                if in_pot and obj.is_idle:  # ingredients can still go in
                    masks[x, y, _IN_POT] += onions
                    masks[x, y, _IN_POT + 1] += tomatoes
                    continue
                masks[x, y, _IN_SOUP] += onions
                masks[x, y, _IN_SOUP + 1] += tomatoes
                if in_pot:
                    masks[x, y, _COOK_TIME] += obj.cook_time - obj._cooking_tick  # not clipped, as in the package
                    masks[x, y, _DONE] += obj.is_ready
                else:  # a soup out of a pot counts as cooked
                    masks[x, y, _DONE] += 1
            elif name in _LOOSE_LAYER:
                masks[x, y, _LOOSE_LAYER[name]] += 1
            else:
                raise ValueError(f"Unrecognized object {name!r} at {obj.position}: expected a soup, dish, onion or tomato")
        if horizon - state.timestep < 40:
            masks[:, :, _URGENCY] = 1
        return masks, masks[:, :, _SWAP_PLAYERS]


def _delta(loc: tuple[int, int], pos: tuple[int, int]) -> tuple[int, int]:
    return loc[0] - pos[0], loc[1] - pos[1]


_EMPTY_POT = np.array([1, 0, 0, 0, 0, 0, 0])


def _pot_state(soup: Any) -> np.ndarray:
    """``is_empty, is_full, is_cooking, is_ready, onions, tomatoes, cook time remaining`` of a pot."""
    if soup is None:
        return _EMPTY_POT
    ingredients = soup.ingredients
    idle = soup.is_idle
    ready = soup.is_ready
    cooking = not idle and not ready
    full = not idle or len(ingredients) == Recipe.MAX_NUM_INGREDIENTS
    remaining = 0 if idle else soup.cook_time_remaining
    return np.array([0, full, cooking, ready, ingredients.count("onion"), ingredients.count("tomato"), remaining])


def make_featurizer(name: str, mdp: Any, distances: Any, num_pots: int = 2) -> NumpyFeaturizer | PackageFeaturizer:
    """The featurizer called ``name`` for a layout.

    :param name: ``"numpy"`` (:class:`NumpyFeaturizer`) or ``"overcooked-ai"`` (:class:`PackageFeaturizer`)
    :param mdp: the layout's MDP
    :param distances: the planner ``featurize_state`` is given
    :param num_pots: pots encoded per player
    :return: the featurizer; ``"numpy"`` on a grid it cannot precompute gives the package's, with a warning
    :raises ValueError: an unknown name
    """
    if name not in FEATURIZERS:
        raise ValueError(f"Unknown Overcooked featurizer {name!r}: expected one of {list(FEATURIZERS)}")
    if name == "numpy":
        try:
            return NumpyFeaturizer(mdp, distances, num_pots)
        except UnsupportedLayoutError as error:
            warnings.warn(
                f"The numpy featurizer cannot precompute Overcooked layout {_layout_name(mdp)!r} ({error}): "
                "using overcooked-ai's featurize_state and lossless_state_encoding instead (slower, same features)",
                UserWarning,
                stacklevel=2,
            )
    return PackageFeaturizer(mdp, distances, num_pots)


def check_featurizer(mdp: Any, distances: Any, states: Iterable[Any], horizon: int = 400, num_pots: int = 2) -> int:
    """Compare :class:`NumpyFeaturizer` with the package's functions on ``states`` (e.g. of a new layout).

    :param mdp: the layout's MDP
    :param distances: the planner ``featurize_state`` is given (the env's ``distances``)
    :param states: ``OvercookedState`` objects of the layout
    :param horizon: the horizon of the lossless encoding
    :param num_pots: pots encoded per player
    :return: how many states were compared (every array equal, same dtype)
    :raises AssertionError: the first state and player whose arrays differ, with the differing entries
    """
    ours, theirs = NumpyFeaturizer(mdp, distances, num_pots), PackageFeaturizer(mdp, distances, num_pots)
    count = 0
    for t, state in enumerate(states):
        for kind in ("featurize", "lossless"):
            args = () if kind == "featurize" else (horizon,)
            mine, reference = getattr(ours, kind)(state, *args), getattr(theirs, kind)(state, *args)
            for player, (a, b) in enumerate(zip(mine, reference, strict=True)):
                if a.dtype != b.dtype or a.shape != b.shape or not np.array_equal(a, b):
                    where = np.argwhere(a != b)[:5].tolist() if a.shape == b.shape else "shapes differ"
                    raise AssertionError(
                        f"{kind} of state {t} differs for player {player} on layout {_layout_name(mdp)!r}: "
                        f"{a.dtype}{a.shape} against the package's {b.dtype}{b.shape}, entries {where}\n{state}"
                    )
        count += 1
    return count
