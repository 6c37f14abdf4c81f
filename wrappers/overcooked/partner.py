"""The committed clones as partners: :class:`wrappers.PolicyPartner` with a leaner forward pass, same actions.

A BC clone is a small MLP (96 -> 64 -> 64 -> 6); asking SB3 for its action distribution
(``obs_to_tensor``, ``get_distribution``, a torch ``Categorical``) costs several times the network itself
and, once the observations are cheap, more than the rest of an env step. :class:`ClonePartner` runs the
same torch operations on the same weights (linear layers, activations, the ``Categorical``'s
normalisation ``logits - logsumexp(logits)`` and softmax) without that machinery, so its probabilities are
bit for bit SB3's and, from the same seed, it samples the same actions as :class:`wrappers.PolicyPartner`
(``tests/games/test_overcooked_featurizer.py`` checks both). Any other policy (recurrent, a custom network
or extractor, deterministic play) takes :class:`wrappers.PolicyPartner`'s own path.

**Unblocking when stuck** (``stuck_time``; off by default, on for the committed Overcooked clones, see
:class:`wrappers.overcooked.OvercookedGame`'s ``partner_stuck_time``): Carroll et al.'s 2019 BC agents
(``ImitationAgentFromPolicy`` in human_aware_rl) keep the (pose, action) of their last ``stuck_time + 1``
decisions; once that history is full, if the player's pose (position and orientation) at the last
``stuck_time`` decisions and now are all the same, the actions taken at those ``stuck_time`` decisions get
probability 0 and the rest is renormalised before sampling. The pose is read from the observation
(:func:`player_pose`: the featurized observation's own orientation and absolute position, or the lossless
masks' own location and orientation layers), so the partner needs nothing but what it already sees.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable
from functools import lru_cache
from typing import Any

import numpy as np

from wrappers.partners.policy import PolicyPartner


class ClonePartner(PolicyPartner):
    """:class:`wrappers.PolicyPartner` sampling from a plain MLP ``ActorCriticPolicy`` through torch's functional ops.

    Constructed and loaded as :class:`wrappers.PolicyPartner` (``ClonePartner.load(path, deterministic=False)``).
    The policy is frozen (as a partner's is), so the distribution of an observation seen before is taken from a
    cache (observations repeat: 40-70 % of a clone's steps in these layouts); copies made by :meth:`fresh` share it.

    :param policy: an SB3 ``BasePolicy`` (or a model whose ``.policy`` is one)
    :param deterministic: use the most likely action (PolicyPartner's own path) instead of sampling
    :param gate: value appended to the flattened observation (``None``: append nothing)
    :param cache_size: distributions kept (the oldest go first); 0 keeps none
    :param stuck_time: unblock when stuck (see the module's doc): 0 (default) never; Carroll et al. used 3
    :param pose: ``pose(obs) -> hashable`` the player's position and orientation (default :func:`player_pose`)
    :raises ValueError: ``stuck_time`` < 0, or > 0 on a partner that does not sample through the lean path
    """

    def __init__(
        self,
        policy: Any,
        deterministic: bool = True,
        gate: float | None = None,
        cache_size: int = 4096,
        stuck_time: int = 0,
        pose: Callable[[Any], Hashable] | None = None,
    ) -> None:
        super().__init__(policy, deterministic=deterministic, gate=gate)
        self.cache_size = int(cache_size)
        self._cache: dict[bytes, np.ndarray] = {}
        #: ``(weight, bias, activation)`` per hidden layer, or None when the lean path does not apply
        self.layers = _plain_mlp(self.policy) if not (self.recurrent or self.deterministic) else None
        head = self.policy.action_net
        self._head = (head.weight.detach(), head.bias.detach()) if self.layers is not None else None
        if int(stuck_time) < 0:
            raise ValueError(f"stuck_time must be >= 0 (0: never unblock), got {stuck_time}")
        if stuck_time and self.layers is None:
            raise ValueError(
                f"Unblocking when stuck (stuck_time={stuck_time}) needs a sampling plain-MLP clone; "
                f"{self.name} (deterministic={deterministic}) is not one"
            )
        self.stuck_time = int(stuck_time)
        self.pose = pose if pose is not None else player_pose
        #: ``(pose, action)`` of the last ``stuck_time + 1`` decisions of this episode
        self.history: deque[tuple[Hashable, int]] = deque(maxlen=self.stuck_time + 1)
        #: decisions whose distribution was unblocked, this episode
        self.unblocked = 0

    @classmethod
    def load(cls, path: str, *args: Any, stuck_time: int = 0, **kwargs: Any) -> ClonePartner:
        """:meth:`wrappers.PolicyPartner.load`, then ``stuck_time`` set (it needs the loaded policy to check)."""
        loaded = super().load(path, *args, **kwargs)
        return cls(loaded.policy, loaded.deterministic, loaded.gate, stuck_time=stuck_time) if stuck_time else loaded

    def reset(self, seed: int | None = None) -> None:
        """:meth:`wrappers.PolicyPartner.reset`, and forget the poses and actions of the last episode."""
        super().reset(seed)
        self.history = deque(maxlen=self.stuck_time + 1)
        self.unblocked = 0

    def is_stuck(self, pose: Hashable) -> bool:
        """Whether the history is full and the poses of its last ``stuck_time`` decisions and ``pose`` are equal."""
        if not self.stuck_time or len(self.history) <= self.stuck_time:
            return False
        return all(past == pose for past, _ in list(self.history)[-self.stuck_time :])

    def unblock(self, p: np.ndarray, pose: Hashable) -> np.ndarray:
        """``p`` with the last ``stuck_time`` actions removed and renormalised if stuck at ``pose``, else ``p``."""
        if not self.is_stuck(pose):
            return p
        blocked = sorted({action for _, action in list(self.history)[-self.stuck_time :]})
        q = p.copy()
        q[blocked] = 0.0
        total = q.sum()
        if total <= 0:  # all the mass was on the blocked actions (never with a softmax's probabilities)
            return p
        return q / total

    @property
    def keeps_episode_state(self) -> bool:
        """An unblocking clone remembers its last poses and actions in a game (see :class:`PolicyPartner`)."""
        return super().keeps_episode_state or self.stuck_time > 0

    @property
    def lean(self) -> bool:
        """Whether actions are sampled through the lean forward pass (else PolicyPartner's own)."""
        return self.layers is not None

    def probabilities(self, obs: Any) -> np.ndarray:
        """The policy's action probabilities (float64), bit for bit SB3's ``get_distribution(...).distribution.probs``."""
        if self.layers is None:
            raise ValueError(f"{self!r} samples through PolicyPartner's own path: ask its policy for the distribution")
        return self._forward(self._flat(obs))

    def _forward(self, flat: np.ndarray) -> np.ndarray:
        import torch as th
        import torch.nn.functional as F

        # the weights are detached (same storage): no autograd to record, so no grad-mode context to enter
        x = th.from_numpy(flat).reshape(1, -1)
        for weight, bias, activation in self.layers:
            x = activation(F.linear(x, weight, bias))
        logits = F.linear(x, *self._head)
        # what torch's Categorical(logits=...) does before its softmax
        logits = logits - logits.logsumexp(dim=-1, keepdim=True)
        return F.softmax(logits, dim=-1)[0].numpy().astype(np.float64)

    def _flat(self, obs: Any) -> np.ndarray:
        flat = np.asarray(obs, dtype=np.float32).reshape(-1)
        return np.append(flat, np.float32(self.gate)) if self.gate is not None else flat

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        if self.layers is None:
            return super().__call__(obs, info)
        flat = self._flat(obs)
        key = flat.tobytes()
        p = self._cache.get(key)
        if p is None:
            probs = self._forward(flat)
            p = probs / probs.sum()
            if self.cache_size > 0:
                if len(self._cache) >= self.cache_size:
                    del self._cache[next(iter(self._cache))]
                self._cache[key] = p
        if self.stuck_time:
            pose = self.pose(obs)
            unblocked = self.unblock(p, pose)
            self.unblocked += unblocked is not p
            p = unblocked
        # PolicyPartner's own draw from the same generator (numpy's choice, without its argument checks)
        action = draw(self.rng, p) if draw_is_numpys_choice() else int(self.rng.choice(len(p), p=p))
        if self.stuck_time:
            self.history.append((pose, action))
        return action

    def __repr__(self) -> str:
        return (
            f"ClonePartner({self.name}, lean={self.lean}, deterministic={self.deterministic}, gate={self.gate}, "
            f"stuck_time={self.stuck_time})"
        )


#: channels per cell of the lossless observation (overcooked-ai's ``lossless_state_encoding``)
LOSSLESS_CHANNELS = 26


def player_pose(obs: Any) -> tuple[int, ...]:
    """The observing player's ``(x, y, orientation index)`` from its own observation (featurized or lossless).

    Featurized (``2 * (26 + 10 * num_pots) + 4`` values): the first 4 are the player's orientation (one-hot),
    the last 2 its absolute position. Lossless (``width * height * 26`` values, the env's flattening of the
    ``(width, height, 26)`` masks): layer 0 is the player's own location, layers 2-5 its orientation; the pose is
    then ``(cell index, orientation index)``.

    :raises ValueError: an observation of neither kind
    """
    flat = np.asarray(obs).reshape(-1)
    if flat.size >= 8 and (flat.size - 4) % 2 == 0 and (flat.size - 4) // 2 >= 26 and flat.size % LOSSLESS_CHANNELS:
        return int(flat[-2]), int(flat[-1]), int(np.argmax(flat[:4]))
    if flat.size and flat.size % LOSSLESS_CHANNELS == 0:
        cells = flat.reshape(-1, LOSSLESS_CHANNELS)
        cell = int(np.argmax(cells[:, 0]))
        return cell, int(np.argmax(cells[cell, 2:6]))
    raise ValueError(f"Cannot read a player's pose from an observation of {flat.size} values (featurized or lossless)")


def draw(rng: np.random.Generator, p: np.ndarray) -> int:
    """``rng.choice(len(p), p=p)`` as numpy computes it (a cumulative sum, one uniform draw), without checking ``p``."""
    cdf = p.cumsum()
    cdf /= cdf[-1]
    return int(cdf.searchsorted(rng.random(), side="right"))


@lru_cache(maxsize=1)
def draw_is_numpys_choice() -> bool:
    """Whether :func:`draw` gives ``Generator.choice``'s actions with this numpy (checked once per process)."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        p = rng.dirichlet(np.full(6, 0.3))
        seed = int(rng.integers(2**32))
        ours, numpys = np.random.default_rng(seed), np.random.default_rng(seed)
        if [draw(ours, p) for _ in range(5)] != [int(numpys.choice(6, p=p)) for _ in range(5)]:
            return False
    return True


def _plain_mlp(policy: Any) -> list[tuple[Any, Any, Any]] | None:
    """The actor's layers if ``policy`` is SB3's MLP ``ActorCriticPolicy`` with a categorical head, else None."""
    import torch as th
    from gymnasium import spaces
    from stable_baselines3.common.distributions import CategoricalDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor

    activations = {th.nn.Tanh: th.tanh, th.nn.ReLU: th.relu}
    if (
        type(policy) is not ActorCriticPolicy
        or not isinstance(policy.observation_space, spaces.Box)
        or type(policy.pi_features_extractor) is not FlattenExtractor
        or not isinstance(policy.action_dist, CategoricalDistribution)
        or type(policy.action_net) is not th.nn.Linear
    ):
        return None
    modules = list(policy.mlp_extractor.policy_net)
    layers = []
    # Linear, activation, Linear, activation, ...: the only networks SB3's net_arch builds
    for linear, activation in zip(modules[::2], modules[1::2], strict=False):
        if type(linear) is not th.nn.Linear or type(activation) not in activations:
            return None
        layers.append((linear.weight.detach(), linear.bias.detach(), activations[type(activation)]))
    return layers if 2 * len(layers) == len(modules) else None


def clone_settings(path: str) -> dict[str, Any]:
    """The game settings a clone zip was trained with (its ``behaviour_cloning.game_settings``), read without unpickling.

    :return: e.g. ``{"layout": "random0", "observation": "featurized", "max_cycles": 400, "counter_goals": False}``;
        ``{}`` if the zip records none (not made by :func:`sb3_rlhg.demos.cloning.save_clone`)
    """
    import json
    import zipfile

    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data"))
    return dict(data.get("behaviour_cloning", {}).get("game_settings", {}))


def check_clone(path: str, layout: str, observation: str = "featurized", counter_goals: bool = False) -> None:
    """Raise ``ValueError`` if the clone at ``path`` was trained on another layout, observation or featurisation.

    Clones of different layouts have the same spaces (96 features, 6 actions), so only the settings recorded in
    the zip tell them apart; a zip that records none passes.
    """
    trained = clone_settings(path)
    wanted = {"layout": layout, "observation": observation, "counter_goals": bool(counter_goals)}
    differing = {key: (trained[key], value) for key, value in wanted.items() if key in trained and trained[key] != value}
    if differing:
        raise ValueError(
            f"The clone {path} does not fit this game: "
            + ", ".join(
                f"it was trained with {key}={was!r}, the game has {key}={now!r}" for key, (was, now) in differing.items()
            )
        )
