"""The committed clones as partners: :class:`wrappers.PolicyPartner` with a leaner forward pass, same actions.

A BC clone is a small MLP (96 -> 64 -> 64 -> 6); asking SB3 for its action distribution
(``obs_to_tensor``, ``get_distribution``, a torch ``Categorical``) costs several times the network itself
and, once the observations are cheap, more than the rest of an env step. :class:`ClonePartner` runs the
same torch operations on the same weights (linear layers, activations, the ``Categorical``'s
normalisation ``logits - logsumexp(logits)`` and softmax) without that machinery, so its probabilities are
bit for bit SB3's and, from the same seed, it samples the same actions as :class:`wrappers.PolicyPartner`
(``tests/games/test_overcooked_featurizer.py`` checks both). Any other policy (recurrent, a custom network
or extractor, deterministic play) takes :class:`wrappers.PolicyPartner`'s own path.
"""

from __future__ import annotations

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
    """

    def __init__(self, policy: Any, deterministic: bool = True, gate: float | None = None, cache_size: int = 4096) -> None:
        super().__init__(policy, deterministic=deterministic, gate=gate)
        self.cache_size = int(cache_size)
        self._cache: dict[bytes, np.ndarray] = {}
        #: ``(weight, bias, activation)`` per hidden layer, or None when the lean path does not apply
        self.layers = _plain_mlp(self.policy) if not (self.recurrent or self.deterministic) else None
        head = self.policy.action_net
        self._head = (head.weight.detach(), head.bias.detach()) if self.layers is not None else None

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
        # PolicyPartner's own draw from the same generator (numpy's choice, without its argument checks)
        return draw(self.rng, p) if draw_is_numpys_choice() else int(self.rng.choice(len(p), p=p))

    def __repr__(self) -> str:
        return f"ClonePartner({self.name}, lean={self.lean}, deterministic={self.deterministic}, gate={self.gate})"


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
