"""A Stable-Baselines3 policy in the human's seat, loaded from a zip without unpickling anything; partners made of
other partners (a noisier one, a pool)."""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces


def _flat_dim(space: spaces.Space) -> int:
    return int(spaces.flatdim(space))


class PolicyPartner:
    """A Stable-Baselines3 policy playing the human's seat (e.g. a frozen copy of a pretrained agent).

    The policy sees the seat's observation flattened to float32; if it was trained with a task gate
    (see :func:`wrappers.embed.embed_partner`), pass ``gate`` to append that value. A recurrent policy
    (sb3-contrib's ``RecurrentActorCriticPolicy``, e.g. a RecurrentRLHG agent) carries its LSTM state from step to
    step; ``reset``, which the seat calls at every episode start, starts it afresh. One game at a time per partner:
    :meth:`fresh` gives another game its own state and sampler over the same weights.

    :param policy: an SB3 ``BasePolicy`` (or a model whose ``.policy`` is one)
    :param deterministic: use the most likely action instead of sampling (sampling uses the
        partner's own generator, seeded by ``reset``)
    :param gate: value appended to the flattened observation (``None``: append nothing)
    """

    def __init__(self, policy: Any, deterministic: bool = True, gate: float | None = None) -> None:
        import torch as th  # local: only policy partners need torch

        th.set_num_threads(1)
        self.policy = getattr(policy, "policy", policy)
        self.policy.set_training_mode(False)
        self.deterministic = deterministic
        self.gate = gate
        self.observation_space = self.policy.observation_space
        self.action_space = self.policy.action_space
        if not isinstance(self.action_space, spaces.Discrete):
            raise ValueError(
                f"PolicyPartner needs a Discrete action space (the games' seats are Discrete), got {self.action_space}"
            )
        self.name = type(self.policy).__name__
        self.rng = np.random.default_rng()
        from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

        self.recurrent = isinstance(self.policy, RecurrentActorCriticPolicy)
        self._lstm_states: tuple[Any, Any] | None = None  # (hidden, cell), each (n_layers, 1, hidden_size)

    @classmethod
    def load(
        cls,
        path: str,
        policy_class: type | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        deterministic: bool = True,
        gate: float | None = None,
    ) -> PolicyPartner:
        """Load the policy of a saved SB3 model zip without unpickling anything.

        The weights are read with ``torch.load(weights_only=True)`` and every pickled entry of the zip's
        ``data`` is left unread; the spaces, the policy class and plain ``policy_kwargs`` are rebuilt from
        their readable fields (:mod:`sb3_rlhg.files`). What exists only as a pickle must be passed:
        a custom policy class, ``policy_kwargs`` holding classes or functions (``activation_fn``, ...).

        :param path: path of the ``.zip`` written by ``model.save``
        :param policy_class: the SB3 policy class (default: the one the zip names, else ``ActorCriticPolicy``)
        :param policy_kwargs: the policy's constructor kwargs; required if the zip pickled them
        :param deterministic: use the most likely action
        :param gate: value appended to the flattened observation (``None``: append nothing)
        :return: the partner
        """
        import torch as th

        # the one safe SB3 zip reader, shared with RLHG.from_pretrained
        from sb3_rlhg.files import load_policy

        th.set_num_threads(1)
        policy = load_policy(path, policy_class, policy_kwargs)
        return cls(policy, deterministic=deterministic, gate=gate)

    def reset(self, seed: int | None = None) -> None:
        """Start an episode: seed the partner's own action sampler (torch's global RNG is left alone: it is the
        learner's) and, for a recurrent policy, zero its LSTM state."""
        self.rng = np.random.default_rng(seed)
        self._lstm_states = None

    @property
    def keeps_episode_state(self) -> bool:
        """Whether the partner carries state from step to step within a game (an LSTM's), so that two games
        played at once (the envs of a vec env) each need their own :meth:`fresh` copy."""
        return self.recurrent

    def fresh(self) -> PolicyPartner:
        """Another partner over the same (frozen) policy, with its own sampler and LSTM state: one per game."""
        other = copy.copy(self)
        other.reset()
        return other

    def check_spaces(self, seat: str, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        """Raise ``ValueError`` if the policy's spaces do not fit the seat."""
        expected = _flat_dim(observation_space) + (0 if self.gate is None else 1)
        got = self.observation_space.shape
        if got != (expected,):
            gate_hint = "" if self.gate is not None else " (a policy trained with a task gate needs gate=0.0 or 1.0)"
            raise ValueError(
                f"PolicyPartner observation space {self.observation_space} (shape {got}) does not match seat "
                f"'{seat}': expected shape ({expected},), the flattened {observation_space}"
                f"{'' if self.gate is None else ' plus the gate'}{gate_hint}"
            )
        if self.action_space != action_space:
            raise ValueError(
                f"PolicyPartner action space {self.action_space} does not match seat '{seat}': expected {action_space}"
            )

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        import torch as th

        flat = np.asarray(obs, dtype=np.float32).reshape(-1)
        if self.gate is not None:
            flat = np.append(flat, np.float32(self.gate))
        if len(self.observation_space.shape) > 1:  # a policy of masks or images (a conv net) reads them unflattened
            flat = flat.reshape(self.observation_space.shape)
        if self.recurrent:
            return self._recurrent_action(flat)
        if self.deterministic:
            action, _ = self.policy.predict(flat, deterministic=True)
            return int(action)
        obs_tensor, _ = self.policy.obs_to_tensor(flat)
        with th.no_grad():
            probs = self.policy.get_distribution(obs_tensor).distribution.probs[0].cpu().numpy().astype(np.float64)
        return int(self.rng.choice(len(probs), p=probs / probs.sum()))

    def _recurrent_action(self, flat: np.ndarray) -> int:
        import torch as th

        if self._lstm_states is None:  # the episode's first step: the LSTM starts from zeros
            zeros = th.zeros(self.policy.lstm_hidden_state_shape)
            states, start = (zeros, zeros.clone()), th.ones(1)
        else:
            states, start = self._lstm_states, th.zeros(1)
        obs_tensor, _ = self.policy.obs_to_tensor(flat)
        with th.no_grad():
            distribution, self._lstm_states = self.policy.get_distribution(obs_tensor, states, start)
            if self.deterministic:
                return int(distribution.get_actions(deterministic=True)[0])
            probs = distribution.distribution.probs[0].cpu().numpy().astype(np.float64)
        return int(self.rng.choice(len(probs), p=probs / probs.sum()))

    def __repr__(self) -> str:
        kind = ", recurrent" if self.recurrent else ""
        return f"PolicyPartner({self.name}{kind}, deterministic={self.deterministic}, gate={self.gate})"


class NoisyPartner:
    """Another partner with a less steady hand: each step, with probability ``epsilon``, a uniformly random action
    replaces the one the partner chose (the partner still sees every observation, so its own state stays whole).

    :param partner: the partner to perturb (``partner(obs, info) -> action`` with ``reset(seed)``)
    :param epsilon: probability of a random action, in [0, 1]
    :param n_actions: size of the seat's Discrete action space
    """

    def __init__(self, partner: Any, epsilon: float, n_actions: int) -> None:
        if not 0.0 <= float(epsilon) <= 1.0:
            raise ValueError(f"epsilon={epsilon!r} is out of range: expected a probability in [0, 1]")
        if int(n_actions) < 1:
            raise ValueError(f"n_actions={n_actions!r}: expected a positive action count")
        self.partner = partner
        self.epsilon = float(epsilon)
        self.n_actions = int(n_actions)
        self.rng = np.random.default_rng()

    @property
    def keeps_episode_state(self) -> bool:
        """Whether the partner it perturbs keeps a game's state (see :class:`PolicyPartner`)."""
        return bool(getattr(self.partner, "keeps_episode_state", False))

    def fresh(self) -> NoisyPartner:
        """Another noisy partner over a :meth:`fresh` copy of the one it perturbs: one per game."""
        return NoisyPartner(self.partner.fresh(), self.epsilon, self.n_actions)

    def reset(self, seed: int | None = None) -> None:
        """Reseed this partner and the one it perturbs (with a seed derived from ``seed``)."""
        self.rng = np.random.default_rng(seed)
        self.partner.reset(None if seed is None else seed + 1)

    def check_spaces(self, seat: str, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        """Check the wrapped partner's spaces, if it can."""
        if hasattr(self.partner, "check_spaces"):
            self.partner.check_spaces(seat, observation_space, action_space)

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        action = self.partner(obs, info)
        if self.rng.random() < self.epsilon:
            return int(self.rng.integers(self.n_actions))
        return int(action)

    def __repr__(self) -> str:
        return f"NoisyPartner({self.partner!r}, epsilon={self.epsilon})"


class PartnerPool:
    """Several partners taking the human's seat by turns: each episode, one of them, drawn at random, plays it all.

    Training with a pool of partners (e.g. behaviour clones of the same people trained from other seeds) keeps the
    agent from fitting the habits of one model of a human, which another model of them (an evaluation partner)
    does not share. The draw is seeded by :meth:`reset`'s seed, as every partner's sampling is, so a seeded sequence
    of episodes has the same partners.

    :param partners: the partners (each ``partner(obs, info) -> action`` with ``reset(seed)``), at least one
    :param names: a name for each, for ``repr`` and :attr:`current_name` (default: their ``repr``)
    """

    def __init__(self, partners: Sequence[Any], names: Sequence[str] | None = None) -> None:
        self.partners = list(partners)
        if not self.partners:
            raise ValueError("PartnerPool needs at least one partner, got none")
        for partner in self.partners:
            if not callable(partner) or not hasattr(partner, "reset"):
                raise TypeError(
                    f"PartnerPool member {partner!r} is not a partner: expected __call__(obs, info) and reset(seed)"
                )
        self.names = [repr(p) for p in self.partners] if names is None else [str(n) for n in names]
        if len(self.names) != len(self.partners):
            raise ValueError(f"PartnerPool got {len(self.partners)} partners but {len(self.names)} names")
        self.index = 0

    @property
    def current(self) -> Any:
        """The partner of this episode."""
        return self.partners[self.index]

    @property
    def current_name(self) -> str:
        """The name of the partner of this episode."""
        return self.names[self.index]

    @property
    def keeps_episode_state(self) -> bool:
        """Always: which partner plays belongs to one game (see :class:`PolicyPartner`)."""
        return True

    def reset(self, seed: int | None = None) -> None:
        """Draw this episode's partner and reset it (with a seed derived from ``seed``)."""
        self.index = int(np.random.default_rng(seed).integers(len(self.partners)))
        self.current.reset(None if seed is None else seed + 1)

    def fresh(self) -> PartnerPool:
        """Another pool over the same partners, those that keep a game's state copied: one per game."""
        members = [p.fresh() if getattr(p, "keeps_episode_state", False) else p for p in self.partners]
        return PartnerPool(members, self.names)

    def check_spaces(self, seat: str, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        """Check every member's spaces, where it can."""
        for partner in self.partners:
            if hasattr(partner, "check_spaces"):
                partner.check_spaces(seat, observation_space, action_space)

    def __call__(self, obs: Any, info: dict[str, Any]) -> int:
        return self.current(obs, info)

    def __repr__(self) -> str:
        return f"PartnerPool([{', '.join(self.names)}])"


def resolve_partners(env_kwargs: dict[str, Any], pretrained_agent: str | None = None) -> dict[str, Any]:
    """
    Env kwargs with ``partner``/``filler`` given as a ``.zip`` path (or ``filler: pretrained``) loaded as
    :class:`PolicyPartner`; YAML can only hold strings, the env wants partner objects.
    ``partner_deterministic`` / ``filler_deterministic`` (default true) choose whether they sample; given with a
    named partner (``novice``, ``bc``), they raise, since such a partner plays as it is defined.

    :param env_kwargs: the env kwargs from YAML or the command line
    :param pretrained_agent: the zip that ``"pretrained"`` stands for
    :return: a new dict
    """
    resolved = dict(env_kwargs)
    for key in ("partner", "filler"):
        # ``partner_deterministic: false``: a zip partner samples its actions (as behaviour-cloned humans should)
        given = resolved.pop(f"{key}_deterministic", None)
        deterministic = True if given is None else bool(given)
        value = resolved.get(key)
        if given is not None and isinstance(value, str) and value != "pretrained" and not value.endswith(".zip"):
            raise ValueError(
                f"env_kwargs {key}_deterministic={given!r} applies to zip partners only, but {key}={value!r} is a named "
                "partner, which plays as it is defined (scripted levels act on their rules, Overcooked's clones sample): "
                f"remove {key}_deterministic, or pass the clone's zip as {key}"
            )
        if value == "pretrained":
            if pretrained_agent is None:
                raise ValueError(f"env_kwargs {key}: pretrained needs the YAML key pretrained_agent (a PPO zip)")
            value = pretrained_agent
        if isinstance(value, str) and value.endswith(".zip"):
            if not os.path.isfile(value):
                raise FileNotFoundError(f"env_kwargs {key}: {value!r} does not exist (expected an SB3 model zip)")
            resolved[key] = PolicyPartner.load(value, deterministic=deterministic)
    return resolved
